//! Launch files in the ROS 2 YAML launch format (launch_ros's `launch: [- arg: …, - node: …]`), so
//! the files in `launch/` with plain nodes also run under `ros2 launch` where a full ROS is
//! installed. Supported: `arg` (name, default, description), `let`, `node` (pkg, exec, name,
//! namespace, args, param, remap, respawn, respawn_delay, output) and `node_container`
//! ([`super::container`]; `ros2 launch` would ask the container for rclcpp_components' load
//! service, which `arlight container` does not serve); substitutions `$(var NAME)`,
//! `$(env NAME)`, `$(env NAME DEFAULT)` and `$(dirname)` (the launch file's folder). Anything
//! else is an error naming the entry, never silently ignored.
use anyhow::{bail, Context, Result};
use serde_yaml::{Mapping, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One node of a launch file, substitutions resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSpec {
    pub pkg: String,
    pub exec: String,
    /// The node name (`-r __node:=`); also the log prefix. Defaults to `exec`.
    pub name: String,
    pub namespace: Option<String>,
    /// Arguments before `--ros-args` (e.g. `--config config/demo.yaml`).
    pub args: Vec<String>,
    /// `-p name:=value`, values as YAML text.
    pub params: Vec<(String, String)>,
    /// `-r from:=to`.
    pub remaps: Vec<(String, String)>,
    pub respawn: bool,
    pub respawn_delay_s: f64,
    /// A `lifecycle_node`: `Some(autostart)`.
    pub lifecycle: Option<bool>,
    /// The nodes a `node_container` hosts (`exec: container`); empty for a plain node.
    pub composed: Vec<super::container::Composed>,
}

/// A parsed launch file.
#[derive(Debug, Clone)]
pub struct LaunchFile {
    pub path: PathBuf,
    pub nodes: Vec<NodeSpec>,
    /// Declared arguments and their resolved values.
    pub args: BTreeMap<String, String>,
}

/// The `arg` entries of a file with their defaults and descriptions, for `--show-args`.
pub fn declared_args(path: &Path) -> Result<Vec<(String, Option<String>, String)>> {
    let entries = entries(path)?;
    let mut out = Vec::new();
    for e in &entries {
        if let Some(a) = e.get("arg") {
            let name = str_field(a, "name", path)?.context("arg without name")?;
            let default = str_field(a, "default", path)?;
            let description = str_field(a, "description", path)?.unwrap_or_default();
            out.push((name, default, description));
        }
    }
    Ok(out)
}

fn entries(path: &Path) -> Result<Vec<Mapping>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read launch file {}", path.display()))?;
    let root: Value = serde_yaml::from_str(&text)
        .with_context(|| format!("launch file {} is not valid YAML", path.display()))?;
    let Some(list) = root.get("launch").and_then(Value::as_sequence) else {
        bail!(
            "launch file {}: the top level must be `launch:` with a list of `- arg:` / `- node:` entries",
            path.display()
        );
    };
    list.iter()
        .enumerate()
        .map(|(i, e)| {
            e.as_mapping().cloned().with_context(|| {
                format!("launch file {}: entry {i} is not a mapping", path.display())
            })
        })
        .collect()
}

pub(super) fn str_field(m: &Value, key: &str, path: &Path) -> Result<Option<String>> {
    match m.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) => Ok(Some(s.clone())),
        Some(v @ (Value::Number(_) | Value::Bool(_))) => Ok(Some(scalar_text(v))),
        Some(_) => bail!("launch file {}: `{key}` must be a string", path.display()),
    }
}

fn scalar_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => serde_yaml::to_string(other)
            .unwrap_or_default()
            .trim_end()
            .to_owned(),
    }
}

