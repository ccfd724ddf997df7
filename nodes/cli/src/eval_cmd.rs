//! `arlight eval`: the evaluation of Section 6.2 / Fig. 8.
//!
//! - `arlight eval DATASET… --out DIR`: every TUM-layout folder through the one-process pipeline
//!   (arlight-pipeline), compared with its ground truth where it has one; writes results.json,
//!   trajectories, pictures and report.md (arlight-eval `report`).
//! - `arlight eval --suite default --out DIR`: renders the evaluation suite with arlight-synth
//!   (cached in target/eval-cache/) and evaluates it the same way.
//! - `arlight eval --ar DATASET… --out DIR`: also runs the compositor and scores each AR frame per
//!   region against the dataset's truth of inserting the virtual objects (rgb_ar/, written by
//!   `arlight synth --ar-objects`), and the same frames under the true light and through the
//!   paper's path; pictures in DIR/<sequence>/ar/, ar_true_light/ and ar_paper/.
//! - `arlight eval --suite ar --out DIR`: the AR check on the desk under side, front and back
//!   lamps, rendered with the config's virtual objects made real.
//! - `--report DIR` (any of the above) also writes the summary tables as a section of
//!   DIR/results.md.
//! - `arlight eval --graph [--namespace NS] --out DIR`: listens to a running graph instead (its
//!   sensor playing a dataset), and evaluates what the stages publish.
//! - `arlight eval --tum-ate EST GT`: ATE and RPE of any two TUM trajectory files, printed as
//!   evo prints them (tests/eval_evo.rs holds the numbers to evo's).
mod ar_frames;
mod bag;
mod graph;
mod run;
mod suite;

use anyhow::{bail, Context, Result};
use arlight_core::pose::read_tum_trajectory;
use arlight_eval::metrics::{self, ErrorStats};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// How much work an evaluation does (the suite's sizes are in [`suite`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// Datasets: at most 60 frames each. Suites: short renders (default: 4 spp; ar: 6 frames
    /// at 32 spp).
    Fast,
    /// Datasets: every frame. Suites: longer renders (default: 16 spp; ar: 30 frames at 64
    /// spp).
    Full,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Fast => "fast",
            Mode::Full => "full",
        }
    }
}

#[derive(Args)]
pub struct EvalArgs {
    /// TUM-layout dataset folders (rgb.txt, depth.txt, calibration.yaml; groundtruth.txt,
    /// lights.json and depth_gt/ are used when present), or rosbag2 bag folders with the camera
    /// topics (and ground_truth/pose, ground_truth/light when recorded).
    datasets: Vec<PathBuf>,
    /// Evaluate a generated suite instead of (or besides) folders: `default` (light, tracking,
    /// depth) or `ar` (the AR check under side, front and back lamps; implies `--ar`).
    #[arg(long)]
    suite: Option<String>,
    #[arg(long, value_enum, default_value = "fast")]
    mode: Mode,
    /// Parameter file for the pipeline's stages (sections fusion, depth_filter, illumination;
    /// the sensor section's TUM options); the paper's values when absent.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Stop each sequence after this many frames (overrides the mode's limit).
    #[arg(long)]
    frames: Option<usize>,
    /// Output folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the summary tables as this evaluation's section of DIR/results.md (e.g.
    /// `--report docs`).
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Also check the AR frames: run the compositor with the config's virtual objects and score
    /// each AR frame per region against the dataset's rgb_ar/ (`arlight synth --ar-objects`).
    #[arg(long)]
    ar: bool,
    /// Evaluate a running graph: listen to its fusion, illumination and ground-truth topics.
    #[arg(long)]
    graph: bool,
    /// Namespace of the running graph (`--graph`), e.g. `robot1`.
    #[arg(long, default_value = "")]
    namespace: String,
    /// With `--graph`: stop when nothing arrived for this many seconds.
    #[arg(long, default_value_t = 10.0)]
    idle_timeout: f64,
    /// Compute ATE/RPE of two TUM trajectory files (estimate, ground truth) and print them.
    #[arg(long, num_args = 2, value_names = ["EST", "GT"])]
    tum_ate: Option<Vec<PathBuf>>,
    /// RPE step in frames (evo_rpe's `--delta`, default 1).
    #[arg(long, default_value_t = 1)]
    delta: usize,
    /// Largest stamp difference at which poses associate, seconds (evo's `--t_max_diff`).
    #[arg(long, default_value_t = metrics::MAX_STAMP_DIFFERENCE)]
    t_max_diff: f64,
}

