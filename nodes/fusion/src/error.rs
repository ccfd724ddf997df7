//! Why a frame could not be fused. A stage error: the caller logs it and serves the next frame.
use arlight_core::camera::IntrinsicsError;
use arlight_core::config::InvalidParameter;
use arlight_gpu::GpuError;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FusionError {
    #[error("camera intrinsics: {0}")]
    Intrinsics(#[from] IntrinsicsError),
    #[error("depth image is {got_w}x{got_h} but the camera (intrinsics) is {w}x{h}: the camera_info does not describe this image")]
    SizeMismatch {
        got_w: u32,
        got_h: u32,
        w: u32,
        h: u32,
    },
    #[error("colour image is {got_w}x{got_h} but the depth camera is {w}x{h}: colour must be registered to the depth")]
    ColorSizeMismatch {
        got_w: u32,
        got_h: u32,
        w: u32,
        h: u32,
    },
    #[error("depth image has no measurement within {min}–{max} m: nothing to track or integrate")]
    NoDepth { min: f32, max: f32 },
    #[error("fusion backend wgpu: {0}")]
    Gpu(#[from] GpuError),
}

/// Why a [`crate::Fusion`] could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SetupError {
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    #[error("fusion.backend = wgpu: {0}")]
    Gpu(#[from] GpuError),
}
