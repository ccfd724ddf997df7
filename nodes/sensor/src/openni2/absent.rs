//! What a build without the `openni2` feature offers in place of OpenNI2: the reason, as an
//! error, wherever OpenNI2 is asked for.
use super::VideoModeOptions;
use crate::frame::{FrameSource, RgbdFrame};
use crate::SourceError;
use arlight_core::Intrinsics;
use std::path::Path;

fn not_built() -> SourceError {
    SourceError::OpenNi2(
        "this arlight was built without OpenNI2 (the `openni2` feature of arlight-sensor is off): rebuild with default features after installing libopenni2-dev, or play .oni files with `oni_reader: rust`".into(),
    )
}

/// Always fails: OpenNI2 is not part of this build.
pub fn initialize() -> Result<(), SourceError> {
    Err(not_built())
}

/// Always fails: OpenNI2 is not part of this build.
pub fn device_uris() -> Result<Vec<String>, SourceError> {
    Err(not_built())
}

/// No value of this type exists in a build without OpenNI2; opening one says why.
pub enum OpenNi2Source {}

impl OpenNi2Source {
    pub fn open_device(
        _uri: Option<&str>,
        _mode: VideoModeOptions,
        _camera: Option<Intrinsics>,
    ) -> Result<Self, SourceError> {
        Err(not_built())
    }

    pub fn open_recording(_path: &Path, _camera: Option<Intrinsics>) -> Result<Self, SourceError> {
        Err(not_built())
    }
}

impl FrameSource for OpenNi2Source {
    fn intrinsics(&self) -> Intrinsics {
        match *self {}
    }
    fn next_frame(&mut self) -> Result<Option<RgbdFrame>, SourceError> {
        match *self {}
    }
    fn len_hint(&self) -> Option<usize> {
        match *self {}
    }
    fn rewind(&mut self) -> Result<(), SourceError> {
        match *self {}
    }
}
