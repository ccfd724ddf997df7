//! Why a frame could not be processed. A stage error: the caller logs it and serves the next frame.
//! Too few usable pixels is not an error — the estimate then has confidence 0.
use crate::config::InvalidParameter;
use crate::hull::HullError;
use arlight_core::shading_input::ShadingInputError;
use arlight_gpu::GpuError;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IlluminationError {
    #[error(transparent)]
    Input(#[from] ShadingInputError),
    #[error("configuration: {0}")]
    Config(#[from] InvalidParameter),
    #[error("sampling directions: {0}")]
    Directions(#[from] HullError),
    #[error("illumination.backend = wgpu: {0}")]
    Gpu(#[from] GpuError),
    #[error("illumination.backend = wgpu tests at most {max} buffers (Gr and {} auxiliary ones), not {views}: pass fewer auxiliary buffers or use backend: cpu", max - 1)]
    TooManyViews { views: usize, max: usize },
}
