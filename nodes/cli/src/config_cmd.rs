//! `arlight config check FILE`: loads a parameter file the way the nodes do and prints every
//! section with the defaults filled in, or the first error naming the file and key.
use anyhow::Result;
use arlight_compositor::CompositorConfig;
use arlight_core::config::{ConfigError, ConfigFile, SECTIONS};
use arlight_depth_filter::DepthFilterConfig;
use arlight_fusion::FusionConfig;
use arlight_illumination::{IlluminationConfig, TransferConfig};
use arlight_ros::params::config_yaml;
use arlight_sensor::SensorConfig;
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Args)]
pub struct ConfigArgs {
    #[command(subcommand)]
    verb: Verb,
}

#[derive(Subcommand)]
enum Verb {
    /// Validate FILE and print the effective parameters of every stage.
    Check { file: PathBuf },
}

/// The effective YAML of one section of [`SECTIONS`], or an error naming the bad key.
fn effective(file: &ConfigFile, section: &str) -> Result<serde_yaml::Value, ConfigError> {
    Ok(match section {
        "sensor" => config_yaml(&SensorConfig::load(file)?),
        "fusion" => config_yaml(&FusionConfig::from_file(file)?),
        "depth_filter" => config_yaml(&DepthFilterConfig::from_file(file)?),
        "transfer" => config_yaml(&TransferConfig::from_file(file)?),
        "illumination" => config_yaml(&IlluminationConfig::from_file(file)?),
        _ => config_yaml(&CompositorConfig::from_file(file)?),
    })
}

/// Loads `path` (which refuses sections no stage knows) and resolves every section.
pub fn check(path: &std::path::Path) -> Result<Vec<(String, serde_yaml::Value)>, ConfigError> {
    let file = ConfigFile::load(path)?;
    SECTIONS
        .iter()
        .map(|s| Ok((s.to_string(), effective(&file, s)?)))
        .collect()
}

pub fn run(args: ConfigArgs) -> Result<()> {
    match args.verb {
        Verb::Check { file } => {
            for (section, value) in check(&file)? {
                say!("{section}:\n{}", indent(&serde_yaml::to_string(&value)?));
            }
            say!("{}: ok", file.display());
            Ok(())
        }
    }
}

fn indent(text: &str) -> String {
    text.lines()
        .map(|l| format!("  {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}
