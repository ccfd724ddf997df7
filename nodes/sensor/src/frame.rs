//! One RGB-D frame and the interface every source (TUM folder, OpenNI2 device, .oni file,
//! synthetic scene) implements, so the sensor node has one loop whatever the source.
use crate::error::SourceError;
use arlight_core::{ColorImage, DepthImage, Intrinsics, LightEstimate, Se3, Stamp};

/// A color image and the depth image registered to it (same camera, same pixel grid).
#[derive(Debug, Clone, PartialEq)]
pub struct RgbdFrame {
    /// The source's clock (the color image's stamp; TUM: Unix time).
    pub stamp: Stamp,
    /// 8-bit sRGB, rgb order.
    pub color: ColorImage,
    /// z-depth in metres along the optical axis, NaN = no measurement (REP 118).
    pub depth: DepthImage,
    /// What the source knows to be true for this frame (datasets and synthetic scenes only).
    pub ground_truth: Option<GroundTruth>,
}

/// Ground truth a dataset ships with a frame; evaluation compares our estimates against it.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Maps points of the camera optical frame into the world frame.
    pub t_world_camera: Se3,
    /// The true light of this frame (`lights.json`, via `LightsFile::true_light`), in the same
    /// shape as the illumination stage's estimate so evaluation compares like with like.
    pub light: Option<LightEstimate>,
}

/// A source of RGB-D frames.
///
/// Errors from [`FrameSource::next_frame`] concern one frame only: the source has already moved
/// past it, so the caller logs the error, counts a skipped frame and calls again (a corrupt PNG
/// must not end a recording). Errors that make the whole source unusable surface when it is
/// opened.
pub trait FrameSource: Send {
    /// The camera of both images (depth is registered to color).
    fn intrinsics(&self) -> Intrinsics;

    /// Distortion coefficients (k1, k2, t1, t2, k3) of the `plumb_bob` model, for CameraInfo's
    /// `d`; zeros where the images are already undistorted.
    fn distortion(&self) -> [f64; 5] {
        [0.0; 5]
    }

    /// The next frame, or `None` at the end of a recording.
    fn next_frame(&mut self) -> Result<Option<RgbdFrame>, SourceError>;

    /// How many frames a full pass yields, where the source knows (recordings, not devices).
    fn len_hint(&self) -> Option<usize>;

    /// Starts again from the first frame (loop mode).
    fn rewind(&mut self) -> Result<(), SourceError>;
}
