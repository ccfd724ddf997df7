//! Differential rendering (eq 13) leaves a pixel exactly as the camera saw it wherever the
//! virtual object has no influence (R′d = Rd there, so Ifinal = Ic): a sphere on a floor beside
//! a real box, seen by the camera and by an orthographic top view, lit from the side. Pixels
//! farther than the sample radius from the sphere and outside its shadow are bit for bit the
//! camera image, in both modes and both shadow paths; the shadow and contact darkening are
//! there; and the darkening around the sphere has no 2×2 displacement pattern.
mod common;
use arlight_compositor::{CompositorInput, Shadows};
use arlight_core::image::luma;
use arlight_illumination::TransferMode;
use common::*;
use glam::Vec3;

const BALL: ([f32; 3], f32) = ([0.0, 0.0, 0.1], 0.1);
/// A real box 0.5 m from the sphere along −x: in the sphere's orthographic column of the top
/// view's neighbours and in the camera's view, never within the sample radius.
const BOX_MIN: Vec3 = Vec3::new(-0.75, -0.15, 0.0);
const BOX_MAX: Vec3 = Vec3::new(-0.5, 0.15, 0.25);

fn toward_light() -> Vec3 {
    Vec3::new(1.0, 0.3, 0.8).normalize()
}

/// Whether the ray from `p` toward the light passes within `margin` of the sphere.
fn in_shadow_cone(p: Vec3, margin: f32) -> bool {
    let c = Vec3::from(BALL.0) - p;
    let t = c.dot(toward_light());
    t > 0.0 && (c - toward_light() * t).length() < BALL.1 + margin
}

#[test]
fn pixels_the_object_cannot_reach_are_the_camera_image() {
    let k = intrinsics(200, 150, 170.0);
    let solids = [
        Solid::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Z,
        },
        Solid::Aabb {
            min: BOX_MIN,
            max: BOX_MAX,
        },
    ];
    let gr = gbuffer(k, look_at([0.2, -1.2, 0.9], [-0.2, 0.0, 0.0]), &solids, 150);
    let top = top_view([-0.2, 0.0], 2.0, 2.0, 160, &solids);
    let input = CompositorInput {
        gr: gr.clone(),
        aux: vec![top].into(),
        light: directional_light(toward_light(), 0.5, 0.03),
    };
    let camera = gr.color.clone().unwrap();
    for shadows in [Shadows::Directional, Shadows::Sh] {
        for mode in [TransferMode::Full, TransferMode::Fast] {
            let mut c = config(vec![sphere("ball", BALL.0, BALL.1, [0.8; 3])]);
            c.shadows = shadows;
            c.mode = mode;
            let reach = c.transfer.sample_radius;
            let out = arlight_compositor::Compositor::new(c)
                .unwrap()
                .composite(&input)
                .unwrap();
            let (mut far, mut changed_far, mut near_darker, mut box_px) = (0, 0, 0, 0);
            for v in 0..k.height {
                for u in 0..k.width {
                    if *out.virtual_mask.get(u, v) == 1 {
                        continue;
                    }
                    let Some(p) = world(&gr, u, v) else { continue };
                    let (a, b) = (*out.image.get(u, v), *camera.get(u, v));
                    let d = (p - Vec3::from(BALL.0)).length() - BALL.1;
                    // Fast mode's bicubic taps reach two grid cells (8 px ≈ 5 cm here) further.
                    if d > reach + 0.06 && !in_shadow_cone(p, 0.08) {
                        far += 1;
                        if a != b {
                            changed_far += 1;
                        }
                        if p.x < -0.45 {
                            box_px += 1;
                        }
                    } else if d < 0.03 && luma(a) < luma(b) - 2.0 {
                        near_darker += 1;
                    }
                }
            }
            println!("{shadows:?} {mode:?}: {far} far pixels ({box_px} on the box side), {changed_far} changed; {near_darker} darker at contact");
            assert!(far > 10_000 && box_px > 1_000, "{far} {box_px}");
            assert_eq!(changed_far, 0, "{shadows:?} {mode:?}");
            assert!(near_darker > 30, "{shadows:?} {mode:?}: {near_darker}");
        }
    }
}

/// The darkening the sphere casts through the SSDO samples (`shadows: sh`, the paper's path: its
/// shadow is the directions it blocks) has no 2×2 pattern: over the floor around the sphere the
/// four pixel parities, each one displacement set, darken alike.
#[test]
fn the_sampled_darkening_has_no_interleaving_pattern() {
    let k = intrinsics(200, 150, 170.0);
    let floor = [Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    }];
    let gr = gbuffer(k, look_at([0.0, -0.9, 0.7], [0.0, 0.0, 0.0]), &floor, 150);
    let input = CompositorInput {
        gr: gr.clone(),
        aux: Default::default(),
        light: directional_light(Vec3::new(0.3, 0.2, 1.0).normalize(), 0.4, 0.2),
    };
    let camera = gr.color.clone().unwrap();
    for mode in [TransferMode::Full, TransferMode::Fast] {
        let mut c = config(vec![sphere("ball", BALL.0, BALL.1, [0.8; 3])]);
        c.shadows = Shadows::Sh;
        c.mode = mode;
        let out = arlight_compositor::Compositor::new(c)
            .unwrap()
            .composite(&input)
            .unwrap();
        let mut sums = [(0.0f32, 0usize); 4];
        for v in 0..k.height {
            for u in 0..k.width {
                let Some(p) = world(&gr, u, v) else { continue };
                if *out.virtual_mask.get(u, v) == 1 || !(0.1..0.2).contains(&p.truncate().length())
                {
                    continue;
                }
                let delta = luma(*out.image.get(u, v)) - luma(*camera.get(u, v));
                let s = &mut sums[(u % 2 + 2 * (v % 2)) as usize];
                *s = (s.0 + delta, s.1 + 1);
            }
        }
        let means = sums.map(|(s, n)| s / n.max(1) as f32);
        let mean = means.iter().sum::<f32>() / 4.0;
        let spread = means.iter().fold(f32::MIN, |a, &b| a.max(b))
            - means.iter().fold(f32::MAX, |a, &b| a.min(b));
        println!("{mode:?}: change per parity {means:?} levels, spread {spread:.2}");
        assert!(
            mean < -0.4,
            "{mode:?}: the sphere darkens the floor around it: {mean}"
        );
        assert!(spread < 0.25 * mean.abs(), "{mode:?}: {means:?}");
    }
}