impl LaunchFile {
    /// Parses `path` with `overrides` (`name:=value` from the command line) for its args.
    pub fn load(path: &Path, overrides: &[(String, String)]) -> Result<Self> {
        let here = path
            .parent()
            .map(|p| {
                if p.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    p
                }
            })
            .unwrap_or(Path::new("."));
        let mut vars: BTreeMap<String, String> = BTreeMap::new();
        let declared: Vec<String> = declared_args(path)?.into_iter().map(|a| a.0).collect();
        for (k, _) in overrides {
            if !declared.contains(k) {
                bail!(
                    "launch file {} declares no argument `{k}` (it has: {})",
                    path.display(),
                    declared.join(", ")
                );
            }
        }
        let mut nodes = Vec::new();
        let ctx = |what: String| format!("launch file {}: {what}", path.display());
        for (i, entry) in entries(path)?.iter().enumerate() {
            let (kind, body) = entry
                .iter()
                .next()
                .with_context(|| ctx(format!("entry {i} is empty")))?;
            let kind = kind.as_str().unwrap_or_default();
            let sub = |s: &str, vars: &BTreeMap<String, String>| {
                substitute(s, vars, here).with_context(|| ctx(format!("entry {i} ({kind})")))
            };
            match kind {
                "arg" => {
                    let name = str_field(body, "name", path)?
                        .with_context(|| ctx(format!("arg {i} without name")))?;
                    let value = match overrides.iter().rev().find(|(k, _)| *k == name) {
                        Some((_, v)) => v.clone(),
                        None => match str_field(body, "default", path)? {
                            Some(d) => sub(&d, &vars)?,
                            None => bail!(ctx(format!(
                                "argument `{name}` has no default: pass {name}:=VALUE"
                            ))),
                        },
                    };
                    vars.insert(name, value);
                }
                "let" => {
                    let name = str_field(body, "name", path)?
                        .with_context(|| ctx(format!("let {i} without name")))?;
                    let value = str_field(body, "value", path)?.unwrap_or_default();
                    let value = sub(&value, &vars)?;
                    vars.insert(name, value);
                }
                "node" => nodes.push(node_spec(body, &vars, here, path, false)?),
                "lifecycle_node" => nodes.push(node_spec(body, &vars, here, path, true)?),
                "node_container" => nodes.push(super::container::container_spec(
                    body, &vars, here, path,
                )?),
                other => bail!(ctx(format!(
                    "entry {i}: `{other}` is not supported here (arg, let, node, lifecycle_node, node_container are)"
                ))),
            }
        }
        Ok(Self {
            path: path.to_owned(),
            nodes,
            args: vars,
        })
    }
}

/// A `node`, or a `lifecycle_node` (launch_ros's managed node: `--lifecycle`, and with
/// `autostart: true` configured and activated as it starts).
fn node_spec(
    body: &Value,
    vars: &BTreeMap<String, String>,
    here: &Path,
    path: &Path,
    managed: bool,
) -> Result<NodeSpec> {
    let sub = |s: &str| substitute(s, vars, here);
    let field = |k: &str| -> Result<Option<String>> {
        str_field(body, k, path)?.map(|s| sub(&s)).transpose()
    };
    let known = [
        "pkg",
        "exec",
        "name",
        "namespace",
        "args",
        "param",
        "remap",
        "respawn",
        "respawn_delay",
        "output",
        "autostart",
    ];
    let kind = if managed { "lifecycle_node" } else { "node" };
    known_keys(
        body,
        &known[..known.len() - usize::from(!managed)],
        kind,
        path,
    )?;
    let exec = field("exec")?
        .with_context(|| format!("launch file {}: a node without `exec`", path.display()))?;
    let pairs = |key: &str, a: &str, b: &str| pairs(body, key, (a, b), &sub, &exec, path);
    // A flag attribute: absent is false.
    let flag = |key: &str| -> Result<bool> {
        match field(key)?.as_deref() {
            None | Some("false") | Some("False") => Ok(false),
            Some("true") | Some("True") => Ok(true),
            Some(other) => bail!(
                "launch file {}: node `{exec}`: {key} must be true or false, not `{other}`",
                path.display()
            ),
        }
    };
    let autostart = flag("autostart")?;
    if managed && !super::executables::is_stage(&exec) {
        bail!(
            "launch file {}: lifecycle_node `{exec}`: only the stage nodes are managed nodes",
            path.display()
        );
    }
    let respawn = flag("respawn")?;
    let respawn_delay_s = match field("respawn_delay")? {
        None => 1.0,
        Some(s) => s
            .parse::<f64>()
            .ok()
            .filter(|d| d.is_finite() && *d >= 0.0)
            .with_context(|| {
                format!(
                    "launch file {}: node `{exec}`: respawn_delay `{s}` is not seconds ≥ 0",
                    path.display()
                )
            })?,
    };
    Ok(NodeSpec {
        pkg: field("pkg")?.unwrap_or_else(|| "arlight".into()),
        name: field("name")?.unwrap_or_else(|| exec.clone()),
        namespace: field("namespace")?.filter(|n| !n.is_empty()),
        args: field("args")?
            .map(|a| a.split_whitespace().map(str::to_owned).collect())
            .unwrap_or_default(),
        params: pairs("param", "name", "value")?,
        remaps: pairs("remap", "from", "to")?,
        respawn,
        respawn_delay_s,
        lifecycle: managed.then_some(autostart),
        exec,
        composed: Vec::new(),
    })
}

