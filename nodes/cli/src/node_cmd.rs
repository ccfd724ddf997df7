//! `arlight node <stage>`: runs one stage as a ROS 2 node. Arguments after `--ros-args` go to
//! rcl as with any ROS node: `-r from:=to` remaps, `-r __ns:=/robot1` namespaces, `-p key:=value`
//! overrides a parameter (every key of the stage's config section is one).
use anyhow::Result;
use arlight_ros::runner::NodeOptions;
use arlight_ros::{
    compositor_node, depth_filter_node, fusion_node, illumination_node, sensor_node,
};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Stage names as in the config sections and node names.
#[derive(Debug, Clone, Copy, PartialEq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum StageName {
    /// RGB-D frames from OpenNI2, .oni files, TUM folders or the synthetic scenes.
    Sensor,
    /// TSDF volume V, ICP tracking, raycast Gv and auxiliary buffers; /tf and fusion/*.
    Fusion,
    /// D′ merge, D″ joint bilateral median, D‴ median → Gr on `filter/gbuffer`.
    DepthFilter,
    /// SSDO radiance transfer (K, χ) and the SH light fit → illumination/light.
    Illumination,
    /// Differential rendering of the virtual objects into the camera image → compositor/image.
    Compositor,
}

#[derive(Args)]
pub struct NodeArgs {
    stage: StageName,
    /// Parameter file (config/*.yaml); its section for this stage sets the parameters.
    #[arg(long)]
    config: Option<PathBuf>,
    /// A managed node: starts unconfigured and processes frames only while a lifecycle
    /// manager (or `ros2 lifecycle set`) has it active.
    #[arg(long)]
    lifecycle: bool,
    /// With `--lifecycle`: configure and activate at start, as launch_ros's `autostart` does.
    #[arg(long, requires = "lifecycle")]
    autostart: bool,
    /// `--ros-args …`: remaps, namespace, parameter overrides (read by rcl).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    ros_args: Vec<String>,
}

pub fn run(args: NodeArgs) -> Result<()> {
    if let Some(first) = args.ros_args.first().filter(|a| *a != "--ros-args") {
        anyhow::bail!("unexpected argument `{first}`: ROS arguments start with --ros-args");
    }
    args.stage.run(&NodeOptions {
        lifecycle: args.lifecycle,
        autostart: args.autostart,
        ..NodeOptions::from_file(args.config.as_deref())
    })
}

impl StageName {
    /// The stage's config section, also its node's default name.
    pub fn section(self) -> &'static str {
        match self {
            StageName::Sensor => "sensor",
            StageName::Fusion => "fusion",
            StageName::DepthFilter => "depth_filter",
            StageName::Illumination => "illumination",
            StageName::Compositor => "compositor",
        }
    }

    /// Runs this stage's node until SIGINT.
    pub fn run(self, options: &NodeOptions) -> Result<()> {
        match self {
            StageName::Sensor => sensor_node::run(options).map(|_| ())?,
            StageName::Fusion => fusion_node::run(options)?,
            StageName::DepthFilter => depth_filter_node::run(options).map(|_| ())?,
            StageName::Illumination => illumination_node::run(options)?,
            StageName::Compositor => compositor_node::run(options).map(|_| ())?,
        }
        Ok(())
    }
}
