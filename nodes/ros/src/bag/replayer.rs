//! The player node (`arlight replay`): publishes a bag's messages raw, byte for byte (header
//! stamps included), on their recorded topics or remapped ones, with the recorded spacing of
//! their receive times scaled by `rate` — or, with rate 0, back to back on reliable keep-all
//! publishers, so DDS's flow control paces them to what the subscribers take. Each topic is
//! offered the QoS its publishers offered when it was recorded. After the last message the
//! player waits until every reliable subscriber acknowledged what it published
//! ([`super::acked`]), so a replay that ends has been delivered, not just sent.
use super::acked::{Acked, AckedNode, PublisherId};
use super::{absolute, qos_from_bag, BagNodeError};
use arlight_bag::{metadata::TopicMetadata, BagReader};
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// What to replay and how.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    pub bag: PathBuf,
    /// Speed factor of the recorded timing; 0 publishes as fast as the subscribers take it.
    pub rate: f64,
    /// Start again from the beginning after the end, until stopped.
    pub repeat: bool,
    /// Only these topics (recorded names); all when empty.
    pub topics: Vec<String>,
    /// Recorded name → published name.
    pub remaps: Vec<(String, String)>,
    /// Skip the first seconds of the bag.
    pub start_offset: f64,
    /// Hold the first message until every topic has this many subscribers (0: start at once).
    pub wait_for_subscribers: usize,
    /// The longest the player waits after the last message for its reliable subscribers to
    /// acknowledge everything (a destroyed DDS writer stops resending, so what is unconfirmed
    /// when it exits is lost to them). The wait ends as soon as they have.
    pub ack_timeout: Duration,
}

impl ReplayOptions {
    pub fn new(bag: PathBuf) -> Self {
        ReplayOptions {
            bag,
            rate: 1.0,
            repeat: false,
            topics: Vec::new(),
            remaps: Vec::new(),
            start_offset: 0.0,
            wait_for_subscribers: 0,
            ack_timeout: Duration::from_secs(10),
        }
    }
}

/// How long subscriber counts must stay unchanged before `wait_for_subscribers` lets the first
/// message go.
const SETTLE: Duration = Duration::from_millis(500);

/// Progress of a replay.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReplayStats {
    /// Messages published (over all loops).
    pub published: u64,
    /// Messages one pass publishes.
    pub per_pass: u64,
    /// Passes completed.
    pub passes: u64,
    /// Bytes published.
    pub bytes: u64,
    /// Topics whose subscribers had not acknowledged every message when the player stopped
    /// waiting ([`ReplayOptions::ack_timeout`]): the last ones may be lost to them.
    pub unacknowledged: Vec<Unacknowledged>,
}

/// A replayed topic whose delivery the player could not confirm.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unacknowledged {
    /// The published (remapped) name.
    pub topic: String,
    /// Messages published on it.
    pub published: u64,
    /// Why: the timeout passed, or the rmw implementation cannot tell.
    pub reason: String,
}

/// A topic's publisher and what went out on it.
struct Outlet {
    id: PublisherId,
    /// The published (remapped) name.
    name: String,
    published: u64,
}

/// The QoS a topic is replayed with, as rosbag2's `adapt_offer_to_recorded_offers` picks it:
/// reliability and durability from the recorded publishers (best effort if any was, volatile
/// unless all were transient-local); history from the recording only where it is known (DDS
/// discovery does not carry it, so recorders store `unknown`), else keep last 10. Keep-all when
/// reliable and pacing is left to DDS.
fn replay_qos(topic: &TopicMetadata, unpaced: bool) -> r2r::QosProfile {
    use r2r::qos::{DurabilityPolicy, HistoryPolicy, ReliabilityPolicy};
    let offered: Vec<r2r::QosProfile> = topic
        .offered_qos_profiles
        .iter()
        .map(qos_from_bag)
        .collect();
    let mut q = r2r::QosProfile::default()
        .keep_last(10)
        .reliable()
        .volatile();
    if let Some(first) = offered.first() {
        let known = match first.history {
            HistoryPolicy::KeepAll => true,
            HistoryPolicy::KeepLast => first.depth > 0,
            _ => false,
        };
        if known {
            q.history = first.history.clone();
            q.depth = first.depth;
        }
        if offered
            .iter()
            .any(|p| p.reliability == ReliabilityPolicy::BestEffort)
        {
            q.reliability = ReliabilityPolicy::BestEffort;
        }
        if offered
            .iter()
            .all(|p| p.durability == DurabilityPolicy::TransientLocal)
        {
            q.durability = DurabilityPolicy::TransientLocal;
        }
    }
    if unpaced && q.reliability == ReliabilityPolicy::Reliable {
        q = q.keep_all();
    }
    q
}

