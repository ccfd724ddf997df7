//! The stage on Gr built the way the ROS graph builds it (fusion → depth filter → Gr, module
//! `common::graph`), against the same frames with perfect depth: what resolution and Gr's
//! normals and edges cost. `table` prints every variant (release, `--ignored --nocapture`);
//! the other test asserts the default's numbers on downsampled frames.
//!
//! Measured (release, median / p90 in degrees, 30 frames each; "graph" = fusion Gv + depth
//! filter, Kinect noise from the synthetic renderer; "filter" = the depth filter without Gv):
//!
//! | variant                | Mitsuba true 160 | Mitsuba true 640 | Mitsuba filter 640 | sphere graph 640 | desk graph 640 |
//! |------------------------|------------------|------------------|--------------------|------------------|----------------|
//! | default                | 11.1 / 12.2      | 7.6 / 8.1        | 12.2 / 13.1        | 4.6 / 7.3        | 5.5 / 6.9      |
//! | band1 readout (paper)  | 57.2 / 58.2      | 53.8 / 54.2      | 53.4 / 60.1        | 40.0 / 43.2      | 51.9 / 68.0    |
//! | no planes              | 13.3 / 14.0      | 9.4 / 10.3       | 15.9 / 16.3        | 15.4 / 16.1      | 10.5 / 11.6    |
//! | 0.1 s filter           | 10.6 / 12.2      | 9.2 / 12.6       | 12.2 / 14.5        | 4.2 / 7.0        | 7.6 / 11.0     |
//! | before                 | 11.2 / 20.5      | 8.0 / 9.2        | 24.1 / 53.0        | 33.5 / 39.1      | 44.7 / 55.3    |
//! | + normal_radius 1 cm   | 11.2 / 20.5      | 9.4 / 10.6       | 13.8 / 26.4        | 27.1 / 30.8      | 39.4 / 49.6    |
//! | + max_edge 0.005       | 12.4 / 13.7      | 10.0 / 11.8      | 16.1 / 17.0        | 19.3 / 20.7      | 24.7 / 28.9    |
//! | + bias 3 cm            | 12.8 / 14.2      | 10.4 / 11.6      | 16.2 / 17.8        | 18.8 / 20.7      | 18.4 / 23.4    |
//!
//! (default = the last row + static_weight 4 + the 5 s filter with restarts of module
//! `temporal` + the plane normals of module `planes`, Static rows preferred across bins; "0.1 s filter" = τ = 0.1 s without
//! restarts; "before" = ±1-pixel normals and edges, max_edge 0.02, bias 1 cm, no Static
//! preference, the 0.1 s filter, no planes.)
//!
//! Resolution itself costs little (true depth: 7.6° at 640 vs 11.1° at 160). What was left on
//! the sphere until module `planes` was Gr's floor normals (see the test below).
mod common;

use arlight_illumination::{IlluminationConfig, Readout, TransferConfig};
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
    let normals = IlluminationConfig {
        normal_radius: 0.01,
        ..before()
    };
    let edges = IlluminationConfig {
        max_edge: 0.005,
        ..normals
    };
    let bias = IlluminationConfig {
        transfer: TransferConfig {
            bias: 0.03,
            ..edges.transfer
        },
        ..edges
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
        (
            "no planes",
            IlluminationConfig {
                plane_distance: 0.0,
                ..base
            },
        ),
        (
            "0.1 s filter",
            IlluminationConfig {
                time_constant: 0.1,
                restart_share: 0.0,
                ..base
            },
        ),
        ("before", before()),
        ("+ normal_radius 1 cm", normals),
        ("+ max_edge 0.005", edges),
        ("+ bias 3 cm", bias),
    ]
}

/// The settings before module `normals`: ±1-pixel normals and edges, max_edge 0.02, 1 cm bias,
/// no Static preference, a 0.1 s filter without restarts, no planes.
fn before() -> IlluminationConfig {
    IlluminationConfig {
        normal_radius: 0.0,
        plane_distance: 0.0,
        max_edge: 0.02,
        transfer: TransferConfig {
            bias: 0.01,
            ..TransferConfig::default()
        },
        static_weight: 1.0,
        time_constant: 0.1,
        restart_share: 0.0,
        ..Default::default()
    }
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

/// At 320×240 (debug-build speed), measured: Mitsuba through the filter 7.5° / 8.1° (median /
/// p90), the sphere through fusion and the filter with Kinect noise 4.1° / 4.2°, the desk
/// (front_left lamp) 5.7° / 6.7°. The bounds are the project's floors, 6° on the sphere and 12°
/// on the desk. What these depend on: Gr's floor normals snapped to the floor plane's (module
/// `planes`; the volume's Nv alone is about 5° off there) and the Static preference across
/// normal bins (module `selection`).
#[test]
fn default_through_the_graph_at_320x240() {
    let mitsuba = through_graph(&tum_frames(&mitsuba_dir(), "depth", 1), false);
    let sphere = synthetic_frames("sphere", "front_left", 30, 1, DepthNoise::Kinect);
    let sphere = through_graph(&sphere, true);
    let desk = synthetic_frames("desk", "front_left", 30, 1, DepthNoise::Kinect);
    let desk = through_graph(&desk, true);
    let default = IlluminationConfig::default();
    for (name, frames, goal) in [
        ("mitsuba filter", mitsuba, 10.0),
        ("sphere", sphere, 6.0),
        ("desk", desk, 12.0),
    ] {
        let (median, p90) = summary(&frames, default);
        let (was, was_p90) = summary(&frames, before());
        eprintln!("{name}: {median:.1} / {p90:.1} (before: {was:.1} / {was_p90:.1})");
        assert!(median < goal, "{name}: median {median}° (p90 {p90}°)");
        assert!(
            median < was && p90 < was_p90,
            "{name}: no better than before"
        );
    }
}
