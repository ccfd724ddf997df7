//! `.oni` recordings, the file format of OpenNI (PrimeSense, Xtion, Structure, Kinect v1 via
//! OpenNI2). Users bring their own recordings, and no sample may be shipped, so the project
//! writes its own ([`OniWriter`]) and checks that OpenNI2's player reads them frame-exact.
//!
//! - [`format`]: the record layout and the 16zT depth codec, in one place.
//! - [`writer`]: [`OniWriter`], RgbdFrames → a file OpenNI2 plays (uncompressed or 16zT depth,
//!   uncompressed or JPEG color).
//! - [`reader`]: [`OniReader`], a pure-Rust player (uncompressed, 16zT depth, JPEG color), so
//!   recordings play without OpenNI2 installed; [`source`]: [`RustOniSource`], it as a
//!   frame source, optionally from a `start_frame`.
//! - [`auto`]: [`choose_reader`], what `oni_reader: auto` plays a file with.
//! - [`digest`]: the side-car SHA-256 the writer leaves and opening verifies.
use std::path::{Path, PathBuf};

pub mod auto;
pub mod digest;
pub mod format;
pub mod reader;
pub mod source;
#[cfg(test)]
mod testing;
pub mod writer;

pub use auto::choose_reader;
pub use reader::{OniReader, StreamInfo};
pub use source::RustOniSource;
pub use writer::{record, ColorCodec, DepthCodec, OniWriter, OniWriterOptions};

/// What went wrong with an .oni file; every message names the file or the byte offset.
#[derive(Debug, thiserror::Error)]
pub enum OniError {
    #[error("{path}: {source}; check the path and the file's permissions")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not an .oni recording: {reason}")]
    NotOni { path: PathBuf, reason: String },
    /// Offset-only form, filled in with the path by [`OniError::at_path`].
    #[error("damaged .oni at byte {offset}: {reason}")]
    Corrupt { offset: u64, reason: String },
    #[error("{path}: damaged at byte {offset}: {reason}; the frames before it were delivered (re-record or re-copy the file)")]
    CorruptFile {
        path: PathBuf,
        offset: u64,
        reason: String,
    },
    #[error("{path}: {reason}")]
    Unsupported { path: PathBuf, reason: String },
    #[error("cannot write {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

impl OniError {
    pub(crate) fn corrupt(offset: u64, reason: &str) -> Self {
        Self::Corrupt {
            offset,
            reason: reason.into(),
        }
    }

    /// Names the file in an offset-only error.
    pub(crate) fn at_path(self, path: &Path) -> Self {
        match self {
            Self::Corrupt { offset, reason } => Self::CorruptFile {
                path: path.to_path_buf(),
                offset,
                reason,
            },
            other => other,
        }
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
