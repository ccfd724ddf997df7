//! arlight-sensor: the first stage of Fig. 2b — RGB-D frames from any source, in the shape the
//! sensor node publishes them. No ROS here: the node (arlight-ros) only copies what this crate
//! hands it into messages (arlight-ros `convert` holds the one pixel-encoding implementation), so
//! every source is tested without DDS.
//!
//! - [`frame`]: [`RgbdFrame`] and the [`FrameSource`] interface every source implements.
//! - [`tum`]: TUM RGB-D dataset folders (rgb.txt, depth.txt, groundtruth.txt, calibration.yaml).
//! - [`synthetic`]: the built-in synthetic scenes, rendered as they play, with ground truth.
//! - [`oni`]: .oni recordings — the format, a writer, and a pure-Rust reader.
//! - [`openni2`]: live OpenNI2 devices and OpenNI2's own .oni player, behind one source.
//! - [`pacer`]: when each frame is due (real time, fixed rate, as fast as possible, single step).
//! - [`playback`]: the node's loop without ROS — skip and count bad frames, loop, pace.
//! - [`config`]: the `sensor:` section of a parameter file and [`open_source`], which turns it
//!   into a source.
//! - [`error`]: [`SourceError`], which names the offending file and the fix.
pub mod config;
pub mod error;
pub mod frame;
pub mod oni;
pub mod openni2;
pub mod pacer;
pub mod playback;
pub mod synthetic;
pub mod tum;

pub use config::{open_source, CameraQos, OniReaderKind, SensorConfig, SourceKind, StampSource};
pub use error::{InvalidOption, SourceError};
pub use frame::{FrameSource, GroundTruth, RgbdFrame};
pub use oni::{
    ColorCodec, DepthCodec, OniError, OniReader, OniWriter, OniWriterOptions, RustOniSource,
};
pub use openni2::{OpenNi2Source, VideoModeOptions};
pub use pacer::{Pace, Pacer, Pacing, RateMode};
pub use playback::{Playback, PlaybackStats, Step};
pub use synthetic::{SyntheticOptions, SyntheticSource};
pub use tum::calibration::IntrinsicsPreset;
pub use tum::{TumOptions, TumSource};
