//! arlight-bag: rosbag2 bag folders without ROS, so any tool that reads Jazzy's bags (`ros2 bag`,
//! `rosbags`, Foxglove, the `mcap` CLI) reads ours. The ROS side (subscribing, publishing) is
//! `arlight_ros::bag`; this crate is the storage:
//!
//! - [`metadata`]: `metadata.yaml` (version 9) and [`qos`], the offered QoS profiles it stores;
//! - [`definitions`]: full message definitions (with dependencies) from the ament prefix, for
//!   the MCAP schemas;
//! - [`writer`]: MCAP files with the ros2 profile, chunked, optionally zstd, split by size or
//!   duration;
//! - [`crosscheck`]: metadata.yaml against the files' summaries, the files winning;
//! - [`reader`]: the messages of every file in order, with errors that name the file and fix;
//! - [`file_reader`]: one MCAP file's messages that pass their chunk's CRC, and what fails;
//! - [`reindex`]: metadata.yaml rebuilt from the files, truncated files repaired;
//! - [`info`]: the `ros2 bag info` summary.
pub mod crosscheck;
pub mod definitions;
pub mod error;
pub mod file_reader;
pub mod info;
pub mod metadata;
pub mod qos;
pub mod reader;
pub mod reindex;
pub mod writer;

pub use crosscheck::{Disagreement, Mismatch};
pub use definitions::{DefinitionSource, MessageDefinition};
pub use error::BagError;
pub use file_reader::{Damage, Place};
pub use metadata::BagMetadata;
pub use qos::QosProfile;
pub use reader::{BagMessage, BagReader};
pub use reindex::{reindex, ReindexReport};
pub use writer::{BagWriter, TopicSpec, WriterOptions};
