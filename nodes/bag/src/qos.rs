//! The offered QoS profiles a bag stores per topic, in rosbag2's version-9 form (policies as the
//! strings `rmw_qos_*_policy_to_str` gives, durations as `{sec, nsec}`), so a player can offer
//! subscribers what the original publishers offered. Older bags wrote the policies as integers
//! and the list as one YAML string; both are read.
use serde::{de, Deserialize, Deserializer, Serialize, Serializer};

/// rmw's "infinite" duration, which Fast DDS reports for unset deadlines and lifespans.
pub const INFINITE: QosDuration = QosDuration {
    sec: 9_223_372_036,
    nsec: 854_775_807,
};

/// A duration as rmw_time_t.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct QosDuration {
    pub sec: u64,
    pub nsec: u64,
}

macro_rules! policy {
    ($(#[$doc:meta])* $name:ident { $($variant:ident = $int:literal, $text:literal;)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $name { $($variant,)* }

        impl $name {
            /// The name rmw gives the policy (`rmw_qos_*_policy_to_str`).
            pub fn as_str(self) -> &'static str {
                match self { $(Self::$variant => $text,)* }
            }
        }

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.as_str())
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                // Version 9 writes names; versions 4-8 wrote the rmw enum's integer.
                #[derive(Deserialize)]
                #[serde(untagged)]
                enum Raw { Int(u64), Text(String) }
                match Raw::deserialize(d)? {
                    $(Raw::Int($int) => Ok(Self::$variant),)*
                    $(Raw::Text(t) if t == $text => Ok(Self::$variant),)*
                    Raw::Int(i) => Err(de::Error::custom(format!(
                        "{} {i} is not an rmw value", stringify!($name)))),
                    Raw::Text(t) => Err(de::Error::custom(format!(
                        "{} `{t}` is not an rmw value", stringify!($name)))),
                }
            }
        }
    };
}

policy!(
    /// rmw_qos_history_policy_t.
    History {
        SystemDefault = 0, "system_default";
        KeepLast = 1, "keep_last";
        KeepAll = 2, "keep_all";
        Unknown = 3, "unknown";
    }
);
policy!(
    /// rmw_qos_reliability_policy_t.
    Reliability {
        SystemDefault = 0, "system_default";
        Reliable = 1, "reliable";
        BestEffort = 2, "best_effort";
        Unknown = 3, "unknown";
        BestAvailable = 4, "best_available";
    }
);
policy!(
    /// rmw_qos_durability_policy_t.
    Durability {
        SystemDefault = 0, "system_default";
        TransientLocal = 1, "transient_local";
        Volatile = 2, "volatile";
        Unknown = 3, "unknown";
        BestAvailable = 4, "best_available";
    }
);
policy!(
    /// rmw_qos_liveliness_policy_t (2, manual-by-node, was removed from rmw).
    Liveliness {
        SystemDefault = 0, "system_default";
        Automatic = 1, "automatic";
        ManualByTopic = 3, "manual_by_topic";
        Unknown = 4, "unknown";
        BestAvailable = 5, "best_available";
    }
);

/// One publisher's offered QoS, field for field as rosbag2 writes it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosProfile {
    pub history: History,
    pub depth: u64,
    pub reliability: Reliability,
    pub durability: Durability,
    pub deadline: QosDuration,
    pub lifespan: QosDuration,
    pub liveliness: Liveliness,
    pub liveliness_lease_duration: QosDuration,
    pub avoid_ros_namespace_conventions: bool,
}

impl Default for QosProfile {
    /// rclcpp's default publisher QoS (keep last 10, reliable, volatile), unset times infinite.
    fn default() -> Self {
        QosProfile {
            history: History::KeepLast,
            depth: 10,
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            deadline: INFINITE,
            lifespan: INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

/// `offered_qos_profiles` of one topic: a YAML list (version 9), or before that a string that
/// holds the YAML list.
pub(crate) mod profiles {
    use super::QosProfile;
    use serde::{de, Deserialize, Deserializer};

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<QosProfile>, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            List(Vec<QosProfile>),
            Text(String),
        }
        match Option::<Raw>::deserialize(d)? {
            None => Ok(Vec::new()),
            Some(Raw::List(l)) => Ok(l),
            Some(Raw::Text(t)) if t.trim().is_empty() => Ok(Vec::new()),
            Some(Raw::Text(t)) => parse(&t).map_err(de::Error::custom),
        }
    }

    /// Parses the YAML text of a profile list (also the MCAP channel's metadata entry).
    pub fn parse(text: &str) -> Result<Vec<QosProfile>, serde_yaml::Error> {
        Ok(serde_yaml::from_str::<Option<Vec<QosProfile>>>(text)?.unwrap_or_default())
    }
}

/// The YAML text of a profile list, as rosbag2_storage_mcap stores it in a channel's
/// `offered_qos_profiles` metadata entry.
pub fn profiles_to_yaml(profiles: &[QosProfile]) -> String {
    if profiles.is_empty() {
        return "[]".into();
    }
    // Serialising plain data structures cannot fail.
    serde_yaml::to_string(profiles).unwrap_or_default()
}

/// Parses a channel's `offered_qos_profiles` entry.
pub fn profiles_from_yaml(text: &str) -> Result<Vec<QosProfile>, serde_yaml::Error> {
    profiles::parse(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_version_9_names_and_reads_old_integers() {
        let p = QosProfile {
            history: History::KeepAll,
            depth: 0,
            reliability: Reliability::BestEffort,
            durability: Durability::TransientLocal,
            ..Default::default()
        };
        let yaml = profiles_to_yaml(std::slice::from_ref(&p));
        assert!(yaml.contains("history: keep_all"), "{yaml}");
        assert!(yaml.contains("reliability: best_effort"), "{yaml}");
        assert!(yaml.contains("durability: transient_local"), "{yaml}");
        assert!(yaml.contains("sec: 9223372036"), "{yaml}");
        assert_eq!(profiles_from_yaml(&yaml).unwrap(), vec![p.clone()]);

        // Humble's form: integers.
        let old = "- history: 2\n  depth: 0\n  reliability: 2\n  durability: 1\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n";
        assert_eq!(profiles_from_yaml(old).unwrap(), vec![p]);
        assert!(profiles_from_yaml("- history: 9").is_err());
        assert_eq!(profiles_from_yaml("[]").unwrap(), vec![]);
    }
}
