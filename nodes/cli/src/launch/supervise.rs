//! Runs a launch file's nodes as child processes: one process per node (as `ros2 launch` does),
//! their output prefixed with the node name (or written to one log file per node), respawn where
//! asked, and a clean stop — SIGINT to every node, SIGKILL after a grace period — on Ctrl-C or
//! when a node fails.
use super::file::NodeSpec;
use anyhow::{bail, Context, Result};
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Where node output goes.
#[derive(Debug, Clone)]
pub enum Logs {
    /// Our stdout, each line prefixed `[name] `.
    Prefixed,
    /// `DIR/<name>.log`, one file per node.
    Dir(PathBuf),
}

/// The command line that runs `spec` with this program.
pub fn command_line(spec: &NodeSpec) -> Result<Vec<String>> {
    if spec.pkg != "arlight" {
        bail!(
            "node `{}`: package `{}` is not arlight; `arlight launch` starts arlight's executables only (use ros2 launch for others)",
            spec.name, spec.pkg
        );
    }
    let Some(arguments) = super::executables::arguments(&spec.exec) else {
        bail!(
            "node `{}`: arlight has no executable `{}` ({})",
            spec.name,
            spec.exec,
            super::executables::names()
        );
    };
    let mut cmd: Vec<String> = arguments.iter().map(|a| a.to_string()).collect();
    cmd.extend(spec.args.iter().cloned());
    if let Some(autostart) = spec.lifecycle {
        cmd.push("--lifecycle".into());
        if autostart {
            cmd.push("--autostart".into());
        }
    }
    if !spec.composed.is_empty() {
        // The container names each hosted node itself: a `__node` remap would rename them all.
        cmd.extend(super::container::hosted_arguments(&spec.composed));
        return Ok(cmd);
    }
    cmd.push("--ros-args".into());
    let mut remap = |from: &str, to: &str| {
        cmd.push("-r".into());
        cmd.push(format!("{from}:={to}"));
    };
    remap("__node", &spec.name);
    if let Some(ns) = &spec.namespace {
        let ns = if ns.starts_with('/') {
            ns.clone()
        } else {
            format!("/{ns}")
        };
        remap("__ns", &ns);
    }
    for (from, to) in &spec.remaps {
        remap(from, to);
    }
    for (name, value) in &spec.params {
        cmd.push("-p".into());
        cmd.push(format!("{name}:={value}"));
    }
    Ok(cmd)
}

struct Proc {
    spec: NodeSpec,
    child: Option<Child>,
    /// When a respawning node died: start it again at this instant.
    respawn_at: Option<Instant>,
    finished: Option<ExitStatus>,
    starts: u32,
}

/// What ended a node.
#[derive(Debug, Clone)]
pub struct Failure {
    /// Position of the node in the launch file.
    pub index: usize,
    pub name: String,
    pub status: ExitStatus,
}

/// The running graph.
pub struct Graph {
    procs: Vec<Proc>,
    logs: Logs,
}

impl Graph {
    /// Starts every node of `specs`.
    pub fn start(specs: &[NodeSpec], logs: Logs) -> Result<Self> {
        for s in specs {
            command_line(s)?;
        }
        if let Logs::Dir(d) = &logs {
            std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
        }
        let mut graph = Self {
            procs: specs
                .iter()
                .map(|s| Proc {
                    spec: s.clone(),
                    child: None,
                    respawn_at: None,
                    finished: None,
                    starts: 0,
                })
                .collect(),
            logs,
        };
        for i in 0..graph.procs.len() {
            graph.spawn(i)?;
        }
        Ok(graph)
    }

    fn spawn(&mut self, i: usize) -> Result<()> {
        let exe = std::env::current_exe().context("cannot find this program's path")?;
        let spec = &self.procs[i].spec;
        let mut cmd = Command::new(exe);
        cmd.args(command_line(spec)?);
        match &self.logs {
            Logs::Prefixed => {
                cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
            }
            Logs::Dir(d) => {
                let path = d.join(format!("{}.log", spec.name));
                // A fresh log per launch; a respawned node appends to its own.
                let respawned = self.procs[i].starts > 0;
                let f = std::fs::OpenOptions::new()
                    .create(true)
                    .write(true)
                    .append(respawned)
                    .truncate(!respawned)
                    .open(&path)
                    .with_context(|| format!("cannot open {}", path.display()))?;
                cmd.stdout(f.try_clone()?).stderr(f);
            }
        }
        let mut child = cmd
            .spawn()
            .with_context(|| format!("cannot start node `{}`", spec.name))?;
        let name = spec.name.clone();
        if let (Some(out), Some(err)) = (child.stdout.take(), child.stderr.take()) {
            prefix_lines(name.clone(), out);
            prefix_lines(name.clone(), err);
        }
        launcher_say(&format!("{name} started (pid {})", child.id()));
        self.procs[i].child = Some(child);
        self.procs[i].starts += 1;
        Ok(())
    }

