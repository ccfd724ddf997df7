//! launch_ros's `node_container` entries: several stage nodes (`composable_node`, plugin
//! `arlight::Fusion` …) hosted by one `arlight container` process, each with its own name,
//! namespace, parameters and remaps, as `ros2 launch` loads components into
//! rclcpp_components' container. Here the container is given its nodes on its command line.
use super::file::{known_keys, pairs, str_field, substitute, NodeSpec};
use anyhow::{bail, Context, Result};
use serde_yaml::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// The plugin names of a `composable_node` and the stages they host.
pub const PLUGINS: &[(&str, &str)] = &[
    ("arlight::Sensor", "sensor"),
    ("arlight::Fusion", "fusion"),
    ("arlight::DepthFilter", "depth_filter"),
    ("arlight::Illumination", "illumination"),
    ("arlight::Compositor", "compositor"),
];

/// One `composable_node` of a container, substitutions resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Composed {
    /// The stage (`fusion`, …), from the plugin name.
    pub stage: String,
    /// The node name; the stage's when the entry names none.
    pub name: String,
    /// Its namespace, else the container's.
    pub namespace: Option<String>,
    /// `name, value` as YAML text, for this node only.
    pub params: Vec<(String, String)>,
    /// `from, to`, for this node only.
    pub remaps: Vec<(String, String)>,
}

/// A `node_container` entry as the launcher's process spec.
pub fn container_spec(
    body: &Value,
    vars: &BTreeMap<String, String>,
    here: &Path,
    path: &Path,
) -> Result<NodeSpec> {
    let sub = |s: &str| substitute(s, vars, here);
    let field = |m: &Value, k: &str| -> Result<Option<String>> {
        str_field(m, k, path)?.map(|s| sub(&s)).transpose()
    };
    let known = [
        "pkg",
        "exec",
        "name",
        "namespace",
        "args",
        "composable_node",
        "output",
    ];
    known_keys(body, &known, "node_container", path)?;
    let name = field(body, "name")?.unwrap_or_else(|| "container".into());
    let exec = field(body, "exec")?.unwrap_or_else(|| "container".into());
    let pkg = field(body, "pkg")?.unwrap_or_else(|| "arlight".into());
    if (pkg.as_str(), exec.as_str()) != ("arlight", "container") {
        bail!(
            "launch file {}: node_container `{name}`: `{pkg}` `{exec}` is not arlight's container (pkg: arlight, exec: container)",
            path.display()
        );
    }
    let namespace = field(body, "namespace")?.filter(|n| !n.is_empty());
    let list = body
        .get("composable_node")
        .and_then(Value::as_sequence)
        .filter(|l| !l.is_empty())
        .with_context(|| {
            format!(
                "launch file {}: node_container `{name}` needs a list `composable_node`",
                path.display()
            )
        })?;
    let mut composed = Vec::new();
    for item in list {
        let known = ["pkg", "plugin", "name", "namespace", "param", "remap"];
        known_keys(item, &known, "composable_node", path)?;
        let plugin = field(item, "plugin")?.unwrap_or_default();
        let Some((_, stage)) = PLUGINS.iter().find(|(p, _)| *p == plugin) else {
            let names: Vec<&str> = PLUGINS.iter().map(|(p, _)| *p).collect();
            bail!(
                "launch file {}: node_container `{name}`: plugin `{plugin}` is not one of {}",
                path.display(),
                names.join(", ")
            );
        };
        let node_name = field(item, "name")?.unwrap_or_else(|| stage.to_string());
        composed.push(Composed {
            stage: stage.to_string(),
            namespace: field(item, "namespace")?
                .filter(|n| !n.is_empty())
                .or_else(|| namespace.clone()),
            params: pairs(item, "param", ("name", "value"), &sub, &node_name, path)?,
            remaps: pairs(item, "remap", ("from", "to"), &sub, &node_name, path)?,
            name: node_name,
        });
    }
    Ok(NodeSpec {
        pkg,
        exec,
        name,
        namespace,
        args: field(body, "args")?
            .map(|a| a.split_whitespace().map(str::to_owned).collect())
            .unwrap_or_default(),
        params: Vec::new(),
        remaps: Vec::new(),
        respawn: false,
        respawn_delay_s: 1.0,
        lifecycle: None,
        composed,
    })
}

