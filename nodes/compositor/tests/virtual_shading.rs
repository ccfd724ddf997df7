//! A virtual sphere on a real floor, lit from one side: the half facing the light is the bright
//! one, whatever the light's side, in both modes and both shadow paths, with and without an
//! auxiliary view over the scene.
mod common;
use arlight_compositor::{Compositor, CompositorInput, Shadows};
use arlight_core::image::luma;
use arlight_illumination::TransferMode;
use common::*;
use glam::Vec3;

/// Mean luma of the virtual pixels left and right of the sphere's image centre.
fn halves(input: &CompositorInput, mode: TransferMode, shadows: Shadows) -> (f32, f32) {
    let mut c = config(vec![sphere("ball", [0.0, 0.0, 0.1], 0.1, [0.8; 3])]);
    c.mode = mode;
    c.shadows = shadows;
    let out = Compositor::new(c).unwrap().composite(input).unwrap();
    let (w, h) = (out.image.width(), out.image.height());
    let (mut sum_u, mut n) = (0f32, 0f32);
    for v in 0..h {
        for u in 0..w {
            if *out.virtual_mask.get(u, v) == 1 {
                sum_u += u as f32;
                n += 1.0;
            }
        }
    }
    assert!(n > 200.0, "the sphere is in view: {n} pixels");
    let centre = sum_u / n;
    let (mut left, mut right) = ((0f32, 0f32), (0f32, 0f32));
    for v in 0..h {
        for u in 0..w {
            if *out.virtual_mask.get(u, v) == 1 {
                let y = luma(*out.image.get(u, v)) as f32;
                let side = if (u as f32) < centre {
                    &mut left
                } else {
                    &mut right
                };
                side.0 += y;
                side.1 += 1.0;
            }
        }
    }
    (left.0 / left.1, right.0 / right.1)
}

#[test]
fn the_half_facing_the_light_is_the_bright_one() {
    let k = intrinsics(160, 120, 150.0);
    let floor = [Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    }];
    let gr = gbuffer(k, look_at([0.0, -1.2, 1.0], [0.0, 0.0, 0.0]), &floor, 150);
    let top = top_view([0.0, 0.0], 2.0, 2.0, 128, &floor);
    // The camera looks along +y: world +x is image right.
    for (side, toward) in [("right", Vec3::X), ("left", Vec3::NEG_X)] {
        let light = directional_light(toward + Vec3::Z, 0.5, 0.03);
        for aux in [vec![], vec![top.clone()]] {
            let input = CompositorInput {
                gr: gr.clone(),
                aux: aux.clone().into(),
                light: light.clone(),
            };
            for mode in [TransferMode::Full, TransferMode::Fast] {
                for shadows in [Shadows::Directional, Shadows::Sh] {
                    let (l, r) = halves(&input, mode, shadows);
                    let what = format!("light {side}, {} aux, {mode:?}, {shadows:?}", aux.len());
                    let (lit, dark) = if side == "right" { (r, l) } else { (l, r) };
                    println!("{what}: lit half {lit:.1}, other half {dark:.1}");
                    assert!(lit > dark + 20.0, "{what}: lit {lit:.1}, other {dark:.1}");
                }
            }
        }
    }
}
