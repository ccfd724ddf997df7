//! The stage on Gr built the way the ROS graph builds it (fusion → depth filter → Gr, module
//! `common::graph`), against the same frames with perfect depth: what resolution and Gr's
//! normals and edges cost. `table` prints every variant (release, `--ignored --nocapture`);
//! the other test asserts the default's numbers on downsampled frames.
mod common;

use arlight_illumination::{IlluminationConfig, Readout};
use arlight_synth::DepthNoise;
use common::graph::{synthetic_frames, through_graph};
use common::{mitsuba_dir, quantile, stage_errors, tum_frames, Frame};
use std::path::PathBuf;

/// Kinect-noise render of the `desk` scene written by `arlight demo` (absent on a fresh checkout).
fn demo_desk() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/demo-cache/desk_front_left_30f_kinect_16spp")
}

/// The variants of the table: the default, the paper's readout, and the settings before
/// `normals` (±1-pixel normals and edges, 1 cm bias), one change at a time.
fn variants() -> Vec<(&'static str, IlluminationConfig)> {
    let base = IlluminationConfig::default();
    let before = IlluminationConfig {
        normal_radius: 0.0,
        max_edge: 0.02,
        bias: 0.01,
        ..base
    };
    vec![
        ("default", base),
        (
            "band1 readout",
            IlluminationConfig {
                readout: Readout::Band1,
                ..base
            },
        ),
        ("before", before),
        (
            "before + 1 cm normals",
            IlluminationConfig {
                normal_radius: 0.01,
                ..before
            },
        ),
        (
            "  + max_edge 0.005",
            IlluminationConfig {
                normal_radius: 0.01,
                max_edge: 0.005,
                ..before
            },
        ),
    ]
}

/// median / p90 of the stage's errors.
fn summary(frames: &[Frame], config: IlluminationConfig) -> (f32, f32) {
    let e = stage_errors(frames, config);
    (quantile(&e, 0.5), quantile(&e, 0.9))
}

#[test]
#[ignore = "measurement: about a minute in release"]
fn table() {
    let mitsuba_vga = tum_frames(&mitsuba_dir(), "depth", 0);
    let sphere = synthetic_frames("sphere", "front_left", 30, 0, DepthNoise::Kinect);
    let mut scenes: Vec<(&str, Vec<Frame>)> = vec![
        (
            "mitsuba true 160",
            tum_frames(&mitsuba_dir(), "depth", 2)
                .iter()
                .map(|f| f.perfect())
                .collect(),
        ),
        (
            "mitsuba true 640",
            mitsuba_vga.iter().map(|f| f.perfect()).collect(),
        ),
        ("mitsuba filter 640", through_graph(&mitsuba_vga, false)),
        ("sphere kinect graph", through_graph(&sphere, true)),
    ];
    if demo_desk().exists() {
        let desk = tum_frames(&demo_desk(), "depth", 0);
        scenes.push(("desk kinect graph", through_graph(&desk, true)));
    }
    eprint!("\n{:<24}", "variant (median / p90 °)");
    for (name, _) in &scenes {
        eprint!(" {name:>20}");
    }
    eprintln!();
    for (name, config) in variants() {
        eprint!("{name:<24}");
        for (_, frames) in &scenes {
            let (median, p90) = summary(frames, config);
            eprint!(" {:>20}", format!("{median:.1} / {p90:.1}"));
        }
        eprintln!();
    }
}

#[test]
fn default_through_the_graph_at_320x240() {
    let mitsuba = through_graph(&tum_frames(&mitsuba_dir(), "depth", 1), false);
    let sphere = synthetic_frames("sphere", "front_left", 30, 1, DepthNoise::Kinect);
    let sphere = through_graph(&sphere, true);
    let default = IlluminationConfig::default();
    let before = IlluminationConfig {
        normal_radius: 0.0,
        max_edge: 0.02,
        bias: 0.01,
        ..default
    };
    for (name, frames, goal) in [("mitsuba filter", mitsuba, 20.0), ("sphere", sphere, 19.0)] {
        let (median, p90) = summary(&frames, default);
        let (was, was_p90) = summary(&frames, before);
        eprintln!("{name}: {median:.1} / {p90:.1} (before: {was:.1} / {was_p90:.1})");
        assert!(median < goal, "{name}: median {median}° (p90 {p90}°)");
    }
}