/// `arlight container`'s arguments for the hosted nodes: `--param NODE:KEY:=VALUE` each, the
/// nodes as `STAGE=/NAMESPACE/NAME`, then `--ros-args` with each node's remaps prefixed by its
/// name (rcl applies `NODE:from:=to` to that node only).
pub fn hosted_arguments(composed: &[Composed]) -> Vec<String> {
    let qualified = |c: &Composed| {
        let ns = c.namespace.as_deref().unwrap_or("").trim_end_matches('/');
        let ns = if ns.is_empty() || ns.starts_with('/') {
            ns.to_owned()
        } else {
            format!("/{ns}")
        };
        format!("{ns}/{}", c.name)
    };
    let mut out = Vec::new();
    for c in composed {
        for (k, v) in &c.params {
            out.push("--param".into());
            out.push(format!("{}:{k}:={v}", qualified(c)));
        }
    }
    out.extend(
        composed
            .iter()
            .map(|c| format!("{}={}", c.stage, qualified(c))),
    );
    out.push("--ros-args".into());
    for c in composed {
        for (from, to) in &c.remaps {
            out.push("-r".into());
            out.push(format!("{}:{from}:={to}", c.name));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::file::LaunchFile;
    use super::*;

    fn load(text: &str) -> Result<LaunchFile> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.launch.yaml");
        std::fs::write(&path, text).unwrap();
        LaunchFile::load(&path, &[])
    }

    const FILE: &str = r#"
launch:
  - arg: {name: mode, default: fast}
  - node_container:
      pkg: arlight
      exec: container
      name: stages
      namespace: robot
      args: "--config c.yaml"
      composable_node:
        - {pkg: arlight, plugin: arlight::Fusion}
        - pkg: arlight
          plugin: arlight::Compositor
          name: ar
          namespace: /viewer
          param:
            - {name: mode, value: "$(var mode)"}
          remap:
            - {from: compositor/image, to: /ar/image}
"#;

    #[test]
    fn hosted_nodes_with_their_own_names_parameters_and_remaps() {
        let f = load(FILE).unwrap();
        let spec = &f.nodes[0];
        assert_eq!(
            (spec.exec.as_str(), spec.name.as_str()),
            ("container", "stages")
        );
        assert_eq!(spec.composed.len(), 2);
        assert_eq!(spec.composed[0].namespace.as_deref(), Some("robot"));
        assert_eq!(spec.composed[1].params, [("mode".into(), "fast".into())]);
        assert_eq!(
            hosted_arguments(&spec.composed),
            [
                "--param",
                "/viewer/ar:mode:=fast",
                "fusion=/robot/fusion",
                "compositor=/viewer/ar",
                "--ros-args",
                "-r",
                "ar:compositor/image:=/ar/image"
            ]
        );
    }

    #[test]
    fn mistakes_are_named() {
        let err = |t: &str| format!("{:#}", load(t).unwrap_err());
        let e = err("launch:\n  - node_container: {name: c, composable_node: [{plugin: x::Y}]}\n");
        assert!(
            e.contains("plugin `x::Y` is not one of arlight::Sensor"),
            "{e}"
        );
        let e = err("launch:\n  - node_container: {name: c}\n");
        assert!(e.contains("needs a list `composable_node`"), "{e}");
        let e = err("launch:\n  - node_container: {pkg: rclcpp_components, exec: component_container, composable_node: [{plugin: arlight::Fusion}]}\n");
        assert!(e.contains("is not arlight's container"), "{e}");
        let e = err("launch:\n  - node_container: {composable_node: [{plugin: arlight::Fusion, extra_arg: []}]}\n");
        assert!(
            e.contains("composable_node attribute `extra_arg` is not supported"),
            "{e}"
        );
    }
}
