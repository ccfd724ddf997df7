//! `metadata.yaml`: rosbag2's description of a bag folder, field for field as Jazzy's
//! `rosbag2_storage/yaml.hpp` writes it (version 9), so `ros2 bag`, `rosbags` and every other
//! rosbag2 reader open our bags. Older versions (4-8) are read too.
use crate::error::BagError;
use crate::qos::{self, QosProfile};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The metadata version Jazzy writes (`BagMetadata::version`).
pub const VERSION: u32 = 9;
/// The file name rosbag2 looks for in a bag folder.
pub const FILE_NAME: &str = "metadata.yaml";
/// The storage plugin id of MCAP bags.
pub const STORAGE_MCAP: &str = "mcap";
/// The only serialization rosbag2 records with the rmw implementations we use.
pub const CDR: &str = "cdr";

/// A duration in nanoseconds (`{nanoseconds: N}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct Nanoseconds {
    pub nanoseconds: u64,
}

/// A time point (`{nanoseconds_since_epoch: N}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct TimePoint {
    pub nanoseconds_since_epoch: u64,
}

/// One topic's description (`TopicMetadata`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TopicMetadata {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    pub serialization_format: String,
    #[serde(default, deserialize_with = "qos::profiles::deserialize")]
    pub offered_qos_profiles: Vec<QosProfile>,
    /// RIHS01 hash of the type description (version 7+); empty when unknown.
    #[serde(default)]
    pub type_description_hash: String,
}

/// A topic and how many of its messages the bag holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TopicInformation {
    pub topic_metadata: TopicMetadata,
    pub message_count: u64,
}

/// One storage file (`FileInformation`, version 5+).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileInformation {
    pub path: String,
    pub starting_time: TimePoint,
    pub duration: Nanoseconds,
    pub message_count: u64,
}

/// The whole `rosbag2_bagfile_information` map.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BagMetadata {
    pub version: u32,
    pub storage_identifier: String,
    pub duration: Nanoseconds,
    pub starting_time: TimePoint,
    pub message_count: u64,
    pub topics_with_message_count: Vec<TopicInformation>,
    /// File or message compression done by rosbag2 itself; empty for MCAP, whose chunks carry
    /// their own compression.
    #[serde(default)]
    pub compression_format: String,
    #[serde(default)]
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    #[serde(default)]
    pub files: Vec<FileInformation>,
    /// yaml-cpp writes an empty map as `~`.
    #[serde(default)]
    pub custom_data: Option<BTreeMap<String, String>>,
    #[serde(default)]
    pub ros_distro: String,
}

#[derive(Serialize, Deserialize)]
struct MetadataFile {
    rosbag2_bagfile_information: BagMetadata,
}

