//! Per scene × lamp accuracy of the stage on the evaluation suite's renders
//! (`target/eval-cache/`, written by `arlight eval --suite default`), true poses and true depth
//! (`depth_gt/`) at 320×240: the illumination stage alone, without fusion's or the filter's
//! errors. `table` prints median / p90 per variant (release, `--ignored --nocapture`).
mod common;

use arlight_illumination::IlluminationConfig;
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

/// The temporal filter's contradiction ratio per frame (module `temporal`), history kept.
#[test]
#[ignore = "measurement: needs target/eval-cache"]
fn ratios() {
    use arlight_illumination::temporal::TemporalFilter;
    use arlight_illumination::LightEstimator;
    let config = IlluminationConfig::default();
    let stage = LightEstimator::new(config).unwrap();
    for name in [
        "desk_switch_48f_kinect_4spp",
        "desk_left_24f_kinect_4spp",
        "sphere_right_24f_kinect_4spp",
        "plant_leaves_view_right_24f_kinect_4spp",
    ] {
        let dir = cache("", "").parent().unwrap().join(name);
        let mut filter = TemporalFilter::new(1.0, 0.0, config.regularization);
        let mut r = Vec::new();
        for f in tum_frames(&dir, "depth_gt", 1) {
            let f = f.perfect();
            let eq = stage.frame_equations(&f.gr, &[]).unwrap();
            if let Some(h) = filter_state(&mut filter, f.stamp, &eq) {
                r.push(filter.contradiction(&h, &eq));
            }
        }
        eprintln!("{name}: {r:.2?}");
    }
}

fn filter_state(
    filter: &mut arlight_illumination::temporal::TemporalFilter,
    stamp: f64,
    eq: &arlight_illumination::NormalEquations,
) -> Option<arlight_illumination::NormalEquations> {
    let before = filter
        .update(stamp, &arlight_illumination::NormalEquations::default())
        .clone();
    let out = (before.rows > 0.0).then(|| before.clone());
    filter.update(stamp, eq);
    out
}
