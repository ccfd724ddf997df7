//! Why a frame could not be processed. A stage error: the caller logs it and serves the next frame.
//! Too few usable pixels is not an error — the estimate then has confidence 0.
use crate::config::InvalidParameter;
use crate::hull::HullError;
use arlight_core::camera::IntrinsicsError;
use arlight_core::gbuffer::GBufferError;
use arlight_gpu::GpuError;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IlluminationError {
    #[error("Gr: {0}")]
    Gr(#[source] GBufferError),
    #[error("Gr `{view}` must be the camera's perspective buffer, not an orthographic one")]
    NotPerspective { view: String },
    #[error("Gr `{view}` carries no color image Ic: the light fit needs the observed intensities")]
    NoColor { view: String },
    #[error("camera intrinsics of Gr: {0}")]
    Intrinsics(#[from] IntrinsicsError),
    #[error("auxiliary buffer #{index} (`{view}`): {source}")]
    Aux {
        index: usize,
        view: String,
        source: GBufferError,
    },
    #[error("configuration: {0}")]
    Config(#[from] InvalidParameter),
    #[error("sampling directions: {0}")]
    Directions(#[from] HullError),
    #[error("illumination.backend = wgpu: {0}")]
    Gpu(#[from] GpuError),
    #[error("illumination.backend = wgpu tests at most {max} buffers (Gr and {} auxiliary ones), not {views}: pass fewer auxiliary buffers or use backend: cpu", max - 1)]
    TooManyViews { views: usize, max: usize },
}
