//! A virtual sphere on a flat real floor lit from a known direction casts its shadow away from
//! the light, leaves distant pixels untouched, and `fast` agrees with `full`.
mod common;
use arlight_compositor::{Composite, Compositor, CompositorInput, Shadows};
use arlight_core::image::luma;
use arlight_illumination::TransferMode;
use common::*;
use glam::Vec3;

/// Light from azimuth 0 (+x), elevation 45°.
fn toward_light() -> Vec3 {
    Vec3::new(1.0, 0.0, 1.0).normalize()
}

fn floor_input() -> CompositorInput {
    let k = intrinsics(160, 120, 150.0);
    let floor = [Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    }];
    CompositorInput {
        gr: gbuffer(k, look_at([0.0, -1.2, 1.0], [0.0, 0.0, 0.0]), &floor, 150),
        aux: Default::default(),
        light: directional_light(toward_light(), 0.5, 0.03),
    }
}

fn composite(input: &CompositorInput, mode: TransferMode, shadows: Shadows) -> Composite {
    let mut c = config(vec![sphere("ball", [0.0, 0.0, 0.1], 0.1, [0.8; 3])]);
    c.mode = mode;
    c.shadows = shadows;
    c.indirect = false;
    Compositor::new(c).unwrap().composite(input).unwrap()
}

#[test]
fn the_shadow_falls_away_from_the_light_and_far_pixels_stay() {
    for shadows in [Shadows::Sh, Shadows::Directional] {
        shadow_falls_away(shadows);
    }
}

fn shadow_falls_away(shadows: Shadows) {
    let input = floor_input();
    let out = composite(&input, TransferMode::Full, shadows);
    let camera = input.gr.color.as_ref().unwrap();
    let (mut sum, mut weight, mut far_max) = (Vec3::ZERO, 0.0f32, 0i32);
    for v in 0..120 {
        for u in 0..160 {
            if *out.virtual_mask.get(u, v) == 1 {
                continue;
            }
            let p = input.gr.world_point(u, v).unwrap();
            let darker = luma(*camera.get(u, v)) - luma(*out.image.get(u, v));
            if darker > 2.0 {
                sum += p * darker;
                weight += darker;
            }
            if p.truncate().length() > 0.1 + 0.25 + 0.1 {
                let d = out.image.get(u, v).iter().zip(camera.get(u, v));
                far_max = far_max.max(d.map(|(a, b)| (*a as i32 - *b as i32).abs()).max().unwrap());
            }
        }
    }
    let centroid = sum / weight;
    println!(
        "{shadows:?}: shadow centroid {centroid} (weight {weight}), far pixels max |Δ| {far_max}"
    );
    // Along −LD projected on the floor from the foot (0, 0, 0): toward −x, on the y = 0 line.
    assert!(weight > 100.0, "a visible shadow: {weight}");
    assert!(centroid.x < -0.03 && centroid.x > -0.25, "{centroid}");
    assert!(centroid.y.abs() < 0.03, "{centroid}");
    assert_eq!(
        far_max, 0,
        "pixels beyond the sample radius of the sphere keep their value"
    );
    // The sun side of the sphere is brighter than its shadow side.
    let side = |x: f32| {
        let p = input.gr.projection;
        let q = input
            .gr
            .t_world_view
            .inverse()
            .to_affine()
            .transform_point3(Vec3::new(x, 0.0, 0.1));
        let (uv, _) = p.project(q).unwrap();
        luma(*out.image.get(uv.x.round() as u32, uv.y.round() as u32))
    };
    assert!(
        side(0.09) > side(-0.09) + 20.0,
        "{} vs {}",
        side(0.09),
        side(-0.09)
    );
}

#[test]
fn fast_agrees_with_full() {
    for shadows in [Shadows::Sh, Shadows::Directional] {
        fast_agrees(shadows);
    }
}

fn fast_agrees(shadows: Shadows) {
    let input = floor_input();
    let full = composite(&input, TransferMode::Full, shadows);
    let fast = composite(&input, TransferMode::Fast, shadows);
    assert_eq!(full.virtual_mask, fast.virtual_mask);
    let diff: Vec<f32> = full
        .image
        .as_slice()
        .iter()
        .zip(fast.image.as_slice())
        .map(|(a, b)| (luma(*a) - luma(*b)).abs())
        .collect();
    let mean = diff.iter().sum::<f32>() / diff.len() as f32;
    let changed: Vec<f32> = diff
        .iter()
        .zip(full.shadow.as_slice())
        .filter(|(_, s)| **s < -0.01)
        .map(|(d, _)| *d)
        .collect();
    let shadow_mean = changed.iter().sum::<f32>() / changed.len().max(1) as f32;
    let max = diff.iter().cloned().fold(0.0, f32::max);
    println!("{shadows:?}: full vs fast: mean |Δluma| {mean:.3} over the frame, {shadow_mean:.3} over {} shadow pixels, max {max:.1}", changed.len());
    assert!(mean < 0.5, "{mean}");
    assert!(shadow_mean < 3.0, "{shadow_mean}");
}
