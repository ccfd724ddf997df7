//! Per scene × lamp accuracy of the stage on the evaluation suite's renders
//! (`target/eval-cache/`, written by `arlight eval --suite default`), true poses and true depth
//! (`depth_gt/`) at 320×240: the illumination stage alone, without fusion's or the filter's
//! errors. `table` prints median / p90 per variant (release, `--ignored --nocapture`; more
//! variants as `VARIANTS='time_constant: 0.1, restart_share: 0.0;max_edge: 0.01'`),
//! `contradictions` the temporal filter's restart measure per frame (`SEQUENCES=a,b`); the one
//! non-ignored test renders its own frames and asserts the gain of the long history.
mod common;

use arlight_illumination::IlluminationConfig;
use arlight_synth::DepthNoise;
use common::graph::{synthetic_frames, through_graph};
use common::{quantile, stage_errors, tum_frames};
use std::path::PathBuf;

const SCENES: [&str; 4] = ["desk", "sphere", "clutter", "plant_leaves_view"];
const LAMPS: [&str; 4] = ["left", "front_left", "front_right", "right"];

fn cache(scene: &str, lamp: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/eval-cache")
        .join(format!("{scene}_{lamp}_24f_kinect_4spp"))
}

fn variants() -> Vec<(String, IlluminationConfig)> {
    let base = IlluminationConfig::default();
    let mut v = vec![("default".to_string(), base)];
    for spec in std::env::var("VARIANTS").unwrap_or_default().split(';') {
        if spec.trim().is_empty() {
            continue;
        }
        let yaml = format!("illumination: {{{spec}}}\n");
        let file = arlight_core::config::ConfigFile::parse(&yaml, std::path::Path::new("v.yaml"))
            .expect("variant yaml");
        v.push((
            spec.to_string(),
            IlluminationConfig::from_file(&file).expect("variant"),
        ));
    }
    v
}

#[test]
#[ignore = "measurement: needs target/eval-cache, minutes in release"]
fn table() {
    let variants = variants();
    let mut totals = vec![Vec::new(); variants.len()];
    for scene in SCENES {
        for lamp in LAMPS {
            let dir = cache(scene, lamp);
            if !dir.exists() {
                continue;
            }
            let frames: Vec<_> = tum_frames(&dir, "depth_gt", 1)
                .iter()
                .map(|f| f.perfect())
                .collect();
            eprint!("{scene:>18} {lamp:>12}");
            for (i, (_, config)) in variants.iter().enumerate() {
                let e = stage_errors(&frames, *config);
                totals[i].extend_from_slice(&e);
                eprint!(" | {:>5.1} / {:>5.1}", quantile(&e, 0.5), quantile(&e, 0.9));
            }
            eprintln!();
        }
    }
    let switch = cache("", "")
        .parent()
        .unwrap()
        .join("desk_switch_48f_kinect_4spp");
    if switch.exists() {
        let frames: Vec<_> = tum_frames(&switch, "depth_gt", 1)
            .iter()
            .map(|f| f.perfect())
            .collect();
        for (name, config) in &variants {
            let e = stage_errors(&frames, *config);
            eprintln!("switch {name}: {:.0?}", &e[20..34]);
        }
    }
    for ((name, _), e) in variants.iter().zip(&totals) {
        eprintln!(
            "all: {name}: {:.1} / {:.1}",
            quantile(e, 0.5),
            quantile(e, 0.9)
        );
    }
}

/// The temporal filter's contradiction per frame (module `temporal`), history kept, on true
/// depth and through fusion and the depth filter (Kinect depth), 320×240.
#[test]
#[ignore = "measurement: needs target/eval-cache"]
fn contradictions() {
    use arlight_illumination::temporal::TemporalFilter;
    use arlight_illumination::{LightEstimator, NormalEquations};
    let config = IlluminationConfig::default();
    let stage = LightEstimator::new(config).unwrap();
    for name in std::env::var("SEQUENCES").unwrap_or_default().split(',') {
        let raw = tum_frames(&cache("", "").with_file_name(name), "depth", 1);
        let truth: Vec<_> = tum_frames(&cache("", "").with_file_name(name), "depth_gt", 1)
            .iter()
            .map(|f| f.perfect())
            .collect();
        for (kind, frames) in [("true", truth), ("graph", through_graph(&raw, true))] {
            let mut history: Option<NormalEquations> = None;
            let mut c = Vec::new();
            let mut filter = TemporalFilter::new(1.0, 0.0, config.regularization);
            for f in &frames {
                let eq = stage.frame_equations(&f.gr, &[]).unwrap();
                if let Some(h) = &history {
                    c.push(filter.contradiction(h, &eq));
                }
                history = Some(filter.update(f.stamp, &eq).clone());
            }
            eprintln!("{name} {kind}: {c:.3?}");
        }
    }
}

/// The clutter scene rendered under two lamps (true depth and poses, 320×240, 24 frames: about
/// 13 s in release): the default filter (5 s world-space history with restarts) against the
/// previous 0.1 s one. Measured (median / p90 °): left 2.1 / 4.7 (before 4.2 / 13.6),
/// front_left 5.4 / 7.6 (before 6.7 / 16.2); without module `planes` left was 4.8 / 6.5.
#[test]
fn a_long_history_beats_the_previous_filter() {
    let before = IlluminationConfig {
        time_constant: 0.1,
        restart_share: 0.0,
        ..Default::default()
    };
    for (scene, lamp, goal) in [("clutter", "left", 4.0), ("clutter", "front_left", 6.0)] {
        let frames: Vec<_> = synthetic_frames(scene, lamp, 24, 1, DepthNoise::None)
            .iter()
            .map(|f| f.perfect())
            .collect();
        let now = stage_errors(&frames, IlluminationConfig::default());
        let was = stage_errors(&frames, before);
        let (m, p) = (quantile(&now, 0.5), quantile(&now, 0.9));
        let (wm, wp) = (quantile(&was, 0.5), quantile(&was, 0.9));
        eprintln!("{scene}/{lamp}: {m:.1} / {p:.1} (before {wm:.1} / {wp:.1})");
        assert!(m < goal, "{scene}: median {m}° (p90 {p}°)");
        assert!(m < wm && p < wp, "{scene}: no better than before");
    }
}
