//! `arlight bench --graph`: the bench's sequence through the five stage nodes, launched in each
//! [`Layout`] in turn (one process each, `launch/bench.launch.yaml`; the four processing stages
//! in one container, `launch/bench_composed.launch.yaml`), measured as any user's node at the
//! end of the graph sees it: an observer subscribed to `camera/color/image_raw` and `compositor/image`
//! takes the arrival time of both per stamp. Latency is camera frame → AR frame; throughput is
//! AR frames per second between the first and the last timed arrival. Each node's CPU time over
//! the timed frames and its peak resident set come from /proc, so the table says which process
//! the frames wait for.
use crate::launch::file::LaunchFile;
use crate::launch::supervise::{Graph, Logs};
use anyhow::{bail, Context, Result};
use arlight_core::Stamp;
use arlight_pipeline::RowStats;
use arlight_ros::convert::stamp_from_time;
use arlight_ros::{qos, r2r};
use futures::{FutureExt, Stream, StreamExt};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

/// A node's share of the timed frames.
pub struct NodeUse {
    pub name: String,
    /// CPU time (all threads) per timed frame, ms.
    pub cpu_ms: f64,
    pub peak_rss_mb: f64,
}

/// What the graph run measured.
pub struct GraphMeasured {
    /// AR frames timed (after the warm-up).
    pub frames: usize,
    pub fps: f64,
    /// Camera frame arrival → AR frame arrival at the observer.
    pub latency: RowStats,
    pub nodes: Vec<NodeUse>,
}

/// How the graph's nodes are spread over processes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// Every node its own process.
    Processes,
    /// Fusion, depth filter, illumination and compositor hosted by one `arlight container`.
    Composed,
}

impl Layout {
    pub const ALL: [Layout; 2] = [Layout::Processes, Layout::Composed];

    fn launch_file(self) -> &'static str {
        match self {
            Layout::Processes => "launch/bench.launch.yaml",
            Layout::Composed => "launch/bench_composed.launch.yaml",
        }
    }

    /// The layout's key in bench.json and its column in the table.
    pub fn key(self) -> &'static str {
        match self {
            Layout::Processes => "processes",
            Layout::Composed => "composed",
        }
    }
}

/// What to launch: the sequence, the parameter file, the mode and `--set` overrides.
pub struct GraphRun<'a> {
    pub layout: Layout,
    pub data: &'a Path,
    pub config: &'a Path,
    pub mode: &'a str,
    /// `stage.key=value` overrides, as the one-process bench takes them.
    pub set: &'a [String],
    pub frames: usize,
    pub warmup: usize,
    /// Where the nodes' logs go.
    pub logs: &'a Path,
}

