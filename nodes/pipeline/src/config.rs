//! One parameter file for the whole pipeline: the same sections, keys and paper defaults as the
//! nodes read (`sensor`, `fusion`, `depth_filter`, `illumination`, `compositor`), validated the
//! same way.
use crate::error::PipelineError;
use arlight_compositor::CompositorConfig;
use arlight_core::config::ConfigFile;
use arlight_depth_filter::DepthFilterConfig;
use arlight_fusion::FusionConfig;
use arlight_illumination::IlluminationConfig;
use arlight_sensor::SensorConfig;
use std::path::Path;

/// Every stage's section.
#[derive(Debug, Clone, Default)]
pub struct PipelineConfig {
    pub sensor: SensorConfig,
    pub fusion: FusionConfig,
    pub depth_filter: DepthFilterConfig,
    pub illumination: IlluminationConfig,
    pub compositor: CompositorConfig,
}

impl PipelineConfig {
    /// Reads `path`; a missing section or key means the paper's value.
    pub fn load(path: &Path) -> Result<Self, PipelineError> {
        Self::from_file(&ConfigFile::load(path)?)
    }

    /// The sections of a loaded file, each validated by its stage.
    pub fn from_file(file: &ConfigFile) -> Result<Self, PipelineError> {
        Ok(Self {
            sensor: SensorConfig::load(file)?,
            fusion: file.validated_section("fusion", FusionConfig::validate)?,
            depth_filter: file.validated_section("depth_filter", DepthFilterConfig::validate)?,
            illumination: file.validated_section("illumination", IlluminationConfig::validate)?,
            compositor: CompositorConfig::from_file(file)?,
        })
    }
}
