//! `arlight launch FILE [name:=value …]`: runs a ROS 2 YAML launch file (the files in `launch/`)
//! without launch_ros, which is not on PyPI: each node its own process with its params, remaps,
//! name and namespace; output prefixed by node name; respawn where the file asks. Ctrl-C (or
//! SIGTERM) stops every node with SIGINT; a node that fails stops the rest, and the exit code
//! says which: 100 + its position in the file (0-based). Exit 0 after Ctrl-C or when every node
//! finished on its own.
pub mod container;
pub mod executables;
pub mod file;
pub mod supervise;

use anyhow::{bail, Context, Result};
use clap::Args;
use file::LaunchFile;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use supervise::{launcher_say, Graph, Logs};

#[derive(Args)]
pub struct LaunchArgs {
    /// A launch file (launch/*.launch.yaml).
    file: PathBuf,
    /// Launch arguments, `name:=value`.
    args: Vec<String>,
    /// Print the file's arguments with their defaults and exit.
    #[arg(long)]
    show_args: bool,
    /// Write each node's output to DIR/<name>.log instead of prefixing it here.
    #[arg(long, value_name = "DIR")]
    log_dir: Option<PathBuf>,
    /// Seconds a node gets to stop after SIGINT before it is killed.
    #[arg(long, default_value_t = 10.0)]
    grace: f64,
}

/// Splits `name:=value` launch arguments.
pub fn parse_overrides(args: &[String]) -> Result<Vec<(String, String)>> {
    args.iter()
        .map(|a| {
            a.split_once(":=")
                .map(|(k, v)| (k.to_owned(), v.to_owned()))
                .with_context(|| format!("launch argument `{a}`: expected name:=value"))
        })
        .collect()
}

pub fn run(args: LaunchArgs) -> Result<()> {
    if args.show_args {
        for (name, default, description) in file::declared_args(&args.file)? {
            let default = default.map_or("(required)".into(), |d| format!("default `{d}`"));
            say!("{name}: {description} — {default}");
        }
        return Ok(());
    }
    if !(args.grace.is_finite() && args.grace >= 0.0) {
        bail!("--grace {}: expected seconds ≥ 0", args.grace);
    }
    let launch = LaunchFile::load(&args.file, &parse_overrides(&args.args)?)?;
    if launch.nodes.is_empty() {
        bail!("launch file {} starts no node", args.file.display());
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .context("cannot install the Ctrl-C handler")?;
    let shown: Vec<String> = launch
        .args
        .iter()
        .map(|(k, v)| format!("{k}:={v}"))
        .collect();
    launcher_say(&format!("{} {}", launch.path.display(), shown.join(" ")));
    let logs = args.log_dir.map_or(Logs::Prefixed, Logs::Dir);
    let mut graph = Graph::start(&launch.nodes, logs)?;
    let grace = Duration::from_secs_f64(args.grace);
    let failure = loop {
        if stop.load(Ordering::SeqCst) {
            launcher_say("stopping (Ctrl-C)");
            break None;
        }
        if let Some(f) = graph.poll()? {
            break Some(f);
        }
        if graph.all_finished() {
            launcher_say("every node finished");
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let exits = graph.stop(grace);
    let unclean: Vec<String> = exits
        .iter()
        .filter(|(_, s)| !s.is_some_and(|s| s.success() || interrupted(&s)))
        .map(|(n, s)| format!("{n} ({})", s.map_or("unknown".into(), |s| s.to_string())))
        .collect();
    match failure {
        Some(f) => {
            launcher_say(&format!(
                "node `{}` (#{} in {}) failed with {}; stopped the rest",
                f.name,
                f.index,
                args.file.display(),
                f.status
            ));
            std::process::exit(100 + f.index.min(27) as i32);
        }
        None if !unclean.is_empty() => bail!("nodes did not stop cleanly: {}", unclean.join(", ")),
        None => {
            launcher_say("all nodes stopped");
            Ok(())
        }
    }
}

/// A node that died of our SIGINT stopped as asked.
fn interrupted(s: &std::process::ExitStatus) -> bool {
    use std::os::unix::process::ExitStatusExt;
    s.signal() == Some(libc::SIGINT)
}
