//! The AR frame against the path-traced truth of inserting the default sphere into the desk
//! (tests/common/truth.rs), under a side, a front and a back lamp, scored per region by
//! `arlight_eval::ar`. With the true light (which separates the compositor from the light
//! estimate) and with the estimate: away from the object and its effect the frame stays the
//! camera's, the shadow of a side lamp removes about half the no-shadow error, and no lamp's
//! composite is worse than drawing no shadow. `cargo run --example ar_truth` prints the table
//! and writes the pictures.
#[path = "common/truth.rs"]
mod truth;

use arlight_compositor::{Compositor, CompositorConfig, CompositorInput, Shadows};
use arlight_eval::ar::{ArScores, Regions};
use arlight_illumination::TransferMode;

fn score(case: &truth::TruthCase, config: CompositorConfig, true_light: bool) -> ArScores {
    let light = if true_light {
        &case.true_light
    } else {
        &case.estimate
    };
    let composite = Compositor::new(config)
        .unwrap()
        .composite(&CompositorInput {
            gr: case.gr.clone(),
            aux: vec![],
            light: light.clone(),
        })
        .unwrap();
    let regions = Regions::new(&case.camera, &case.truth, &composite.virtual_mask);
    ArScores::new(&case.camera, &case.truth, &composite.image, &regions)
}

#[test]
fn the_ar_frame_against_the_truth_under_side_front_and_back_lamps() {
    for (lamp, _, _) in truth::LAMPS {
        let case = truth::case(lamp, 0, 16);
        for true_light in [true, false] {
            for mode in [TransferMode::Full, TransferMode::Fast] {
                for shadows in [Shadows::Directional, Shadows::Sh] {
                    let config = CompositorConfig {
                        mode,
                        shadows,
                        ..CompositorConfig::default()
                    };
                    let s = score(&case, config, true_light);
                    let what = format!("{lamp} true light {true_light} {mode:?} {shadows:?}");
                    println!(
                        "{what}: object {:.1}, effect {:.1} / no shadow {:.1} = {:.2}, outside mean {:.3}",
                        s.object, s.effect, s.no_shadow, s.effect_ratio(), s.outside_mean
                    );
                    assert!(
                        s.effect_pixels > 50 && s.object_pixels > 100,
                        "{what}: {s:?}"
                    );
                    // Outside the object and the truth's effect region the frame is the camera's
                    // (the shadow's own outline aside, where ours and the truth's differ).
                    assert!(s.outside_mean <= 0.05, "{what}: {s:?}");
                    assert!(s.effect_ratio() <= 1.05, "{what}: {s:?}");
                    if shadows == Shadows::Directional && lamp == "side_right" {
                        assert!(s.effect_ratio() < 0.65, "{what}: {s:?}");
                    }
                    if shadows == Shadows::Directional && true_light && lamp.starts_with('s') {
                        assert!(s.effect_ratio() < 0.95, "{what}: {s:?}");
                    }
                    if shadows == Shadows::Directional
                        && true_light
                        && matches!(lamp, "side_right" | "back")
                    {
                        assert!(s.object < 11.0, "{what}: {s:?}");
                    }
                }
            }
        }
    }
}
