//! `arlight demo`: the README's first command. Renders (or loads from cache) the default synthetic
//! sequence, launches `launch/demo.launch.yaml` (every stage node that exists, each its own
//! process, and the recorder) through the launcher, observes the topics like any user's node
//! would, and leaves in one folder the bag, the AR frames, per-frame pictures and a report —
//! every number from this run.
mod collect;
mod pictures;
pub(crate) use pictures::save_png;
pub(crate) mod stats;

use crate::launch::file::LaunchFile;
use crate::launch::supervise::{Graph, Logs};
use anyhow::{bail, Context, Result};
use arlight_core::image::Image;
use arlight_core::Stamp;
use arlight_synth::cache::Sequence;
use clap::Args;
use collect::{Collector, Observed};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct DemoArgs {
    /// Output folder (pictures, report); created, replaced files of earlier runs.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
    /// Built-in scene of the synthetic renderer.
    #[arg(long, default_value = Sequence::DEMO.scene)]
    scene: String,
    /// Lamp placement or `switch`.
    #[arg(long, default_value = Sequence::DEMO.light)]
    light: String,
    #[arg(long, default_value_t = Sequence::DEMO.frames)]
    frames: usize,
    /// Samples per pixel of the renderer.
    #[arg(long, default_value_t = Sequence::DEMO.spp)]
    spp: u32,
    /// Parameter file for the nodes.
    #[arg(long, default_value = "config/demo.yaml")]
    config: PathBuf,
}

/// Where arlight's files are: `ARLIGHT_ROOT` (set by tools/env.sh), else the working folder.
pub(crate) fn root() -> PathBuf {
    std::env::var("ARLIGHT_ROOT")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from("."))
}

/// `seq` (Kinect depth noise) from `root/target/demo-cache`, rendered with a progress bar the
/// first time ([`arlight_synth::cache`]), so a second demo or bench starts at once.
pub(crate) fn cached_sequence(seq: &Sequence, root: &Path) -> Result<PathBuf> {
    let cached = crate::synth_cmd::cached_with_progress(seq, root)?;
    match &cached.rendered {
        None => say!("synthetic sequence: {} (cached)", cached.dir.display()),
        Some(summary) => say!(
            "synthetic sequence: {} ({:.2} s per frame)",
            cached.dir.display(),
            summary.seconds_per_frame
        ),
    }
    Ok(cached.dir)
}

