//! Why a frame or the pipeline failed, naming the stage: a frame error is logged and the next
//! frame is processed, as a node would.
use arlight_core::config::ConfigError;

#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("sensor: {0}")]
    Sensor(#[from] arlight_sensor::SourceError),
    #[error("fusion: {0}")]
    Fusion(#[from] arlight_fusion::FusionError),
    #[error("depth_filter: {0}")]
    DepthFilter(#[from] arlight_depth_filter::FilterError),
    #[error("illumination: {0}")]
    Illumination(#[from] arlight_illumination::IlluminationError),
    #[error("compositor: {0}")]
    Compositor(#[from] arlight_compositor::CompositorError),
    #[error("{stage}: parameters: {reason}")]
    Invalid { stage: &'static str, reason: String },
}
