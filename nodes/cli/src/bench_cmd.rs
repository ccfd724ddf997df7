//! `arlight bench`: the demo's synthetic sequence (rendered and cached when missing) through the
//! one-process pipeline, timed by the stages' own `tracing` spans ([`arlight_pipeline::bench`]),
//! and printed as the paper's Table 1 (Section 6.3) beside the paper's own rows. Writes
//! `DIR/bench.json`; with `--report`, also the mode's sections of `docs/results.md` (Table 1, and
//! with `--graph` the graph's table).
//!
//! Table 1's Update is the whole frame (its FPS is 1000 / Update), so Update is the total here
//! and the other rows partition it; FPS is 1000 / mean Update. The first `--warmup` frames (the
//! bootstrap frame tracks nothing and integrates into an empty volume) are left out.
use crate::demo::stats::median;
use crate::demo::{cached_sequence, root};
use crate::run_cmd::load_with_overrides;
use anyhow::{Context, Result};
use arlight_pipeline::{
    run_source, FrameTimes, Pipeline, PipelineConfig, Row, RowStats, SpanClock,
};
use arlight_synth::cache::Sequence;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args)]
pub struct BenchArgs {
    /// `full`: the paper's Ours (every pixel); `fast`: OursFast (the illumination stage and the
    /// compositor on the 4×4 grid). Sets `illumination.mode` and `compositor.mode`.
    #[arg(long, value_enum, default_value_t = Mode::Full)]
    mode: Mode,
    /// Frames of the demo's sequence (desk, front_left, Kinect noise) to play.
    #[arg(long, default_value_t = 30)]
    frames: usize,
    /// Frames at the start left out of the statistics.
    #[arg(long, default_value_t = 1)]
    warmup: usize,
    /// Samples per pixel of the renderer, when the sequence is not cached yet.
    #[arg(long, default_value_t = arlight_synth::RenderSettings::default().spp)]
    spp: u32,
    /// Parameter file; `sensor.path` is set to the sequence. A relative path that does not exist
    /// here is looked up under ARLIGHT_ROOT.
    #[arg(long, default_value = "config/demo.yaml")]
    config: PathBuf,
    /// Override a parameter: `--set fusion.volume.resolution=128` (repeatable; YAML values).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output folder for bench.json.
    #[arg(long)]
    out: PathBuf,
    /// Then play the same frames through the five-node graph, one process per node
    /// (launch/bench.launch.yaml) and composed in one container
    /// (launch/bench_composed.launch.yaml), and measure throughput and camera → AR frame latency
    /// at a subscriber.
    #[arg(long)]
    graph: bool,
    /// Also run a peer library on the same frames: `open3d` integrates and ray casts them with
    /// Open3D's VoxelBlockGrid at our voxel size ([`crate::bench_peer`]).
    #[arg(long, value_enum)]
    peer: Option<Peer>,
    /// Also write the table as this mode's section of DIR/results.md (e.g. `--report docs`).
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Peer {
    Open3d,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    Full,
    Fast,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Full => "full",
            Mode::Fast => "fast",
        }
    }

    /// The paper's Table 1 column of this mode (Ours, OursFast; PC with a GeForce 780): FPS, then
    /// Update, Input, Reconstruct, Surface, DynGeo, RadTransfer, LightEst, Rendering in ms.
    fn paper(self) -> (&'static str, [f64; 9]) {
        match self {
            Mode::Full => (
                "Ours",
                [13.98, 71.5, 7.06, 10.9, 12.57, 1.19, 36.22, 2.67, 0.86],
            ),
            Mode::Fast => (
                "OursFast",
                [22.46, 44.53, 7.02, 10.64, 12.6, 1.02, 10.5, 1.8, 0.87],
            ),
        }
    }
}