/// The list `key` of `owner`'s entry as (`a`, `b`) pairs, substitutions resolved: a node's
/// `param` (name, value) and `remap` (from, to).
pub(super) fn pairs(
    body: &Value,
    key: &str,
    (a, b): (&str, &str),
    sub: &dyn Fn(&str) -> Result<String>,
    owner: &str,
    path: &Path,
) -> Result<Vec<(String, String)>> {
    let Some(list) = body.get(key) else {
        return Ok(Vec::new());
    };
    let list = list.as_sequence().with_context(|| {
        format!(
            "launch file {}: node `{owner}`: `{key}` must be a list",
            path.display()
        )
    })?;
    list.iter()
        .map(|item| {
            let get = |k: &str| {
                item.get(k).map(scalar_text).with_context(|| {
                    format!(
                        "launch file {}: node `{owner}`: each `{key}` needs `{a}` and `{b}`",
                        path.display()
                    )
                })
            };
            Ok((sub(&get(a)?)?, sub(&get(b)?)?))
        })
        .collect()
}

/// Refuses attributes of an entry outside `known`, naming the one that is not supported.
pub(super) fn known_keys(body: &Value, known: &[&str], what: &str, path: &Path) -> Result<()> {
    if let Some(m) = body.as_mapping() {
        for k in m.keys() {
            let k = k.as_str().unwrap_or_default();
            if !known.contains(&k) {
                bail!(
                    "launch file {}: {what} attribute `{k}` is not supported (known: {})",
                    path.display(),
                    known.join(", ")
                );
            }
        }
    }
    Ok(())
}

/// Resolves `$(var X)`, `$(env X)`, `$(env X DEFAULT)` and `$(dirname)` in `s`.
pub fn substitute(s: &str, vars: &BTreeMap<String, String>, here: &Path) -> Result<String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(start) = rest.find("$(") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let end = after
            .find(')')
            .with_context(|| format!("unclosed substitution in `{s}`"))?;
        let words: Vec<&str> = after[..end].split_whitespace().collect();
        let value = match words.as_slice() {
            ["var", name] => vars.get(*name).cloned().with_context(|| {
                format!("$(var {name}): no argument `{name}` is declared before this use")
            })?,
            ["env", name] => std::env::var(name)
                .with_context(|| format!("$(env {name}): the variable is not set"))?,
            ["env", name, default @ ..] => {
                std::env::var(name).unwrap_or_else(|_| default.join(" "))
            }
            ["dirname"] => here.display().to_string(),
            _ => bail!(
                "substitution `$({})` is not supported (var, env, dirname are)",
                &after[..end]
            ),
        };
        out.push_str(&value);
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.launch.yaml");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    const FILE: &str = r#"
launch:
  - arg: {name: config, default: "$(dirname)/../config/demo.yaml", description: parameter file}
  - arg: {name: ns, default: robot1}
  - node:
      pkg: arlight
      exec: fusion
      namespace: "$(var ns)"
      args: "--config $(var config)"
      respawn: "true"
      param:
        - {name: volume.resolution, value: 128}
        - {name: aux.enabled, value: false}
      remap:
        - {from: camera/depth/image, to: /cam/depth}
  - node: {pkg: arlight, exec: sensor, name: camera}
