//! `arlight container [--config FILE] [--param NODE:KEY:=VALUE …] STAGE[=NAME] … [--ros-args …]`:
//! several stage nodes in one process, as a composable-node container hosts components
//! (rclcpp_components, nvblox_ros). Each is still a ROS node with its own name, topics and
//! parameters, so a launch file can record, replace or move any of them; in one process they
//! share one DDS participant's threads and one rayon pool instead of contending for the cores
//! as five processes. rcl's `--ros-args` apply to every hosted node (a `-r NODE:from:=to` remap
//! only to NODE); `-p` would reach every node, so a hosted node's parameters are given with
//! `--param NODE:KEY:=VALUE`.
use crate::node_cmd::StageName;
use anyhow::{bail, Context, Result};
use arlight_ros::params::value_from_yaml;
use arlight_ros::runner::{self, NodeOptions};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::thread::JoinHandle;
use std::time::Duration;

#[derive(Args)]
pub struct ContainerArgs {
    /// Parameter file (config/*.yaml) every hosted node reads its section from.
    #[arg(long)]
    config: Option<PathBuf>,
    /// `NODE:KEY:=VALUE`: parameter KEY of hosted node NODE (its name), as YAML.
    #[arg(long = "param", value_name = "NODE:KEY:=VALUE")]
    params: Vec<String>,
    /// Every hosted node is a managed node ([`arlight_ros::lifecycle`]).
    #[arg(long)]
    lifecycle: bool,
    /// The nodes: a stage (sensor, fusion, depth_filter, illumination, compositor), named after
    /// it or `STAGE=NAME` / `STAGE=/NAMESPACE/NAME`; then `--ros-args …` for rcl.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, required = true)]
    nodes: Vec<String>,
}

/// One hosted node.
#[derive(Debug, PartialEq)]
struct Hosted {
    stage: StageName,
    name: String,
    namespace: Option<String>,
}

impl Hosted {
    /// `STAGE`, `STAGE=NAME` or `STAGE=/NAMESPACE/NAME`.
    fn parse(spec: &str) -> Result<Self> {
        let (stage, rename) = match spec.split_once('=') {
            Some((s, n)) => (s, Some(n)),
            None => (spec, None),
        };
        let stage = StageName::from_str(stage, false).map_err(|_| {
            anyhow::anyhow!(
                "`{spec}`: no stage `{stage}` (sensor, fusion, depth_filter, illumination, compositor)"
            )
        })?;
        let (namespace, name) = match rename {
            None => (None, stage.section().to_owned()),
            Some(n) => match n.rsplit_once('/') {
                Some((ns, name)) => (Some(ns).filter(|ns| !ns.is_empty()), name.to_owned()),
                None => (None, n.to_owned()),
            },
        };
        let valid = |s: &str| {
            !s.is_empty()
                && !s.starts_with(|c: char| c.is_ascii_digit())
                && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        };
        if !valid(&name) || namespace.is_some_and(|ns| !ns.split('/').skip(1).all(valid)) {
            bail!("`{spec}`: a node name is letters, digits and `_`, optionally after /NAMESPACE/");
        }
        Ok(Self {
            stage,
            name,
            namespace: namespace.map(str::to_owned),
        })
    }

    fn qualified(&self) -> String {
        format!("{}/{}", self.namespace.as_deref().unwrap_or(""), self.name)
    }
}

/// Splits the trailing arguments at `--ros-args` (rcl reads those from the process's argv).
fn node_specs(args: &[String]) -> &[String] {
    let end = args
        .iter()
        .position(|a| a == "--ros-args")
        .unwrap_or(args.len());
    &args[..end]
}

