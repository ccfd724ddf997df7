//! Recording and replaying rosbag2 bags over r2r's raw (serialized CDR) subscriptions and
//! publishers: messages are never decoded, so any type in the prefix is recorded and replayed
//! byte for byte. The storage is `arlight_bag`; this module only wires it to the graph.
pub mod acked;
pub mod recorder;
pub mod replayer;

use arlight_bag::qos as bq;
use r2r::qos::{DurabilityPolicy, HistoryPolicy, LivelinessPolicy, ReliabilityPolicy};
use std::time::Duration;

/// Why recording or replay failed.
#[derive(Debug, thiserror::Error)]
pub enum BagNodeError {
    #[error(transparent)]
    Bag(#[from] arlight_bag::BagError),
    #[error("cannot start ROS 2 ({0}): run through ./arlight or source tools/env.sh")]
    Ros(#[from] r2r::Error),
    #[error(
        "cannot publish {topic}: type {type_name} is not in this build's interfaces ({reason}); \
         add its package to the prefix and rebuild"
    )]
    UnknownType {
        topic: String,
        type_name: String,
        reason: String,
    },
    #[error("publishing a message of {topic} failed: {reason}")]
    Publish { topic: String, reason: String },
    #[error("the bag writer thread stopped: {0}")]
    WriterGone(String),
    #[error("{0}")]
    Invalid(String),
}

/// The QoS a bag stores, from what r2r reports for a publisher.
pub fn qos_to_bag(q: &r2r::QosProfile) -> bq::QosProfile {
    let time = |d: &Duration| bq::QosDuration {
        sec: d.as_secs(),
        nsec: u64::from(d.subsec_nanos()),
    };
    bq::QosProfile {
        history: match q.history {
            HistoryPolicy::KeepAll => bq::History::KeepAll,
            HistoryPolicy::KeepLast => bq::History::KeepLast,
            HistoryPolicy::SystemDefault => bq::History::SystemDefault,
            HistoryPolicy::Unknown => bq::History::Unknown,
        },
        depth: q.depth as u64,
        reliability: match q.reliability {
            ReliabilityPolicy::Reliable => bq::Reliability::Reliable,
            ReliabilityPolicy::BestEffort => bq::Reliability::BestEffort,
            ReliabilityPolicy::SystemDefault => bq::Reliability::SystemDefault,
            ReliabilityPolicy::BestAvailable => bq::Reliability::BestAvailable,
            ReliabilityPolicy::Unknown => bq::Reliability::Unknown,
        },
        durability: match q.durability {
            DurabilityPolicy::TransientLocal => bq::Durability::TransientLocal,
            DurabilityPolicy::Volatile => bq::Durability::Volatile,
            DurabilityPolicy::SystemDefault => bq::Durability::SystemDefault,
            DurabilityPolicy::BestAvailable => bq::Durability::BestAvailable,
            DurabilityPolicy::Unknown => bq::Durability::Unknown,
        },
        deadline: time(&q.deadline),
        lifespan: time(&q.lifespan),
        liveliness: match q.liveliness {
            LivelinessPolicy::Automatic => bq::Liveliness::Automatic,
            LivelinessPolicy::ManualByTopic => bq::Liveliness::ManualByTopic,
            LivelinessPolicy::SystemDefault => bq::Liveliness::SystemDefault,
            LivelinessPolicy::BestAvailable => bq::Liveliness::BestAvailable,
            LivelinessPolicy::ManualByNode | LivelinessPolicy::Unknown => bq::Liveliness::Unknown,
        },
        liveliness_lease_duration: time(&q.liveliness_lease_duration),
        avoid_ros_namespace_conventions: q.avoid_ros_namespace_conventions,
    }
}

/// The r2r QoS of a stored profile. Unknown policies become the system default; durations rmw
/// calls infinite become zero ("unset"), which every rmw accepts.
pub fn qos_from_bag(q: &bq::QosProfile) -> r2r::QosProfile {
    let time = |d: &bq::QosDuration| {
        if *d == bq::INFINITE {
            Duration::ZERO
        } else {
            Duration::new(d.sec, d.nsec.min(999_999_999) as u32)
        }
    };
    r2r::QosProfile {
        history: match q.history {
            bq::History::KeepAll => HistoryPolicy::KeepAll,
            bq::History::KeepLast => HistoryPolicy::KeepLast,
            _ => HistoryPolicy::SystemDefault,
        },
        depth: q.depth as usize,
        reliability: match q.reliability {
            bq::Reliability::Reliable => ReliabilityPolicy::Reliable,
            bq::Reliability::BestEffort => ReliabilityPolicy::BestEffort,
            bq::Reliability::BestAvailable => ReliabilityPolicy::BestAvailable,
            _ => ReliabilityPolicy::SystemDefault,
        },
        durability: match q.durability {
            bq::Durability::TransientLocal => DurabilityPolicy::TransientLocal,
            bq::Durability::Volatile => DurabilityPolicy::Volatile,
            bq::Durability::BestAvailable => DurabilityPolicy::BestAvailable,
            _ => DurabilityPolicy::SystemDefault,
        },
        deadline: time(&q.deadline),
        lifespan: time(&q.lifespan),
        liveliness: match q.liveliness {
            bq::Liveliness::Automatic => LivelinessPolicy::Automatic,
            bq::Liveliness::ManualByTopic => LivelinessPolicy::ManualByTopic,
            bq::Liveliness::BestAvailable => LivelinessPolicy::BestAvailable,
            _ => LivelinessPolicy::SystemDefault,
        },
        liveliness_lease_duration: time(&q.liveliness_lease_duration),
        avoid_ros_namespace_conventions: q.avoid_ros_namespace_conventions,
    }
}

/// Nanoseconds since the epoch now (the recorder's receive stamp).
pub(crate) fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// `/name` for a name given without its leading slash (rosbag2 stores absolute names).
pub(crate) fn absolute(name: &str) -> String {
    if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("/{name}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qos_round_trips_through_the_bag_form() {
        for q in [
            crate::qos::sensor_data(),
            crate::qos::stage_output(),
            crate::qos::lossless(),
        ] {
            let back = qos_from_bag(&qos_to_bag(&q));
            assert_eq!(back.history, q.history);
            assert_eq!(back.depth, q.depth);
            assert_eq!(back.reliability, q.reliability);
            assert_eq!(back.durability, q.durability);
        }
        let stored = bq::QosProfile::default();
        assert_eq!(qos_from_bag(&stored).deadline, Duration::ZERO);
        assert_eq!(absolute("a/b"), "/a/b");
        assert_eq!(absolute("/a"), "/a");
    }
}