    /// Reaps exited nodes and restarts respawning ones. Returns the first node that failed
    /// (non-zero exit or a signal) and is not respawned; a node that exits 0 has finished.
    /// `Ok(None)` with [`Graph::all_finished`] true means every node is done.
    pub fn poll(&mut self) -> Result<Option<Failure>> {
        let now = Instant::now();
        for i in 0..self.procs.len() {
            if self.procs[i].respawn_at.is_some_and(|t| now >= t) {
                self.procs[i].respawn_at = None;
                launcher_say(&format!("respawning {}", self.procs[i].spec.name));
                self.spawn(i)?;
            }
            let p = &mut self.procs[i];
            let Some(child) = p.child.as_mut() else {
                continue;
            };
            let Some(status) = child.try_wait()? else {
                continue;
            };
            p.child = None;
            let name = p.spec.name.clone();
            if p.spec.respawn {
                launcher_say(&format!(
                    "{name} exited ({status}); respawning in {:.1} s",
                    p.spec.respawn_delay_s
                ));
                p.respawn_at = Some(now + Duration::from_secs_f64(p.spec.respawn_delay_s));
            } else if status.success() {
                launcher_say(&format!("{name} finished"));
                p.finished = Some(status);
            } else {
                launcher_say(&format!("{name} FAILED ({status})"));
                p.finished = Some(status);
                return Ok(Some(Failure {
                    index: i,
                    name,
                    status,
                }));
            }
        }
        Ok(None)
    }

    /// The running nodes' names and process ids, for measuring them (`arlight bench --graph`).
    pub fn pids(&self) -> Vec<(String, u32)> {
        self.procs
            .iter()
            .filter_map(|p| Some((p.spec.name.clone(), p.child.as_ref()?.id())))
            .collect()
    }

    pub fn all_finished(&self) -> bool {
        self.procs.iter().all(|p| p.finished.is_some())
    }

    /// SIGINT to every running node (last started first, so consumers outlive nothing they
    /// need), SIGKILL to those still running after `grace`. Returns each node's exit.
    pub fn stop(&mut self, grace: Duration) -> Vec<(String, Option<ExitStatus>)> {
        for p in self.procs.iter_mut().rev() {
            p.respawn_at = None;
            if let Some(c) = &p.child {
                // SAFETY: kill(2) on our own child's pid, which we have not reaped yet.
                unsafe { libc::kill(c.id() as i32, libc::SIGINT) };
            }
        }
        let until = Instant::now() + grace;
        let mut out = Vec::new();
        for p in &mut self.procs {
            let status = match p.child.take() {
                None => p.finished,
                Some(mut c) => loop {
                    match c.try_wait() {
                        Ok(Some(s)) => break Some(s),
                        Ok(None) if Instant::now() < until => {
                            std::thread::sleep(Duration::from_millis(20))
                        }
                        _ => {
                            launcher_say(&format!(
                                "{} did not stop within {grace:?} of SIGINT: killed",
                                p.spec.name
                            ));
                            let _ = c.kill();
                            break c.wait().ok();
                        }
                    }
                },
            };
            p.finished = status;
            out.push((p.spec.name.clone(), status));
        }
        out
    }
}

impl Drop for Graph {
    /// A launcher that fails part-way leaves no node behind.
    fn drop(&mut self) {
        if self.procs.iter().any(|p| p.child.is_some()) {
            self.stop(Duration::from_secs(5));
        }
    }
}

/// The launcher's own lines, prefixed `[launch]`.
pub fn launcher_say(line: &str) {
    let _ = writeln!(std::io::stdout().lock(), "[launch] {line}");
}

fn prefix_lines(name: String, stream: impl std::io::Read + Send + 'static) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            let _ = writeln!(std::io::stdout().lock(), "[{name}] {line}");
        }
    });
}