/// The hosted nodes with their options, or an error naming the spec that cannot work.
fn plan(args: &ContainerArgs) -> Result<Vec<(Hosted, NodeOptions)>> {
    let specs = node_specs(&args.nodes);
    if specs.is_empty() {
        bail!("no node to host: name stages before --ros-args, e.g. `fusion depth_filter`");
    }
    let mut nodes: Vec<(Hosted, NodeOptions)> = Vec::new();
    for spec in specs {
        let hosted = Hosted::parse(spec)?;
        if nodes
            .iter()
            .any(|(h, _)| h.qualified() == hosted.qualified())
        {
            bail!(
                "two hosted nodes are called {}: rename one with STAGE=NAME",
                hosted.qualified()
            );
        }
        let options = NodeOptions {
            config_file: args.config.clone(),
            name: Some(hosted.name.clone()),
            namespace: hosted.namespace.clone(),
            overrides: Vec::new(),
            lifecycle: args.lifecycle,
            autostart: false,
        };
        nodes.push((hosted, options));
    }
    for p in &args.params {
        let parsed = p
            .split_once(':')
            .and_then(|(node, rest)| rest.split_once(":=").map(|(k, v)| (node, k, v)));
        let Some((node, key, value)) = parsed else {
            bail!("--param `{p}`: expected NODE:KEY:=VALUE");
        };
        let Some((_, options)) = nodes
            .iter_mut()
            .find(|(h, _)| h.name == node || h.qualified() == node)
        else {
            bail!("--param `{p}`: this container hosts no node `{node}`");
        };
        options
            .overrides
            .push((key.to_owned(), value_from_yaml(value)));
    }
    Ok(nodes)
}

pub fn run(args: ContainerArgs) -> Result<()> {
    let nodes = plan(&args)?;
    // Topics between the hosted nodes travel in memory.
    arlight_ros::local::host(nodes.len());
    let mut running: Vec<(String, JoinHandle<Result<()>>)> = Vec::new();
    for (hosted, options) in nodes {
        let name = hosted.qualified();
        let span_name = name.clone();
        let handle = std::thread::Builder::new()
            .name(hosted.name.clone())
            .spawn(move || {
                let _span = tracing::info_span!("node", name = %span_name).entered();
                hosted.stage.run(&options)
            })
            .with_context(|| format!("cannot start a thread for node {name}"))?;
        running.push((name, handle));
    }
    // A node that stops with an error stops the others (as `arlight launch` stops a graph
    // whose node failed); the container then exits with that error.
    let mut failure: Option<anyhow::Error> = None;
    while !running.is_empty() {
        let Some(i) = running.iter().position(|(_, h)| h.is_finished()) else {
            std::thread::sleep(Duration::from_millis(50));
            continue;
        };
        let (name, handle) = running.swap_remove(i);
        let result = match handle.join() {
            Ok(r) => r,
            Err(_) => Err(anyhow::anyhow!("panicked")),
        };
        if let Err(e) = result {
            tracing::error!("node {name} stopped: {e:#}; stopping the other hosted nodes");
            runner::request_shutdown();
            failure.get_or_insert(e.context(format!("hosted node {name}")));
        }
    }
    failure.map_or(Ok(()), Err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_ros::r2r::ParameterValue;

    fn args(params: &[&str], nodes: &[&str]) -> ContainerArgs {
        ContainerArgs {
            config: None,
            lifecycle: false,
            params: params.iter().map(|s| s.to_string()).collect(),
            nodes: nodes.iter().map(|s| s.to_string()).collect(),
        }
    }

    #[test]
    fn nodes_names_namespaces_and_their_own_parameters() {
        let plan = plan(&args(
            &["light:mode:=fast", "/robot/comp:tone_map:=reinhard"],
            &[
                "fusion",
                "illumination=light",
                "compositor=/robot/comp",
                "--ros-args",
                "-r",
                "x:=y",
            ],
        ))
        .unwrap();
        let names: Vec<String> = plan.iter().map(|(h, _)| h.qualified()).collect();
        assert_eq!(names, ["/fusion", "/light", "/robot/comp"]);
        assert_eq!(plan[1].0.stage, StageName::Illumination);
        assert_eq!(plan[0].1.overrides, vec![]);
        assert_eq!(
            plan[1].1.overrides,
            vec![("mode".into(), ParameterValue::String("fast".into()))]
        );
        assert_eq!(plan[2].1.namespace.as_deref(), Some("/robot"));
        assert_eq!(plan[2].1.name.as_deref(), Some("comp"));
    }

    #[test]
    fn mistakes_are_named() {
        let err = |p: &[&str], n: &[&str]| plan(&args(p, n)).unwrap_err().to_string();
        assert!(err(&[], &["fuson"]).contains("no stage `fuson`"));
        assert!(err(&[], &["fusion", "fusion"]).contains("two hosted nodes are called /fusion"));
        assert!(err(&["compositor:mode:=fast"], &["fusion"]).contains("hosts no node"));
        assert!(err(&["fusion.mode=fast"], &["fusion"]).contains("NODE:KEY:=VALUE"));
        assert!(err(&[], &["fusion=9x"]).contains("a node name is"));
        assert!(err(&[], &["--ros-args"]).contains("no node to host"));
    }
}