"#;

    #[test]
    fn nodes_args_params_and_remaps_resolve() {
        let (dir, path) = write(FILE);
        let f = LaunchFile::load(&path, &[("ns".into(), "r2".into())]).unwrap();
        assert_eq!(f.nodes.len(), 2);
        let n = &f.nodes[0];
        assert_eq!(
            (n.pkg.as_str(), n.exec.as_str(), n.name.as_str()),
            ("arlight", "fusion", "fusion")
        );
        assert_eq!(n.namespace.as_deref(), Some("r2"));
        let config = format!("{}/../config/demo.yaml", dir.path().display());
        assert_eq!(n.args, ["--config", config.as_str()]);
        assert_eq!(
            n.params,
            [
                ("volume.resolution".into(), "128".into()),
                ("aux.enabled".into(), "false".into())
            ]
        );
        assert_eq!(
            n.remaps,
            [("camera/depth/image".into(), "/cam/depth".into())]
        );
        assert!(n.respawn);
        assert_eq!(f.nodes[1].name, "camera");
        assert!(!f.nodes[1].respawn);
    }

    #[test]
    fn mistakes_are_named() {
        let (_d, path) = write(FILE);
        let e = LaunchFile::load(&path, &[("nope".into(), "1".into())]).unwrap_err();
        assert!(format!("{e:#}").contains("no argument `nope`"), "{e:#}");
        let (_d, path) = write("launch:\n  - node: {exec: fusion, colour: red}\n");
        let e = LaunchFile::load(&path, &[]).unwrap_err();
        assert!(
            format!("{e:#}").contains("`colour` is not supported"),
            "{e:#}"
        );
        let (_d, path) = write("launch:\n  - include: {file: x}\n");
        assert!(format!("{:#}", LaunchFile::load(&path, &[]).unwrap_err())
            .contains("`include` is not supported"));
        let (_d, path) = write("launch:\n  - node: {exec: \"$(find-pkg-share x)\"}\n");
        assert!(
            format!("{:#}", LaunchFile::load(&path, &[]).unwrap_err()).contains("not supported")
        );
        let (_d, path) = write("nodes: []\n");
        assert!(format!("{:#}", LaunchFile::load(&path, &[]).unwrap_err()).contains("`launch:`"));
    }

    #[test]
    fn lifecycle_nodes_start_managed_and_autostart_when_asked() {
        let (_d, path) = write(
            "launch:\n  - lifecycle_node: {exec: fusion, autostart: true}\n  - lifecycle_node: {exec: compositor}\n",
        );
        let f = LaunchFile::load(&path, &[]).unwrap();
        assert_eq!(f.nodes[0].lifecycle, Some(true));
        assert_eq!(f.nodes[1].lifecycle, Some(false));
        let cmd = super::super::supervise::command_line(&f.nodes[0]).unwrap();
        let ros = cmd.iter().position(|a| a == "--ros-args").unwrap();
        assert_eq!(
            &cmd[..ros],
            ["node", "fusion", "--lifecycle", "--autostart"]
        );
        let cmd = super::super::supervise::command_line(&f.nodes[1]).unwrap();
        assert!(cmd.contains(&"--lifecycle".into()) && !cmd.contains(&"--autostart".into()));
        let err = |text: &str| {
            let (_d, path) = write(text);
            format!("{:#}", LaunchFile::load(&path, &[]).unwrap_err())
        };
        assert!(
            err("launch:\n  - lifecycle_node: {exec: record}\n").contains("only the stage nodes")
        );
        assert!(err("launch:\n  - node: {exec: fusion, autostart: true}\n")
            .contains("attribute `autostart` is not supported"));
    }

    #[test]
    fn env_substitution_with_default() {
        let vars = BTreeMap::new();
        let here = Path::new("/x");
        assert_eq!(
            substitute("a$(env ARLIGHT_SURELY_UNSET b c)d", &vars, here).unwrap(),
            "ab cd"
        );
        assert!(substitute("$(env ARLIGHT_SURELY_UNSET)", &vars, here).is_err());
        assert_eq!(substitute("$(dirname)/f", &vars, here).unwrap(), "/x/f");
    }
}