/// Launches the graph, observes `run.frames` AR frames and stops it.
pub fn measure(run: &GraphRun) -> Result<GraphMeasured> {
    let launch_file = crate::demo::root().join(run.layout.launch_file());
    let mut launch = LaunchFile::load(
        &launch_file,
        &[
            ("path".into(), run.data.display().to_string()),
            ("config".into(), run.config.display().to_string()),
            ("mode".into(), run.mode.into()),
        ],
    )?;
    for s in run.set {
        let (key, value) = s
            .split_once('=')
            .with_context(|| format!("--set {s}: expected stage.key=value"))?;
        let (stage, key) = key
            .split_once('.')
            .with_context(|| format!("--set {s}: the key must start with its stage (fusion.…)"))?;
        let param = (key.to_owned(), value.to_owned());
        if let Some(node) = launch.nodes.iter_mut().find(|n| n.exec == stage) {
            node.params.push(param);
        } else if let Some(hosted) = launch
            .nodes
            .iter_mut()
            .flat_map(|n| n.composed.iter_mut())
            .find(|c| c.stage == stage)
        {
            hosted.params.push(param);
        } else {
            bail!("--set {s}: the graph has no {stage} node");
        }
    }
    // The observer listens before the sensor starts, so it sees the first frame.
    let mut observer = Observer::new()?;
    let mut graph = Graph::start(&launch.nodes, Logs::Dir(run.logs.to_path_buf()))?;
    let mut last = Instant::now();
    let mut cpu_at_start: Option<Vec<f64>> = None;
    while observer.arrivals.len() < run.frames {
        observer.poll(Duration::from_millis(20));
        if cpu_at_start.is_none() && observer.arrivals.len() > run.warmup {
            cpu_at_start = Some(cpu_seconds(&graph));
        }
        if observer.arrivals.len() > run.warmup
            && observer.arrivals.last().map(|a| a.1) > Some(last)
        {
            last = Instant::now();
        }
        if let Some(f) = graph.poll()? {
            bail!(
                "the {} node failed ({}); see {}",
                f.name,
                f.status,
                run.logs.join(format!("{}.log", f.name)).display()
            );
        }
        if last.elapsed() > Duration::from_secs(60) {
            bail!(
                "no AR frame for 60 s after {} of {}; see the logs in {}",
                observer.arrivals.len(),
                run.frames,
                run.logs.display()
            );
        }
    }
    let cpu_at_end = cpu_seconds(&graph);
    let rss: Vec<f64> = graph
        .pids()
        .iter()
        .map(|(_, pid)| peak_rss_mb(*pid).unwrap_or(f64::NAN))
        .collect();
    let names: Vec<String> = graph.pids().into_iter().map(|(n, _)| n).collect();
    graph.stop(Duration::from_secs(20));

    let timed = &observer.arrivals[run.warmup.min(observer.arrivals.len() - 1)..];
    let frames = timed.len();
    let span = timed[frames - 1].1.duration_since(timed[0].1).as_secs_f64();
    let cpu_at_start = cpu_at_start.unwrap_or_else(|| vec![0.0; cpu_at_end.len()]);
    // Frames finished inside the CPU window: the first timed one is at its start.
    let per_frame = (frames.saturating_sub(1)).max(1) as f64;
    Ok(GraphMeasured {
        frames,
        fps: if span > 0.0 {
            (frames - 1) as f64 / span
        } else {
            f64::NAN
        },
        latency: RowStats::of(timed.iter().filter_map(|a| a.2)),
        nodes: names
            .into_iter()
            .zip(cpu_at_end.iter().zip(&cpu_at_start))
            .zip(rss)
            .map(|((name, (end, start)), peak_rss_mb)| NodeUse {
                name,
                cpu_ms: (end - start) * 1e3 / per_frame,
                peak_rss_mb,
            })
            .collect(),
    })
}

/// The one-process FPS of the same run: one frame at a time (Table 1's) and with consecutive
/// frames overlapped, as the graph's processes overlap them.
#[derive(Debug, Clone, Copy)]
pub struct OneProcess {
    pub fps: f64,
    pub fps_overlapped: f64,
}

/// The graph's table, one column per layout: throughput beside the one-process FPS of the same
/// run, the latency, and each process's CPU and memory.
pub fn table(runs: &[(Layout, GraphMeasured)], one: OneProcess) -> String {
    let mut t = String::from(
        "The five-node graph: every node its own process (launch/bench.launch.yaml) and the \
         four processing stages in one container (launch/bench_composed.launch.yaml)\n\n",
    );
    let row = |t: &mut String, label: &str, f: &dyn Fn(&GraphMeasured) -> String| {
        let cells: Vec<String> = runs.iter().map(|(_, m)| f(m)).collect();
        let _ = writeln!(t, "| {label} | {} |", cells.join(" | "));
    };
    let keys: Vec<&str> = runs.iter().map(|(l, _)| l.key()).collect();
    let _ = writeln!(t, "| | {} |", keys.join(" | "));
    let _ = writeln!(t, "|---|{}", "---:|".repeat(runs.len()));
    row(&mut t, "AR frames timed", &|m| m.frames.to_string());
    row(&mut t, "FPS (AR frames at the observer)", &|m| {
        format!("{:.2}", m.fps)
    });
    row(&mut t, "one-process FPS, same run", &|_| {
        format!("{:.2}", one.fps)
    });
    row(&mut t, "graph / one-process", &|m| {
        format!("{:.2}", m.fps / one.fps)
    });
    row(&mut t, "one-process FPS, frames overlapped", &|_| {
        format!("{:.2}", one.fps_overlapped)
    });
    row(&mut t, "graph / one-process overlapped", &|m| {
        format!("{:.2}", m.fps / one.fps_overlapped)
    });
    row(&mut t, "camera → AR frame latency, median ms", &|m| {
        format!("{:.0}", m.latency.median_ms)
    });
    row(&mut t, "latency p90 ms", &|m| {
        format!("{:.0}", m.latency.p90_ms)
    });
    let total = |m: &GraphMeasured| m.nodes.iter().map(|n| n.cpu_ms).sum::<f64>();
    row(&mut t, "CPU ms per frame, all processes", &|m| {
        format!("{:.1}", total(m))
    });
    row(&mut t, "peak RSS MB, all processes", &|m| {
        format!("{:.0}", m.nodes.iter().map(|n| n.peak_rss_mb).sum::<f64>())
    });
    t += "\n| layout | process | CPU ms per frame | peak RSS MB |\n|---|---|---:|---:|\n";
    for (layout, m) in runs {
        for n in &m.nodes {
            let _ = writeln!(
                t,
                "| {} | {} | {:.1} | {:.0} |",
                layout.key(),
                n.name,
                n.cpu_ms,
                n.peak_rss_mb
            );
        }
    }
    t
}

