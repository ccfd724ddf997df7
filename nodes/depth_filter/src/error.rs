//! Why a frame could not be filtered. A stage error: the caller logs it and serves the next frame.
use arlight_core::camera::IntrinsicsError;
use arlight_core::config::InvalidParameter;
use arlight_core::gbuffer::GBufferError;
use arlight_core::Image;
use arlight_gpu::GpuError;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FilterError {
    #[error("{what} is {got_w}x{got_h} but {reference} is {w}x{h}: every image of one frame must have the camera's size")]
    SizeMismatch {
        what: &'static str,
        got_w: u32,
        got_h: u32,
        reference: &'static str,
        w: u32,
        h: u32,
    },
    #[error("camera intrinsics: {0}")]
    Intrinsics(#[from] IntrinsicsError),
    #[error("Gv: {0}")]
    Volume(#[from] GBufferError),
    #[error("Gv `{view}` must be the camera's perspective raycast, not an orthographic buffer")]
    NotPerspective { view: String },
    #[error("depth_filter backend wgpu: {0}")]
    Gpu(#[from] GpuError),
}

/// Why a [`crate::DepthFilter`] could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SetupError {
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    #[error("depth_filter.backend = wgpu: {0}")]
    Gpu(#[from] GpuError),
}

/// The (width, height) of an image.
pub fn size<T>(image: &Image<T>) -> (u32, u32) {
    (image.width(), image.height())
}

/// Checks that a `got`-sized image (called `what` in the error) has the `expected` size of
/// `reference`.
pub fn check_size(
    what: &'static str,
    got: (u32, u32),
    reference: &'static str,
    expected: (u32, u32),
) -> Result<(), FilterError> {
    if got == expected {
        return Ok(());
    }
    Err(FilterError::SizeMismatch {
        what,
        got_w: got.0,
        got_h: got.1,
        reference,
        w: expected.0,
        h: expected.1,
    })
}

/// Checks that `image` (called `what` in the error) has the size of `reference_image`.
pub fn same_size<T, U>(
    what: &'static str,
    image: &Image<T>,
    reference: &'static str,
    reference_image: &Image<U>,
) -> Result<(), FilterError> {
    check_size(what, size(image), reference, size(reference_image))
}
