//! Why a source could not be opened or a frame could not be read. Every message names the file
//! (or key) at fault and says what to do about it, because the person reading it is usually
//! pointing the sensor at a folder they just downloaded or rendered.
use std::path::PathBuf;

/// A `sensor.*` parameter that parsed but cannot work (a zero speed, a negative tolerance …).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`sensor.{key}` = {value}: {reason}")]
pub struct InvalidOption {
    pub key: &'static str,
    pub value: String,
    pub reason: String,
}

#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error("synthetic source: {0}")]
    Synthetic(String),

    #[error(transparent)]
    Oni(#[from] crate::oni::OniError),

    /// OpenNI2 refused (no device, unknown URI, a stream that will not start …).
    #[error("OpenNI2: {0}")]
    OpenNi2(String),

    #[error("sensor source `{kind}` needs `sensor.path`: set it to {what}")]
    MissingPath {
        kind: &'static str,
        what: &'static str,
    },

    #[error("TUM folder {path} does not exist or is not a folder: set `sensor.path` to a folder holding rgb.txt and depth.txt (or associations.txt)")]
    FolderMissing { path: PathBuf },

    #[error("cannot read {path}: {source}; {fix}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
        fix: &'static str,
    },

    #[error("{path}:{line}: {reason}; {fix}")]
    ListLine {
        path: PathBuf,
        line: usize,
        reason: String,
        fix: &'static str,
    },

    #[error("calibration {path}: {reason}; fix the key there or delete the file to use `sensor.intrinsics`")]
    Calibration { path: PathBuf, reason: String },

    #[error(transparent)]
    Option(#[from] InvalidOption),

    #[error("no frames in {path}: {reason}")]
    NoFrames { path: PathBuf, reason: String },

    #[error(transparent)]
    Trajectory(#[from] arlight_core::pose::TumError),

    #[error(transparent)]
    Lights(#[from] arlight_core::ground_truth::GroundTruthError),

    #[error("cannot decode {path}: {reason}; the file is damaged or not a PNG/JPEG: re-download or re-render it")]
    Decode { path: PathBuf, reason: String },

    #[error("color image {path} is {found}; color must be 8-bit gray, RGB or RGBA (if it is a depth map, the list file names it in the color column)")]
    ColorFormat { path: PathBuf, found: String },

    #[error("depth image {path} is {found}; depth must be a 16-bit single-channel PNG holding metres × depth_scale (0 = no measurement): re-save it as 16-bit grayscale")]
    DepthFormat { path: PathBuf, found: String },

    #[error("image {path} is {width}x{height} but the camera ({origin}) is {expected_width}x{expected_height}: fix width/height there or use images of that size")]
    Size {
        path: PathBuf,
        width: u32,
        height: u32,
        expected_width: u32,
        expected_height: u32,
        origin: String,
    },
}

impl SourceError {
    /// A short stable label for skip counters and the node's summary line.
    pub fn reason(&self) -> &'static str {
        match self {
            Self::Synthetic(_) => "bad_synthetic_scene",
            Self::Oni(crate::oni::OniError::CorruptFile { .. }) => "damaged_oni",
            Self::Oni(_) => "bad_oni",
            Self::OpenNi2(_) => "openni2_error",
            Self::MissingPath { .. } | Self::Option(_) => "bad_parameter",
            Self::FolderMissing { .. } => "missing_folder",
            Self::Io { .. } => "unreadable_file",
            Self::ListLine { .. } => "bad_list_line",
            Self::Calibration { .. } => "bad_calibration",
            Self::NoFrames { .. } => "no_frames",
            Self::Trajectory(_) => "bad_groundtruth",
            Self::Lights(_) => "bad_lights",
            Self::Decode { .. } => "corrupt_image",
            Self::ColorFormat { .. } => "wrong_color_format",
            Self::DepthFormat { .. } => "wrong_depth_format",
            Self::Size { .. } => "wrong_image_size",
        }
    }
}
