//! OpenNI2 behind one [`FrameSource`]: a live device (PrimeSense, Xtion, Structure; Kinect v1
//! where the user installs a driver) or an .oni recording played by OpenNI2's own file driver.
//!
//! The `openni2` crate initialises the library; devices, streams and frames go through its FFI
//! layer (`openni2-sys`) with the small RAII wrappers of [`ffi`], because the crate's safe layer
//! cannot be used as is: `Stream::read_frame`, `Frame::pixels` and its pixel-format conversion
//! panic on formats it does not know and on size mismatches (here every frame's format and
//! size are checked and a bad frame is an error, so no panic reaches the node);
//! `set_playback_repeat_enabled` passes a 1-byte `bool` where the driver wants a 4-byte
//! `OniBool` (here a `c_int`); and `Device` hides the handle that device properties need.
//!
//! Behind the `openni2` feature (on by default), which links Debian's libOpenNI2. Without it
//! (`--no-default-features`) the crate builds and runs where OpenNI2 is not installed:
//! `source: openni2` and `oni_reader: openni2` are refused with that reason and `auto` plays
//! .oni files with the Rust reader.

#[cfg(feature = "openni2")]
mod device;
#[cfg(feature = "openni2")]
mod ffi;
#[cfg(feature = "openni2")]
pub use device::OpenNi2Source;
#[cfg(feature = "openni2")]
pub use ffi::{device_uris, initialize};
#[cfg(not(feature = "openni2"))]
mod absent;
#[cfg(not(feature = "openni2"))]
pub use absent::{device_uris, initialize, OpenNi2Source};

/// Video mode asked of a live device (both streams; depth is registered to color, so they
/// share one size). A recording plays in the mode it was recorded in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VideoModeOptions {
    /// 640×480 at 30 Hz: the Kinect-class mode the paper ran on.
    pub width: u32,
    pub height: u32,
    pub fps: u32,
}

impl Default for VideoModeOptions {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            fps: 30,
        }
    }
}