pub fn run(args: EvalArgs) -> Result<()> {
    if let Some(files) = &args.tum_ate {
        return tum_ate(&files[0], &files[1], args.delta, args.t_max_diff);
    }
    let Some(out) = args.out.clone() else {
        bail!("arlight eval needs --out DIR for its results (or --tum-ate EST GT)");
    };
    let mut sequences: Vec<run::Sequence> = args
        .datasets
        .iter()
        .map(|p| run::Sequence::folder(p))
        .collect();
    let config = run::load_config(args.config.as_deref())?;
    let ar_suite = args.suite.as_deref() == Some("ar");
    match args.suite.as_deref() {
        None => {}
        Some("default") => sequences.extend(suite::prepare(args.mode)?),
        Some("ar") => sequences.extend(suite::prepare_ar(args.mode, &config.compositor)?),
        Some(other) => bail!("unknown suite `{other}`; the suites are `default` and `ar`"),
    }
    if sequences.is_empty() && !args.graph {
        bail!("nothing to evaluate: name dataset folders, --suite default|ar or --graph");
    }
    let max_frames = args.frames.or(match (args.mode, args.suite.is_some()) {
        // Suite sequences are rendered at the mode's length already.
        (Mode::Fast, false) => Some(60),
        _ => None,
    });
    let ar = (args.ar || ar_suite).then_some(out.as_path());
    let mut results = run::evaluate(&sequences, &config, max_frames, args.mode.name(), ar)?;
    if args.graph {
        if args.ar {
            bail!("--ar checks dataset folders against their rgb_ar/; it cannot listen to a graph");
        }
        if !(args.idle_timeout.is_finite() && args.idle_timeout > 0.0) {
            bail!(
                "--idle-timeout {}: give a positive number of seconds",
                args.idle_timeout
            );
        }
        let listen = graph::Listen {
            frames: args.frames,
            idle: std::time::Duration::from_secs_f64(args.idle_timeout),
        };
        let name = if args.namespace.is_empty() {
            "graph".to_string()
        } else {
            format!(
                "graph_{}",
                args.namespace.trim_matches('/').replace('/', "_")
            )
        };
        say_err!(
            "listening to the graph{}…",
            if args.namespace.is_empty() {
                String::new()
            } else {
                format!(" in /{}", args.namespace.trim_matches('/'))
            }
        );
        results
            .sequences
            .push(graph::observe(&args.namespace, &name, &listen)?);
    }
    let written = arlight_eval::report::write_all(&out, &results)
        .with_context(|| format!("writing the evaluation into {}", out.display()))?;
    say!("{}", arlight_eval::report::summary_table(&results));
    let ar_table = arlight_eval::report::ar_table(&results);
    if let Some(table) = &ar_table {
        say!("{table}");
    }
    if let Some(dir) = &args.report {
        let mut body = arlight_eval::report::summary_table(&results);
        if let Some(table) = &ar_table {
            body = format!("{body}\nAR frames (sRGB levels; docs/evaluation.md):\n\n{table}");
        }
        let what = match args.suite.as_deref() {
            Some(suite) => format!("--suite {suite}"),
            None if args.ar => "--ar".into(),
            None => "datasets".into(),
        };
        let key = format!("arlight eval {what} --mode {}", args.mode.name());
        let title = format!("Evaluation: {what}, {} mode", args.mode.name());
        let path = crate::results_doc::write_section(dir, &key, &title, &body)?;
        say!("wrote its section of {}", path.display());
    }
    say!(
        "wrote {} files to {} (report.md, results.json)",
        written.len(),
        out.display()
    );
    // Written first, so what was evaluated is kept; but a sequence of which no frame was
    // processed has measured nothing, and a script must not read its empty summary as a pass.
    let empty: Vec<String> = results
        .sequences
        .iter()
        .filter(|s| s.frames.is_empty())
        .map(|s| match s.not_processed.describe() {
            d if d.is_empty() => format!("{} (no frames)", s.name),
            d => format!("{} ({d})", s.name),
        })
        .collect();
    if !empty.is_empty() {
        bail!(
            "no frame was processed of {}; the log above names each skipped file",
            empty.join("; ")
        );
    }
    Ok(())
}

/// Prints one statistics block the way evo_ape / evo_rpe print theirs.
fn print_stats(title: &str, s: &ErrorStats) {
    say!("{title}");
    for (name, v) in [
        ("max", s.max),
        ("mean", s.mean),
        ("median", s.median),
        ("min", s.min),
        ("rmse", s.rmse),
        ("sse", s.sse),
        ("std", s.std),
    ] {
        say!("{name:>10}\t{v:.9}");
    }
    say!();
}

/// `--tum-ate EST GT`.
fn tum_ate(est: &std::path::Path, gt: &std::path::Path, delta: usize, max_diff: f64) -> Result<()> {
    let estimate = read_tum_trajectory(est)?;
    let reference = read_tum_trajectory(gt)?;
    let ate = metrics::ate(&estimate, &reference, max_diff)
        .with_context(|| format!("ATE of {} against {}", est.display(), gt.display()))?;
    let rpe = metrics::rpe(&estimate, &reference, max_diff, delta)
        .with_context(|| format!("RPE of {} against {}", est.display(), gt.display()))?;
    say!(
        "{} of {} estimated poses associated with {} (max. stamp difference {max_diff} s)\n",
        ate.stats.count,
        estimate.len(),
        gt.display()
    );
    print_stats(
        "APE w.r.t. translation part (m)\n(with SE(3) Umeyama alignment)\n",
        &ate.stats,
    );
    print_stats(
        &format!("RPE w.r.t. translation part (m)\nfor delta = {delta} (frames) using consecutive pairs\n"),
        &rpe.translation,
    );
    print_stats(
        &format!("RPE w.r.t. rotation angle in degrees (deg)\nfor delta = {delta} (frames) using consecutive pairs\n"),
        &rpe.rotation_deg,
    );
    Ok(())
}
