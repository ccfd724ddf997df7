//! Light estimation on the Mitsuba reference (30 frames, one 0.5 m lamp 2 m from the desk, true
//! depth and poses, downsampled 4× to 160×120): dominant-direction error of every readout against
//! lights.json, per frame and temporally filtered, and the default stage end to end.
mod common;

use arlight_core::sh::fibonacci_sphere;
use arlight_core::Stage;
use arlight_illumination::readout::dominant;
use arlight_illumination::temporal::TemporalFilter;
use arlight_illumination::{
    IlluminationConfig, IlluminationInput, LightEstimator, Readout, TransferConfig, TransferMode,
    VisibilityMode,
};
use common::{angle_deg, mitsuba_frames, quantile, Frame};

const READOUTS: [Readout; 2] = [Readout::Band1, Readout::DirectionalAmbient];

/// Per-frame errors (degrees) of each readout, with the filter's τ = `time_constant`.
fn errors(frames: &[Frame], config: IlluminationConfig) -> [Vec<f32>; 2] {
    let estimator = LightEstimator::new(config).unwrap();
    let search = fibonacci_sphere(2048);
    let mut filter = TemporalFilter::new(
        config.time_constant,
        config.restart_share,
        config.regularization,
    );
    let mut out: [Vec<f32>; 2] = Default::default();
    for f in frames {
        let frame = estimator.frame_equations(&f.gr, &[]).unwrap();
        let eq = filter.update(f.stamp, &frame).clone();
        let l = eq.solve(config.regularization).unwrap().l[0];
        for (errs, readout) in out.iter_mut().zip(READOUTS) {
            let d = dominant(readout, &eq, &l, &search).unwrap();
            errs.push(angle_deg(d.direction, f.light_world));
        }
    }
    out
}

/// Every cell of the table is held under a ceiling: what it measures (release, 30 frames at
/// 160×120; the comment beside each) plus a margin, 5° on the paper's band-1 readout (kept as
/// the baseline the other is compared against) and 1.5° on the median / 2° on the p90 of
/// `directional_ambient`, the readout the stage uses. The margins cover a change of summation
/// order; a regression of the estimate (a worse transfer, filter or readout) breaks them.
#[test]
fn dominant_direction_accuracy_per_readout() {
    let frames = mitsuba_frames(2);
    let base = IlluminationConfig::default();
    // (variant, config, ceilings [band1, directional_ambient] × [median, p90] in degrees)
    let variants = [
        (
            "full, continuous K, per frame",
            IlluminationConfig {
                time_constant: 0.0,
                ..base
            },
            // measured 59.1 / 69.5, 12.4 / 15.2
            [[64.1, 74.5], [13.9, 17.2]],
        ),
        (
            "full, continuous K, filtered τ",
            base,
            // measured 57.2 / 58.2, 11.1 / 12.2
            [[62.2, 63.2], [12.6, 14.2]],
        ),
        (
            "fast, continuous K, per frame",
            IlluminationConfig {
                time_constant: 0.0,
                mode: TransferMode::Fast,
                ..base
            },
            // measured 53.7 / 66.0, 13.9 / 17.0
            [[58.7, 71.0], [15.4, 19.0]],
        ),
        (
            "fast, continuous K, filtered τ",
            IlluminationConfig {
                mode: TransferMode::Fast,
                ..base
            },
            // measured 47.0 / 53.2, 12.7 / 13.9
            [[52.0, 58.2], [14.2, 15.9]],
        ),
        (
            "full, binary K, per frame",
            IlluminationConfig {
                time_constant: 0.0,
                transfer: TransferConfig {
                    visibility: VisibilityMode::Binary,
                    ..base.transfer
                },
                ..base
            },
            // measured 53.7 / 64.6, 12.6 / 16.4
            [[58.7, 69.6], [14.1, 18.4]],
        ),
    ];
    eprintln!(
        "\n{:<34} {:>20} {:>24}",
        "variant (median / p90 °)", "band1", "directional_ambient"
    );
    let mut medians = Vec::new();
    let mut over = Vec::new();
    for (name, config, ceilings) in variants {
        let e = errors(&frames, config);
        let cells = e.each_ref().map(|v| [quantile(v, 0.5), quantile(v, 0.9)]);
        let text = |[m, p]: [f32; 2]| format!("{m:.1} / {p:.1}");
        eprintln!("{name:<34} {:>20} {:>24}", text(cells[0]), text(cells[1]));
        for ((readout, cell), ceiling) in READOUTS.iter().zip(cells).zip(ceilings) {
            for ((what, got), max) in ["median", "p90"].iter().zip(cell).zip(ceiling) {
                if got.is_nan() || got >= max {
                    over.push(format!("{name}, {readout:?} {what}: {got}° ≥ {max}°"));
                }
            }
        }
        medians.push(cells.map(|c| c[0]));
    }
    assert!(
        over.is_empty(),
        "cells over their ceiling:\n{}",
        over.join("\n")
    );
    // The readout this crate adds beats the paper's band-1 readout by far.
    assert!(medians[1][1] < 0.5 * medians[1][0], "{medians:?}");
}

#[test]
fn fast_follows_full_at_320x240() {
    // At 160×120 Fast keeps only a 40×30 grid; at 320×240 (80×60) it has the samples it has at
    // VGA relative to M, so compare there.
    let frames = mitsuba_frames(1);
    let full = errors(&frames, IlluminationConfig::default())[1].clone();
    let fast = errors(
        &frames,
        IlluminationConfig {
            mode: TransferMode::Fast,
            ..Default::default()
        },
    )[1]
    .clone();
    let (a, b) = (quantile(&full, 0.5), quantile(&fast, 0.5));
    eprintln!("320x240 directional_ambient median: full {a:.1}°, fast {b:.1}°");
    assert!((a - b).abs() < 4.0, "full {a}°, fast {b}°");
}

#[test]
fn default_stage_meets_the_desk_goal() {
    let frames = mitsuba_frames(2);
    let mut stage = LightEstimator::new(IlluminationConfig::default()).unwrap();
    let mut errs = Vec::new();
    for f in frames {
        let pose = f.gr.t_world_view;
        let input = IlluminationInput {
            t_world_camera: pose,
            gr: f.gr.into(),
            aux: Default::default(),
            stamp: f.stamp,
        };
        let e = stage.process(input).unwrap();
        assert!(
            e.confidence > 0.0 && e.confidence <= 1.0,
            "{}",
            e.confidence
        );
        assert!(e
            .sh_world
            .iter()
            .chain(&e.ambient_sh_rgb)
            .all(|v| v.is_finite()));
        let back = pose.rotation.as_quat() * e.dominant_direction_camera;
        assert!(back.abs_diff_eq(e.dominant_direction_world, 1e-4), "{back}");
        errs.push(angle_deg(e.dominant_direction_world, f.light_world));
    }
    let (median, p90) = (quantile(&errs, 0.5), quantile(&errs, 0.9));
    eprintln!("default stage: median {median:.1}°, p90 {p90:.1}°");
    // Measured 11.1° / 12.2° (13.3° / 14.0° before module `planes`): the desk goal.
    assert!(median < 12.0, "median {median}° (p90 {p90}°)");
}
