//! The AR frame against the truth of inserting the virtual sphere, on the desk scene under side,
//! front and back lamps: `cargo run --release -p arlight-compositor --example ar_truth -- OUT`
//! (`AR_FRAMES=0,15`, `AR_SPP=64`). Prints the per-region errors (module `arlight_eval::ar`)
//! with the estimated and the true light, and writes truth | ours | camera | 4×error pictures
//! per lamp, frame, light and mode into OUT.
#[path = "../tests/common/truth.rs"]
mod truth;

use arlight_compositor::{Compositor, CompositorConfig, CompositorInput, Shadows, ToneMap};
use arlight_eval::ar::{focus, picture, ArScores, Regions};
use arlight_illumination::TransferMode;

fn main() -> anyhow::Result<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/ar_truth".into());
    std::fs::create_dir_all(&out)?;
    let var = |name: &str| std::env::var(name).ok();
    let frames: Vec<usize> = var("AR_FRAMES")
        .map(|s| s.split(',').filter_map(|f| f.parse().ok()).collect())
        .unwrap_or_else(|| vec![0, 15]);
    let spp = var("AR_SPP").and_then(|s| s.parse().ok()).unwrap_or(64);
    let modes = [
        (
            "full",
            Shadows::Directional,
            TransferMode::Full,
            ToneMap::Differential,
        ),
        (
            "fast",
            Shadows::Directional,
            TransferMode::Fast,
            ToneMap::Differential,
        ),
        ("paper", Shadows::Sh, TransferMode::Fast, ToneMap::Reinhard),
    ];
    for (lamp, _, _) in truth::LAMPS {
        for &frame in &frames {
            let case = truth::case(lamp, frame, spp);
            println!(
                "{lamp} frame {frame}: LD {:.1}° off, intensity {:.3} (true {:.3})",
                case.estimate
                    .dominant_direction_world
                    .angle_between(case.true_light.dominant_direction_world)
                    .to_degrees(),
                case.estimate.intensity,
                case.true_light.intensity
            );
            for (light_name, light) in [("est", &case.estimate), ("true", &case.true_light)] {
                for (name, shadows, mode, tone_map) in modes {
                    let config = CompositorConfig {
                        shadows,
                        mode,
                        tone_map,
                        ..CompositorConfig::default()
                    };
                    let composite = Compositor::new(config)?.composite(&CompositorInput {
                        gr: case.gr.clone(),
                        aux: Default::default(),
                        light: light.clone(),
                    })?;
                    let regions = Regions::new(&case.camera, &case.truth, &composite.virtual_mask);
                    let s = ArScores::new(&case.camera, &case.truth, &composite.image, &regions);
                    println!(
                        "  {light_name:4} {name:5}: object {:5.1}  effect {:5.1} / no shadow {:5.1} = {:.2}  outside mean {:.3} max {:.0}  ({} / {} px)",
                        s.object, s.effect, s.no_shadow, s.effect_ratio(), s.outside_mean,
                        s.outside_max, s.object_pixels, s.effect_pixels
                    );
                    picture(
                        &case.camera,
                        &case.truth,
                        &composite.image,
                        focus(&regions, 6),
                        3,
                    )
                    .save(format!("{out}/{lamp}_{frame:02}_{light_name}_{name}.png"))?;
                }
            }
        }
    }
    Ok(())
}