impl BagMetadata {
    /// An empty MCAP bag's metadata.
    pub fn new_mcap(ros_distro: &str) -> Self {
        BagMetadata {
            version: VERSION,
            storage_identifier: STORAGE_MCAP.into(),
            duration: Nanoseconds::default(),
            starting_time: TimePoint::default(),
            message_count: 0,
            topics_with_message_count: Vec::new(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: Vec::new(),
            files: Vec::new(),
            custom_data: None,
            ros_distro: ros_distro.into(),
        }
    }

    /// The metadata file of bag folder `dir`.
    pub fn path_in(dir: &Path) -> PathBuf {
        dir.join(FILE_NAME)
    }

    /// Reads `dir/metadata.yaml`.
    pub fn read(dir: &Path) -> Result<Self, BagError> {
        let path = Self::path_in(dir);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                if !dir.is_dir() {
                    return Err(BagError::NoSuchBag { dir: dir.into() });
                }
                let has_mcap = std::fs::read_dir(dir)
                    .map_err(BagError::io(dir))?
                    .filter_map(Result::ok)
                    .any(|e| e.path().extension().is_some_and(|x| x == "mcap"));
                if !has_mcap {
                    return Err(BagError::NotABag { dir: dir.into() });
                }
                return Err(BagError::MissingMetadata { path });
            }
            Err(e) => return Err(BagError::io(&path)(e)),
        };
        Self::parse(&text, &path)
    }

    /// Parses the text of a metadata file (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Self, BagError> {
        let file: MetadataFile = serde_yaml::from_str(text).map_err(|e| BagError::BadMetadata {
            path: path.into(),
            reason: e.to_string(),
        })?;
        let m = file.rosbag2_bagfile_information;
        if m.version > VERSION {
            return Err(BagError::UnsupportedVersion {
                path: path.into(),
                version: m.version,
                max: VERSION,
            });
        }
        if m.storage_identifier != STORAGE_MCAP {
            return Err(BagError::UnsupportedStorage {
                path: path.into(),
                storage: m.storage_identifier,
            });
        }
        Ok(m)
    }

    /// The YAML text of the metadata file.
    pub fn to_yaml(&self) -> String {
        let file = MetadataFile {
            rosbag2_bagfile_information: self.clone(),
        };
        // Plain data with string keys: serialisation cannot fail.
        serde_yaml::to_string(&file).unwrap_or_default()
    }

    /// Writes `dir/metadata.yaml` through a temporary file and a rename, so a reader (or a
    /// recorder killed mid-write) never sees half a file.
    pub fn write(&self, dir: &Path) -> Result<(), BagError> {
        let path = Self::path_in(dir);
        let tmp = dir.join(format!(".{FILE_NAME}.tmp"));
        std::fs::write(&tmp, self.to_yaml()).map_err(BagError::io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(BagError::io(&path))
    }

    /// The end of the last message, ns since the epoch.
    pub fn end_time(&self) -> u64 {
        self.starting_time.nanoseconds_since_epoch + self.duration.nanoseconds
    }

    /// The topic named `name`.
    pub fn topic(&self, name: &str) -> Option<&TopicInformation> {
        self.topics_with_message_count
            .iter()
            .find(|t| t.topic_metadata.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The metadata.yaml of a bag recorded by `ros2 bag record` on Jazzy (mcap, one topic).
    const JAZZY: &str = r#"rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 2999823150
  starting_time:
    nanoseconds_since_epoch: 1718000000123456789
  message_count: 4
  topics_with_message_count:
    - topic_metadata:
        name: /chatter
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 7
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
      message_count: 4
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - rosbag2_2024_06_10-08_13_20_0.mcap
  files:
    - path: rosbag2_2024_06_10-08_13_20_0.mcap
      starting_time:
        nanoseconds_since_epoch: 1718000000123456789
      duration:
        nanoseconds: 2999823150
      message_count: 4
  custom_data: ~
  ros_distro: jazzy
"#;

    #[test]
    fn reads_what_jazzy_writes_and_writes_it_back() {
        let m = BagMetadata::parse(JAZZY, Path::new("b/metadata.yaml")).unwrap();
        assert_eq!(m.version, 9);
        assert_eq!(m.message_count, 4);
        assert_eq!(m.end_time(), 1718000000123456789 + 2999823150);
        let t = m.topic("/chatter").unwrap();
        assert_eq!(t.topic_metadata.type_name, "std_msgs/msg/String");
        assert_eq!(t.topic_metadata.offered_qos_profiles[0].depth, 7);
        assert_eq!(m.files[0].message_count, 4);
        assert_eq!(m.custom_data, None);
        let again = BagMetadata::parse(&m.to_yaml(), Path::new("x")).unwrap();
        assert_eq!(again, m);
    }

    #[test]
    fn errors_name_the_file_and_the_fix() {
        let dir = tempfile::tempdir().unwrap();
        let e = BagMetadata::read(&dir.path().join("nope")).unwrap_err();
        assert!(matches!(e, BagError::NoSuchBag { .. }), "{e}");
        let e = BagMetadata::read(dir.path()).unwrap_err();
        assert!(
            e.to_string().contains("neither metadata.yaml nor .mcap"),
            "{e}"
        );
        std::fs::write(dir.path().join("b_0.mcap"), b"").unwrap();
        let e = BagMetadata::read(dir.path()).unwrap_err().to_string();
        assert!(e.contains("metadata.yaml is missing"), "{e}");
        assert!(e.contains("arlight bag reindex"), "{e}");
        let e = BagMetadata::parse("rosbag2_bagfile_information: {version: 9}", Path::new("m"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not rosbag2 metadata"), "{e}");
        let newer = JAZZY.replace("version: 9", "version: 12");
        let e = BagMetadata::parse(&newer, Path::new("m")).unwrap_err();
        assert!(matches!(
            e,
            BagError::UnsupportedVersion { version: 12, .. }
        ));
        let sqlite = JAZZY.replace("storage_identifier: mcap", "storage_identifier: sqlite3");
        let e = BagMetadata::parse(&sqlite, Path::new("m")).unwrap_err();
        assert!(e.to_string().contains("sqlite3"), "{e}");
    }
}
