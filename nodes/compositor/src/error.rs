//! Why a frame could not be composited. A stage error: the caller logs it and serves the next
//! frame. A light estimate with confidence 0 is not an error: the frame is still composited,
//! under an ambient-only light (module [`crate::compositor`]), so a user gets a frame every time.
use crate::config::InvalidParameter;
use arlight_core::shading_input::ShadingInputError;
use arlight_illumination::hull::HullError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CompositorError {
    #[error(transparent)]
    Input(#[from] ShadingInputError),
    #[error("configuration: {0}")]
    Config(#[from] InvalidParameter),
    #[error("sampling directions: {0}")]
    Directions(#[from] HullError),
    #[error("virtual object `{object}`: cannot load mesh {path}: {reason}; set compositor.objects[].shape.path to a readable Wavefront .obj file (relative paths start at the working directory)")]
    Mesh {
        object: String,
        path: PathBuf,
        reason: String,
    },
}