pub fn run(args: DemoArgs) -> Result<()> {
    let root = root();
    let data = cached_sequence(
        &Sequence {
            scene: &args.scene,
            light: &args.light,
            frames: args.frames,
            spp: args.spp,
        },
        &root,
    )?;
    let frames_dir = args.out.join("frames");
    let ar_dir = args.out.join("ar");
    for dir in [&frames_dir, &ar_dir] {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let bag = args.out.join("bag");
    if bag.exists() {
        std::fs::remove_dir_all(&bag).with_context(|| {
            format!(
                "cannot replace the bag of an earlier run, {}",
                bag.display()
            )
        })?;
    }
    let launch_file = root.join("launch/demo.launch.yaml");
    let launch = LaunchFile::load(
        &launch_file,
        &[
            ("path".into(), data.display().to_string()),
            ("bag".into(), bag.display().to_string()),
            ("config".into(), args.config.display().to_string()),
        ],
    )?;

    // The observer subscribes first; the sensor (wait_for_subscribers: 4) holds the first frame
    // until fusion, the filter, the recorder and the observer listen: nothing is published into
    // the void.
    let mut collector = Collector::new()?;
    let mut graph = Graph::start(&launch.nodes, Logs::Dir(args.out.clone()))?;
    say!(
        "graph from {}: sensor → fusion → depth_filter → illumination → compositor, recorder → {}; logs in {}",
        launch_file.display(),
        bag.display(),
        args.out.display()
    );

    let start = Instant::now();
    let mut observed = Vec::new();
    let mut last_frame = Instant::now();
    while observed.len() < args.frames {
        for f in collector.poll(Duration::from_millis(50)) {
            write_frame_picture(&f, observed.len(), &frames_dir)?;
            pictures::save_png(
                &f.composite,
                &ar_dir.join(format!("{:04}.png", observed.len())),
            )?;
            observed.push(summarise(&f, &data)?);
            last_frame = Instant::now();
        }
        if let Some(f) = graph.poll()? {
            bail!(
                "the {} node failed ({}); see {}",
                f.name,
                f.status,
                args.out.join(format!("{}.log", f.name)).display()
            );
        }
        // The sensor holds frames until every node listens and the transport is lossless, so a
        // long silence means a node is stuck, not that frames were dropped.
        if last_frame.elapsed() > Duration::from_secs(60) {
            bail!(
                "no frame for 60 s after {} of {}; see the logs in {}",
                observed.len(),
                args.frames,
                args.out.display()
            );
        }
    }
    // SIGINT: each node finishes its frame; the recorder writes the bag's index and metadata.
    let clean: Vec<(String, bool)> = graph
        .stop(Duration::from_secs(20))
        .into_iter()
        .map(|(name, status)| (name, status.is_some_and(|s| s.success())))
        .collect();
    let recorded = arlight_bag::BagMetadata::read(&bag)
        .with_context(|| format!("the recorder left no readable bag in {}", bag.display()))?;
    let report = report(
        &args,
        &data,
        &observed,
        collector.dropped() + collector.malformed,
        start.elapsed(),
        &clean,
        &recorded,
    );
    let path = args.out.join("report.md");
    std::fs::write(&path, &report)?;
    say!("{report}");
    say!(
        "wrote {}, {} frame pictures in {} and the AR frames in {}",
        path.display(),
        observed.len(),
        frames_dir.display(),
        ar_dir.display()
    );
    Ok(())
}

/// What the report says about one frame.
struct FrameSummary {
    stamp: Stamp,
    dc: stats::DepthQuality,
    gr: stats::DepthQuality,
    /// Gr on the pixels Dc measured: what the filter did to measured depth, hole filling aside.
    gr_on_dc: stats::DepthQuality,
    static_fraction: f64,
    latency_ms: f64,
    /// Color arrival → AR frame arrival.
    ar_latency_ms: f64,
    true_light_camera: Option<glam::Vec3>,
    estimated_light_camera: glam::Vec3,
    confidence: f32,
    /// Angle between estimated and true light direction, degrees (camera frame).
    light_error_deg: Option<f64>,
    /// |t_est − t_true| of the tracked camera position, metres.
    position_error: Option<f64>,
}

fn summarise(f: &Observed, data: &Path) -> Result<FrameSummary> {
    let truth_path = data
        .join("depth_gt")
        .join(arlight_synth::dataset::frame_file(f.stamp));
    let truth =
        arlight_sensor::tum::decode::read_depth(&truth_path, arlight_synth::dataset::DEPTH_SCALE)?;
    let mask = f.gr.source.as_ref().context("Gr without a mask")?;
    let valid = mask
        .as_slice()
        .iter()
        .filter(|s| **s != arlight_core::PixelSource::Invalid)
        .count();
    let stat = mask
        .as_slice()
        .iter()
        .filter(|s| **s == arlight_core::PixelSource::Static)
        .count();
    Ok(FrameSummary {
        stamp: f.stamp,
        dc: stats::depth_quality(&f.depth, &truth, None),
        gr: stats::depth_quality(&f.gr.depth, &truth, None),
        gr_on_dc: stats::depth_quality(&f.gr.depth, &truth, Some(&f.depth)),
        static_fraction: stat as f64 / valid.max(1) as f64,
        latency_ms: f.filter_latency.as_secs_f64() * 1e3,
        ar_latency_ms: f.composite_latency.as_secs_f64() * 1e3,
        true_light_camera: f.truth.as_ref().map(|l| l.dominant_direction_camera),
        estimated_light_camera: f.estimate.dominant_direction_camera,
        confidence: f.estimate.confidence,
        light_error_deg: f.truth.as_ref().map(|l| {
            angle_deg(
                l.dominant_direction_camera,
                f.estimate.dominant_direction_camera,
            )
        }),
        position_error: f
            .true_pose
            .map(|t| t.translation.distance(f.gr.t_world_view.translation)),
    })
}

fn angle_deg(a: glam::Vec3, b: glam::Vec3) -> f64 {
    (a.normalize().dot(b.normalize()).clamp(-1.0, 1.0) as f64)
        .acos()
        .to_degrees()
}

fn write_frame_picture(f: &Observed, index: usize, dir: &Path) -> Result<()> {
    let (near, far) = (0.5, 3.5);
    let dc = pictures::depth_picture(&f.depth, near, far);
    let gr = pictures::depth_picture(&f.gr.depth, near, far);
    let mask =
        f.gr.source
            .as_ref()
            .map(pictures::mask_picture)
            .unwrap_or_else(|| Image::filled(dc.width(), dc.height(), [0; 3]));
    let env = pictures::environment_panel(
        &f.estimate,
        f.truth.as_ref(),
        f.color.width(),
        f.color.height(),
    );
    let panel = pictures::tile(&[&f.color, &env, &f.composite, &dc, &gr, &mask], 3);
    pictures::save_png(&panel, &dir.join(format!("{index:04}.png")))
}

fn report(
    args: &DemoArgs,
    data: &Path,
    frames: &[FrameSummary],
    lost: usize,
    wall: Duration,
    clean: &[(String, bool)],
    bag: &arlight_bag::BagMetadata,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# arlight demo report\n");
    let _ = writeln!(
        s,
        "Scene `{}`, lamp `{}`, {} frames rendered with Kinect-like depth noise: `{}`.",
        args.scene,
        args.light,
        args.frames,
        data.display()
    );
    let _ = writeln!(s, "Graph: `sensor` → `fusion` → `depth_filter` → `illumination` → `compositor`, each its own process over ROS 2 (Fast DDS, localhost). AR frames (`compositor/image`) in `ar/`.\n");
    let col = |f: fn(&FrameSummary) -> f64| frames.iter().map(f).collect::<Vec<_>>();
    let exits: Vec<String> = clean
        .iter()
        .map(|(n, ok)| format!("{n} {}", if *ok { "clean" } else { "FAILED" }))
        .collect();
    let _ = writeln!(s, "Frames through the graph: {} of {}; incomplete or malformed: {lost}; wall time {:.1} s; node exits: {}.\n", frames.len(), args.frames, wall.as_secs_f64(), exits.join(", "));
    let counts: Vec<String> = bag
        .topics_with_message_count
        .iter()
        .map(|t| format!("`{}` {}", t.topic_metadata.name, t.message_count))
        .collect();
    let _ = writeln!(s, "Bag `bag/` (rosbag2, MCAP, zstd): {} messages — {}. The sensor published {} frames per camera topic.\n", bag.message_count, counts.join(", "), args.frames);
    let light_err = col(|f| f.light_error_deg.unwrap_or(f64::NAN));
    let _ = writeln!(s, "Dominant light direction error (estimate vs lights.json, camera frame): median {:.1}°, p90 {:.1}°. Tracked camera position error vs groundtruth.txt: median {:.1} mm, max {:.1} mm.\n",
        stats::median(&light_err), stats::percentile(&light_err, 0.9),
        1e3 * stats::median(&col(|f| f.position_error.unwrap_or(f64::NAN))),
        1e3 * col(|f| f.position_error.unwrap_or(f64::NAN)).into_iter().filter(|x| x.is_finite()).fold(0.0, f64::max));
    let dc_err = stats::median(&col(|f| f.dc.mean_abs_error));
    let gr_err = stats::median(&col(|f| f.gr.mean_abs_error));
    let _ = writeln!(
        s,
        "| median over frames | raw depth Dc | filtered Gr |\n|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| coverage of the true surface | {:.1} % | {:.1} % |",
        100.0 * stats::median(&col(|f| f.dc.coverage)),
        100.0 * stats::median(&col(|f| f.gr.coverage))
    );
    let gr_on_dc = stats::median(&col(|f| f.gr_on_dc.mean_abs_error));
    let _ = writeln!(
        s,
        "| mean abs depth error vs noiseless depth, all covered pixels | {:.1} mm | {:.1} mm |",
        1e3 * dc_err,
        1e3 * gr_err
    );
    let _ = writeln!(
        s,
        "| the same on the pixels Dc measured (like for like) | {:.1} mm | {:.1} mm |",
        1e3 * dc_err,
        1e3 * gr_on_dc
    );
    let _ = writeln!(s, "\nGr/Dc depth error ratio (median, like for like): {:.2}. Latency color arrival → Gr arrival (fusion + filter), median: {:.0} ms; → AR frame arrival (the whole graph), median: {:.0} ms.\n", gr_on_dc / dc_err, stats::median(&col(|f| f.latency_ms)), stats::median(&col(|f| f.ar_latency_ms)));
    let _ = writeln!(s, "## Per frame\n\nPictures in `frames/`: color | estimated environment light (world, z up; red = estimated, green = true dominant direction) | AR frame, then Dc depth | Gr depth | Gr mask (blue static, orange dynamic, black none).\n");
    let _ = writeln!(s, "| # | stamp | Dc cover | Gr cover | Dc err mm | Gr err mm | Gr err on Dc px mm | static % | latency ms | pos err mm | true light (camera) | estimate (camera) | err ° | conf |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (i, f) in frames.iter().enumerate() {
        let light = f
            .true_light_camera
            .map(|d| format!("({:.3}, {:.3}, {:.3})", d.x, d.y, d.z))
            .unwrap_or_else(|| "–".into());
        let _ = writeln!(
            s,
            "| {i} | {:.6} | {:.1} % | {:.1} % | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {:.1} | {light} | ({:.3}, {:.3}, {:.3}) | {:.1} | {:.2} |",
            f.stamp, 100.0 * f.dc.coverage, 100.0 * f.gr.coverage, 1e3 * f.dc.mean_abs_error, 1e3 * f.gr.mean_abs_error, 1e3 * f.gr_on_dc.mean_abs_error, 100.0 * f.static_fraction, f.latency_ms,
            1e3 * f.position_error.unwrap_or(f64::NAN), f.estimated_light_camera.x, f.estimated_light_camera.y, f.estimated_light_camera.z, f.light_error_deg.unwrap_or(f64::NAN), f.confidence
        );
    }
    s
}