/// Replays the bag; returns when it ends and its reliable subscribers acknowledged it (or
/// `ack_timeout` passed: see [`ReplayStats::unacknowledged`]), or on SIGINT/SIGTERM.
/// `progress` sees the counts after every message.
pub fn replay(
    options: ReplayOptions,
    mut progress: impl FnMut(&ReplayStats),
) -> Result<ReplayStats, BagNodeError> {
    if !(options.rate >= 0.0 && options.rate.is_finite()) {
        return Err(BagNodeError::Invalid(format!(
            "--rate {}: give a factor > 0 (1 = recorded speed), or 0 for as fast as subscribers take it",
            options.rate
        )));
    }
    let shutdown = crate::runner::shutdown_flag();
    let reader = BagReader::open(&options.bag)?;
    let metadata = reader.metadata().clone();
    let chosen: HashSet<String> = options.topics.iter().map(|t| absolute(t)).collect();
    for t in &chosen {
        if metadata.topic(t).is_none() {
            let have: Vec<&str> = metadata
                .topics_with_message_count
                .iter()
                .map(|t| t.topic_metadata.name.as_str())
                .collect();
            return Err(BagNodeError::Invalid(format!(
                "{t} is not in {}; it holds {have:?}",
                options.bag.display()
            )));
        }
    }
    let remaps: HashMap<String, String> = options
        .remaps
        .iter()
        .map(|(a, b)| (absolute(a), absolute(b)))
        .collect();

    let mut node = AckedNode::create("arlight_player")?;
    let mut publishers: HashMap<String, Outlet> = HashMap::new();
    let mut stats = ReplayStats::default();
    for t in &metadata.topics_with_message_count {
        let name = &t.topic_metadata.name;
        if !chosen.is_empty() && !chosen.contains(name) {
            continue;
        }
        let out = remaps.get(name).unwrap_or(name);
        let type_name = &t.topic_metadata.type_name;
        let qos = replay_qos(&t.topic_metadata, options.rate == 0.0);
        let id =
            node.create_publisher(out, type_name, qos)
                .map_err(|e| BagNodeError::UnknownType {
                    topic: out.clone(),
                    type_name: type_name.clone(),
                    reason: e.to_string(),
                })?;
        stats.per_pass += t.message_count;
        let outlet = Outlet {
            id,
            name: out.clone(),
            published: 0,
        };
        publishers.insert(name.clone(), outlet);
    }
    if options.wait_for_subscribers > 0 {
        tracing::info!(
            "waiting for {} subscriber(s) on each of {} topic(s)",
            options.wait_for_subscribers,
            publishers.len()
        );
        // Enough subscribers on every topic and no count changed for SETTLE: the publisher
        // side matches first, the subscriber's side a moment later, and what is sent in
        // between is lost to a short history (the sensor node's gate does the same).
        let (mut last, mut since) = (Vec::new(), Instant::now());
        loop {
            let counts: Vec<usize> = publishers
                .values()
                .map(|p| node.subscription_count(p.id).unwrap_or(0))
                .collect();
            if counts != last {
                last = counts;
                since = Instant::now();
            }
            if last.iter().all(|&c| c >= options.wait_for_subscribers) && since.elapsed() >= SETTLE
            {
                break;
            }
            if shutdown.load(Ordering::SeqCst) {
                return Ok(stats);
            }
            // The player has no subscriptions: spinning an empty wait set is an rcl error.
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let filter = (!chosen.is_empty()).then(|| chosen.clone());
    let skip_before = metadata.starting_time.nanoseconds_since_epoch
        + (options.start_offset.max(0.0) * 1e9) as u64;
    'passes: loop {
        let (mut wall_start, mut bag_start) = (None::<Instant>, 0u64);
        for m in reader.messages(filter.clone()) {
            let m = m?;
            if m.log_time < skip_before {
                continue;
            }
            let Some(p) = publishers.get_mut(&m.topic) else {
                continue;
            };
            if options.rate > 0.0 {
                let start = *wall_start.get_or_insert_with(|| {
                    bag_start = m.log_time;
                    Instant::now()
                });
                let offset = (m.log_time.saturating_sub(bag_start) as f64 / options.rate) as u64;
                let due = start + Duration::from_nanos(offset);
                // Sleep in short steps so SIGINT stops a replay with long gaps promptly.
                while let Some(left) = due.checked_duration_since(Instant::now()) {
                    if shutdown.load(Ordering::SeqCst) {
                        break 'passes;
                    }
                    std::thread::sleep(left.min(Duration::from_millis(50)));
                }
            }
            if shutdown.load(Ordering::SeqCst) {
                break 'passes;
            }
            node.publish_raw(p.id, &m.data)
                .map_err(|e| BagNodeError::Publish {
                    topic: m.topic.clone(),
                    reason: e.to_string(),
                })?;
            p.published += 1;
            stats.published += 1;
            stats.bytes += m.data.len() as u64;
            progress(&stats);
        }
        stats.passes += 1;
        if !options.repeat || stats.published == 0 {
            break;
        }
    }
    stats.unacknowledged = wait_for_acks(&node, &publishers, options.ack_timeout, || {
        shutdown.load(Ordering::SeqCst)
    })?;
    Ok(stats)
}

/// Waits until every matched reliable subscriber of every topic acknowledged all it was sent,
/// at most `timeout` in all; returns the topics still unconfirmed then. Waits in short steps
/// so SIGINT/SIGTERM (`stopped`) ends it promptly, without a report: the user asked to stop.
fn wait_for_acks(
    node: &AckedNode,
    publishers: &HashMap<String, Outlet>,
    timeout: Duration,
    stopped: impl Fn() -> bool,
) -> Result<Vec<Unacknowledged>, BagNodeError> {
    const STEP: Duration = Duration::from_millis(100);
    let deadline = Instant::now() + timeout;
    let mut outlets: Vec<&Outlet> = publishers.values().filter(|p| p.published > 0).collect();
    outlets.sort_by(|a, b| a.name.cmp(&b.name));
    let mut unconfirmed = Vec::new();
    for p in outlets {
        let reason = loop {
            if stopped() {
                return Ok(Vec::new());
            }
            let left = deadline.saturating_duration_since(Instant::now());
            let acked = node.wait_for_all_acked(p.id, left.min(STEP)).map_err(|e| {
                BagNodeError::Publish {
                    topic: p.name.clone(),
                    reason: format!("waiting for its subscribers' acknowledgements: {e}"),
                }
            })?;
            match acked {
                Acked::All => break None,
                Acked::Unsupported => {
                    break Some("the rmw implementation cannot report acknowledgements".into())
                }
                Acked::Pending if left <= STEP => {
                    break Some(format!(
                        "not acknowledged within {:.1} s",
                        timeout.as_secs_f64()
                    ))
                }
                Acked::Pending => {}
            }
        };
        if let Some(reason) = reason {
            unconfirmed.push(Unacknowledged {
                topic: p.name.clone(),
                published: p.published,
                reason,
            });
        }
    }
    Ok(unconfirmed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_bag::qos::{Durability, QosProfile, Reliability};

    fn topic(profiles: Vec<QosProfile>) -> TopicMetadata {
        TopicMetadata {
            name: "/t".into(),
            type_name: "std_msgs/msg/String".into(),
            serialization_format: "cdr".into(),
            offered_qos_profiles: profiles,
            type_description_hash: String::new(),
        }
    }

    #[test]
    fn replays_with_the_weakest_offered_qos() {
        use r2r::qos::{DurabilityPolicy, HistoryPolicy, ReliabilityPolicy};
        let latched = QosProfile {
            durability: Durability::TransientLocal,
            depth: 1,
            ..Default::default()
        };
        let q = replay_qos(&topic(vec![latched.clone()]), false);
        assert_eq!(q.durability, DurabilityPolicy::TransientLocal);
        assert_eq!(q.depth, 1);
        let best_effort = QosProfile {
            reliability: Reliability::BestEffort,
            ..Default::default()
        };
        let q = replay_qos(&topic(vec![latched, best_effort]), false);
        assert_eq!(q.reliability, ReliabilityPolicy::BestEffort);
        assert_eq!(q.durability, DurabilityPolicy::Volatile);
        let q = replay_qos(&topic(vec![QosProfile::default()]), true);
        assert_eq!(q.history, HistoryPolicy::KeepAll);
        assert_eq!(
            replay_qos(&topic(vec![]), false).reliability,
            ReliabilityPolicy::Reliable
        );
    }
}
