//! What can go wrong with a bag, each variant naming the file and, where there is one, the fix.
use std::path::PathBuf;

/// Why a bag could not be written, read or summarised.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "{dir} already holds a bag or other files: choose a new output folder (rosbag2 does not \
         overwrite either)"
    )]
    OutputExists { dir: PathBuf },
    #[error("{dir}: no such folder; give the bag folder (the one holding metadata.yaml)")]
    NoSuchBag { dir: PathBuf },
    #[error("{dir} is not a rosbag2 bag: it holds neither metadata.yaml nor .mcap files")]
    NotABag { dir: PathBuf },
    #[error(
        "{path} is missing: this folder is not a complete rosbag2 bag (was the recorder killed?); \
         rebuild it from the .mcap files with `arlight bag reindex {dir}`",
        dir = .path.parent().map(|p| p.display().to_string()).unwrap_or_default()
    )]
    MissingMetadata { path: PathBuf },
    #[error("{path}: not rosbag2 metadata ({reason}); rebuild it with `arlight bag reindex {dir}`",
        dir = .path.parent().map(|p| p.display().to_string()).unwrap_or_default())]
    BadMetadata { path: PathBuf, reason: String },
    #[error("{path}: rosbag2 metadata version {version} is newer than this reader (up to {max})")]
    UnsupportedVersion {
        path: PathBuf,
        version: u32,
        max: u32,
    },
    #[error("{path}: storage `{storage}` is not supported; only `mcap` bags are read")]
    UnsupportedStorage { path: PathBuf, storage: String },
    #[error(
        "{path}: listed in metadata.yaml but missing; restore the file, or run `arlight bag \
         reindex {dir}` to describe only the files that are there",
        dir = .path.parent().map(|p| p.display().to_string()).unwrap_or_default()
    )]
    MissingFile { path: PathBuf },
    #[error(
        "{path}: truncated or corrupt MCAP ({reason}); recover what is readable with \
         `arlight bag reindex {dir}`",
        dir = .path.parent().map(|p| p.display().to_string()).unwrap_or_default()
    )]
    Corrupt { path: PathBuf, reason: String },
    #[error("{path}: {reason}")]
    Mcap { path: PathBuf, reason: String },
    #[error("topic {topic} was not added to the bag before its first message")]
    UnknownTopic { topic: String },
    #[error("topic {topic} is already in the bag with type {existing}, not {new}")]
    TopicTypeClash {
        topic: String,
        existing: String,
        new: String,
    },
    #[error(
        "{path}: topic {topic} has type {metadata} there but {files} in the .mcap files, so replay \
         would publish {files} bytes as {metadata}; rewrite metadata.yaml from the files with \
         `arlight bag reindex {dir}`",
        dir = .path.parent().map(|p| p.display().to_string()).unwrap_or_default()
    )]
    TopicTypeMismatch {
        path: PathBuf,
        topic: String,
        metadata: String,
        files: String,
    },
    #[error("{dir}: no .mcap files to reindex")]
    NothingToReindex { dir: PathBuf },
    #[error(
        "{path}: no space left on device after {written} messages; the bag is unfinished (no \
         metadata.yaml). Free space, then run `arlight bag reindex {dir}`: it recovers the \
         {flushed} messages on disk at the last flush and those of later chunks that reached it",
        dir = .path.parent().map(|p| p.display().to_string()).unwrap_or_default()
    )]
    DiskFull {
        path: PathBuf,
        /// Messages the writer took.
        written: u64,
        /// Messages in the file when it was last flushed.
        flushed: u64,
    },
}

impl BagError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| BagError::Io { path, source }
    }

    pub(crate) fn mcap(path: impl Into<PathBuf>) -> impl FnOnce(mcap::McapError) -> Self {
        let path = path.into();
        // mcap's own message for an I/O error does not say which one.
        move |e| match e {
            mcap::McapError::Io(source) => BagError::Io { path, source },
            e => BagError::Mcap {
                path,
                reason: e.to_string(),
            },
        }
    }
}