pub fn json(m: &GraphMeasured, one: OneProcess) -> serde_json::Value {
    let nodes: serde_json::Map<String, serde_json::Value> = m
        .nodes
        .iter()
        .map(|n| {
            (
                n.name.clone(),
                serde_json::json!({"cpu_ms_per_frame": n.cpu_ms, "peak_rss_mb": n.peak_rss_mb}),
            )
        })
        .collect();
    serde_json::json!({
        "frames": m.frames,
        "fps": m.fps,
        "one_process_fps": one.fps,
        "one_process_fps_overlapped": one.fps_overlapped,
        "latency_ms_median": m.latency.median_ms,
        "latency_ms_p90": m.latency.p90_ms,
        "peak_rss_mb": m.nodes.iter().map(|n| n.peak_rss_mb).sum::<f64>(),
        "nodes": nodes,
    })
}

/// Each running node's CPU time so far (user + system, all threads), seconds.
fn cpu_seconds(graph: &Graph) -> Vec<f64> {
    // SAFETY: sysconf has no preconditions.
    let ticks = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
    graph
        .pids()
        .iter()
        .map(|(_, pid)| {
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            // Fields after the command name (which may hold spaces) start at state; utime and
            // stime are the 14th and 15th fields of the line.
            let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
            let f: Vec<&str> = rest.split_whitespace().collect();
            let field = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
            (field(11) + field(12)) / ticks
        })
        .collect()
}

/// Peak resident set (VmHWM) of process `pid` (a number, or `self`), MB.
pub(crate) fn peak_rss_mb(pid: impl std::fmt::Display) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}

type Images = Box<dyn Stream<Item = r2r::sensor_msgs::msg::Image> + Unpin>;

/// The subscriber at the end of the graph.
struct Observer {
    node: r2r::Node,
    color: Images,
    ar: Images,
    color_at: HashMap<Stamp, Instant>,
    /// Per AR frame: stamp, arrival, latency from its camera frame (when that was seen).
    arrivals: Vec<(Stamp, Instant, Option<Duration>)>,
}

impl Observer {
    fn new() -> Result<Self> {
        let ctx = r2r::Context::create()?;
        let mut node = r2r::Node::create(ctx, "bench_observer", "")?;
        Ok(Self {
            color: Box::new(node.subscribe("camera/color/image_raw", qos::lossless())?),
            ar: Box::new(node.subscribe("compositor/image", qos::lossless())?),
            node,
            color_at: HashMap::new(),
            arrivals: Vec::new(),
        })
    }

    fn poll(&mut self, timeout: Duration) {
        self.node.spin_once(timeout);
        let now = Instant::now();
        while let Some(Some(m)) = self.color.next().now_or_never() {
            self.color_at.insert(stamp_from_time(&m.header.stamp), now);
        }
        while let Some(Some(m)) = self.ar.next().now_or_never() {
            let stamp = stamp_from_time(&m.header.stamp);
            let latency = self.color_at.remove(&stamp).map(|t| now.duration_since(t));
            self.arrivals.push((stamp, now, latency));
        }
    }
}