/// What one bench run measured.
struct Measured {
    mode: Mode,
    width: u32,
    height: u32,
    voxels: u32,
    /// Frames timed (after the warm-up).
    frames: usize,
    update: RowStats,
    rows: Vec<(Row, RowStats)>,
    /// Mean process CPU time per frame (all threads) of Update and of each row, ms.
    update_cpu_ms: f64,
    rows_cpu_ms: Vec<f64>,
    /// Mean self time per frame of each span name, largest first.
    spans: Vec<(&'static str, f64)>,
    fps: f64,
    /// Frames per second with consecutive frames overlapped, and that over one frame at a time
    /// ([`overlapped_fps`]).
    fps_overlapped: f64,
    overlap_gain: f64,
    peak_rss_mb: f64,
    no_estimate: usize,
}

pub fn run(args: BenchArgs, clock: SpanClock) -> Result<()> {
    let root = root();
    let data = cached_sequence(
        &Sequence {
            scene: "desk",
            light: "front_left",
            frames: args.frames,
            spp: args.spp,
        },
        &root,
    )?;
    let config_path = if args.config.is_relative() && !args.config.exists() {
        root.join(&args.config)
    } else {
        args.config.clone()
    };
    let mut file = load_with_overrides(&config_path, &args.set)?;
    file.set("sensor.path", &serde_json::to_string(&data)?)?;
    for stage in ["illumination", "compositor"] {
        file.set(&format!("{stage}.mode"), args.mode.name())?;
    }
    let config = PipelineConfig::from_file(&file)?;
    let source = arlight_sensor::open_source(&config.sensor)?;
    let k = source.intrinsics();
    let mut pipeline = Pipeline::new(&config)?.one_frame_at_a_time();
    let bar = ProgressBar::new(args.frames as u64);
    bar.set_style(
        ProgressStyle::with_template("bench {msg} {bar:30} {pos}/{len} frames [{elapsed}]")
            .context("progress bar template")?,
    );
    bar.set_message(args.mode.name());
    let mut no_estimate = 0;
    let summary = run_source(
        source,
        &mut pipeline,
        Some(args.frames),
        |r| -> Result<()> {
            no_estimate += usize::from(r.light.is_err());
            bar.inc(1);
            Ok(())
        },
    )?;
    let frames: Vec<FrameTimes> = clock.frames().into_iter().skip(args.warmup).collect();
    let overlapped = overlapped_fps(&config, args.frames, args.warmup, &bar)?;
    bar.finish_and_clear();
    if !summary.failed.is_empty() {
        say_err!(
            "{} frames failed in a stage (first: {:.6}: {})",
            summary.failed.len(),
            summary.failed[0].0,
            summary.failed[0].1
        );
    }
    anyhow::ensure!(
        !frames.is_empty(),
        "no frame after the {} warm-up frames was timed ({} processed)",
        args.warmup,
        summary.processed
    );
    let measured = measure(
        &frames,
        args.mode,
        (k.width, k.height),
        config.fusion.volume.resolution,
        no_estimate,
        overlapped,
    );
    let mut table = table(&measured);
    let mut json = json(&measured);
    if let Some(Peer::Open3d) = args.peer {
        let peer =
            crate::bench_peer::open3d(&root, &data, &config.fusion, args.frames, args.warmup)?;
        let span = |name: &str| {
            measured
                .spans
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(0.0, |s| s.1)
        };
        // Our ray cast is the march and the ray starts it begins from.
        let (integrate, raycast) = (span("integrate"), span("raycast") + span("ray_starts"));
        table += "\n";
        table += &crate::bench_peer::table(&peer, integrate, raycast);
        json["peer"] = crate::bench_peer::json(&peer, integrate, raycast);
    }
    say!("{table}");
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let one = crate::bench_graph::OneProcess {
        fps: measured.fps,
        fps_overlapped: measured.fps_overlapped,
    };
    let graph = if args.graph {
        let mut runs = Vec::new();
        for layout in crate::bench_graph::Layout::ALL {
            let logs = args.out.join(format!("graph-logs-{}", layout.key()));
            let g = crate::bench_graph::measure(&crate::bench_graph::GraphRun {
                layout,
                data: &data,
                config: &config_path,
                mode: args.mode.name(),
                set: &args.set,
                frames: args.frames,
                warmup: args.warmup,
                logs: &logs,
            })?;
            json["graph"][layout.key()] = crate::bench_graph::json(&g, one);
            runs.push((layout, g));
        }
        // The layout a user would launch for speed: the lower latency.
        let best = runs
            .iter()
            .map(|(_, g)| g.latency.median_ms)
            .fold(f64::INFINITY, f64::min);
        json["latency_ms_median"] = best.into();
        let graph_table = crate::bench_graph::table(&runs, one);
        say!("{graph_table}");
        Some(graph_table)
    } else {
        None
    };
    let json_path = args.out.join("bench.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    say!("wrote {}", json_path.display());
    if let Some(dir) = &args.report {
        let mode = args.mode.name();
        let mut sections = vec![(
            format!("arlight bench --mode {mode}"),
            format!("Table 1, {mode} mode"),
            table,
        )];
        if let Some(graph_table) = graph {
            sections.push((
                format!("arlight bench --mode {mode} --graph"),
                format!("The graph, {mode} mode"),
                graph_table,
            ));
        }
        for (command, title, body) in sections {
            let path = crate::results_doc::write_section(dir, &command, &title, &body)?;
            say!("wrote the section \"{title}\" of {}", path.display());
        }
    }
    Ok(())
}

/// Rounds of [`throughput`] one frame at a time and overlapped, alternated so that both see
/// the machine in the same state (a shared machine's speed drifts within a minute).
const THROUGHPUT_ROUNDS: usize = 2;

/// Frames per second with consecutive frames overlapped ([`Pipeline::push`]) and its ratio to
/// one frame at a time, both the median of [`THROUGHPUT_ROUNDS`] alternated runs. The spans of
/// overlapped frames interleave across threads, so these runs have a throughput, not Table 1's
/// rows.
fn overlapped_fps(
    config: &PipelineConfig,
    frames: usize,
    warmup: usize,
    bar: &ProgressBar,
) -> Result<(f64, f64)> {
    let (mut fps, mut ratios) = (Vec::new(), Vec::new());
    for _ in 0..THROUGHPUT_ROUNDS {
        let one = throughput(
            Pipeline::new(config)?.one_frame_at_a_time(),
            config,
            frames,
            warmup,
            bar,
        )?;
        let overlapped = throughput(Pipeline::new(config)?, config, frames, warmup, bar)?;
        fps.push(overlapped);
        ratios.push(overlapped / one);
    }
    Ok((median(&fps), median(&ratios)))
}

/// Frames finished per second by `pipeline` on the sequence: the frames after the `warmup`
/// ones over the time from the last warm-up frame's finish (the start, without warm-up) to the
/// last frame's.
fn throughput(
    mut pipeline: Pipeline,
    config: &PipelineConfig,
    frames: usize,
    warmup: usize,
    bar: &ProgressBar,
) -> Result<f64> {
    let source = arlight_sensor::open_source(&config.sensor)?;
    // The run's start, then each frame's finish: frame i is timed from finish i − 1.
    let mut instants = vec![std::time::Instant::now()];
    run_source(source, &mut pipeline, Some(frames), |_| -> Result<()> {
        instants.push(std::time::Instant::now());
        bar.tick();
        Ok(())
    })?;
    let finished = instants.len() - 1;
    anyhow::ensure!(
        finished > warmup,
        "{finished} frames finished in a throughput run: none after {warmup} warm-up frames"
    );
    let span = instants[finished] - instants[warmup];
    Ok((finished - warmup) as f64 / span.as_secs_f64().max(f64::MIN_POSITIVE))
}

fn measure(
    frames: &[FrameTimes],
    mode: Mode,
    (width, height): (u32, u32),
    voxels: u32,
    no_estimate: usize,
    (fps_overlapped, overlap_gain): (f64, f64),
) -> Measured {
    let update = RowStats::of(frames.iter().map(|f| f.update));
    let rows = Row::ALL
        .iter()
        .map(|&row| (row, RowStats::of(frames.iter().map(|f| f.row(row)))))
        .collect();
    let rows_cpu_ms: Vec<f64> = Row::ALL
        .iter()
        .map(|&row| RowStats::of(frames.iter().map(|f| f.cpu_row(row))).mean_ms)
        .collect();
    let mut spans: HashMap<&'static str, Duration> = HashMap::new();
    for f in frames {
        for (name, d) in &f.spans {
            *spans.entry(name).or_default() += *d;
        }
    }
    let n = frames.len() as f64;
    let mut spans: Vec<_> = spans
        .into_iter()
        .map(|(name, d)| (name, d.as_secs_f64() * 1e3 / n))
        .collect();
    spans.sort_by(|a, b| b.1.total_cmp(&a.1));
    Measured {
        mode,
        width,
        height,
        voxels,
        frames: frames.len(),
        fps: 1e3 / update.mean_ms.max(f64::MIN_POSITIVE),
        fps_overlapped,
        overlap_gain,
        update,
        rows,
        update_cpu_ms: rows_cpu_ms.iter().sum(),
        rows_cpu_ms,
        spans,
        peak_rss_mb: crate::bench_graph::peak_rss_mb("self").unwrap_or(f64::NAN),
        no_estimate,
    }
}

/// Table 1 as Markdown: our median, p90 and mean beside the paper's column, then the spans that
/// cost most.
fn table(m: &Measured) -> String {
    let (paper_name, paper) = m.mode.paper();
    let mut t = format!(
        "{} mode, {}×{}, {}³ voxels, {} frames timed{}\n\n",
        m.mode.name(),
        m.width,
        m.height,
        m.voxels,
        m.frames,
        match m.no_estimate {
            0 => String::new(),
            n => format!(" ({n} without a light estimate)"),
        }
    );
    t += &format!(
        "| row | median ms | p90 ms | mean ms | CPU ms (mean) | paper {paper_name} ms |\n"
    );
    t += "|---|---:|---:|---:|---:|---:|\n";
    let line = |t: &mut String, name: &str, s: &RowStats, cpu: f64, paper: Option<f64>| {
        let paper = paper.map_or("–".into(), |p| format!("{p:.2}"));
        let _ = writeln!(
            t,
            "| {name} | {:.1} | {:.1} | {:.1} | {cpu:.1} | {paper} |",
            s.median_ms, s.p90_ms, s.mean_ms
        );
    };
    line(
        &mut t,
        "Update (total)",
        &m.update,
        m.update_cpu_ms,
        Some(paper[1]),
    );
    for (i, ((row, s), cpu)) in m.rows.iter().zip(&m.rows_cpu_ms).enumerate() {
        line(&mut t, row.name(), s, *cpu, paper.get(i + 2).copied());
    }
    let _ = writeln!(t, "| FPS | | | {:.2} | | {:.2} |", m.fps, paper[0]);
    let _ = writeln!(
        t,
        "| FPS, frames overlapped | | | {:.2} ({:.2}×) | | – |",
        m.fps_overlapped, m.overlap_gain
    );
    t += "\nFPS is 1 / the mean Update, one frame after the other. Frames overlapped: the same \
          frames again, the light and the AR frame of each computed while the next is fused \
          (`Pipeline::push`, what `arlight run` and `eval` do), frames finished per second after \
          the warm-up, and (×) over the same count one frame at a time; medians of alternated \
          runs.\n";
    t += "\nCPU ms: process CPU time (all threads) while the frame was in the row; on a machine \
          shared with other work it changes less than the wall times.\n";
    let _ = writeln!(t, "\nPeak RSS {:.0} MB.", m.peak_rss_mb);
    t += "\nSelf time of the costliest spans (mean ms per frame): ";
    let top: Vec<String> = m
        .spans
        .iter()
        .take(10)
        .map(|(name, ms)| format!("{name} {ms:.1}"))
        .collect();
    t += &top.join(", ");
    t.push('\n');
    t
}

fn json(m: &Measured) -> serde_json::Value {
    let stats = |s: &RowStats, cpu: f64| {
        serde_json::json!({
            "median_ms": s.median_ms,
            "p90_ms": s.p90_ms,
            "mean_ms": s.mean_ms,
            "cpu_mean_ms": cpu,
        })
    };
    let mut rows = serde_json::Map::new();
    rows.insert("Update".into(), stats(&m.update, m.update_cpu_ms));
    for ((row, s), cpu) in m.rows.iter().zip(&m.rows_cpu_ms) {
        rows.insert(row.name().into(), stats(s, *cpu));
    }
    let spans: serde_json::Map<String, serde_json::Value> = m
        .spans
        .iter()
        .map(|(name, ms)| ((*name).into(), (*ms).into()))
        .collect();
    serde_json::json!({
        "fps": m.fps,
        "fps_overlapped": m.fps_overlapped,
        "overlap_gain": m.overlap_gain,
        "peak_rss_mb": m.peak_rss_mb,
        "mode": m.mode.name(),
        "width": m.width,
        "height": m.height,
        "voxels": m.voxels,
        "frames": m.frames,
        "frames_without_estimate": m.no_estimate,
        "rows": rows,
        "span_mean_ms": spans,
    })
}
