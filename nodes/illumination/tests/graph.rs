//! The stage on Gr built the way the ROS graph builds it (fusion → depth filter → Gr, module
//! `common::graph`), against the same frames with perfect depth: what resolution and Gr's
//! normals and edges cost, per variant.
mod common;

use arlight_illumination::IlluminationConfig;
use arlight_synth::DepthNoise;
use common::graph::{synthetic_frames, through_graph};
use common::{mitsuba_dir, quantile, stage_errors, tum_frames, Frame};
use std::path::PathBuf;
use std::time::Instant;

fn demo_desk() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/demo-cache/desk_front_left_30f_kinect_16spp")
}

/// The variants of the table: name and config.
fn variants() -> Vec<(&'static str, IlluminationConfig)> {
    let base = IlluminationConfig::default();
    let mut v = vec![("default", base)];
    for (name, r, all) in [
        ("r 5mm", 0.005, false),
        ("r 10mm", 0.01, false),
        ("r 20mm", 0.02, false),
        ("r 10mm all", 0.01, true),
        ("r 20mm all", 0.02, true),
    ] {
        v.push((
            name,
            IlluminationConfig {
                normal_radius: r,
                refit_static: all,
                ..base
            },
        ));
    }
    v
}

/// Prints median / p90 per variant and scene (run with `--release -- --ignored --nocapture`).
#[test]
#[ignore = "measurement: minutes in release"]
fn table() {
    let t = Instant::now();
    let mut scenes: Vec<(&str, Vec<Frame>)> = Vec::new();
    let raw = tum_frames(&mitsuba_dir(), "depth", 2);
    scenes.push((
        "mitsuba perfect 160",
        raw.iter().map(|f| f.perfect()).collect(),
    ));
    let raw = tum_frames(&mitsuba_dir(), "depth", 0);
    scenes.push((
        "mitsuba perfect 640",
        raw.iter().map(|f| f.perfect()).collect(),
    ));
    scenes.push(("mitsuba filter 640", through_graph(&raw, false)));
    eprintln!("mitsuba loaded {:?}", t.elapsed());
    let sphere = synthetic_frames("sphere", "front_left", 30, 0, DepthNoise::Kinect);
    eprintln!("sphere rendered {:?}", t.elapsed());
    scenes.push(("sphere kinect graph 640", through_graph(&sphere, true)));
    eprintln!("sphere through graph {:?}", t.elapsed());
    let desk = demo_desk();
    if desk.exists() {
        let raw = tum_frames(&desk, "depth", 0);
        scenes.push(("desk kinect graph 640", through_graph(&raw, true)));
        let raw = tum_frames(&desk, "depth_gt", 0);
        scenes.push((
            "desk perfect 640",
            raw.iter().map(|f| f.perfect()).collect(),
        ));
    }
    eprintln!("all loaded {:?}", t.elapsed());
    eprint!("\n{:<24}", "variant (median / p90 °)");
    for (name, _) in &scenes {
        eprint!(" {name:>24}");
    }
    eprintln!();
    for (name, config) in variants() {
        eprint!("{name:<24}");
        for (_, frames) in &scenes {
            let e = stage_errors(frames, config);
            eprint!(
                " {:>24}",
                format!("{:.1} / {:.1}", quantile(&e, 0.5), quantile(&e, 0.9))
            );
        }
        eprintln!();
    }
}
