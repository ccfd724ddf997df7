//! Color bleeding (eqs 10–12, 14): a red virtual box next to a white real wall reddens the wall
//! beside it, and Ii is exactly zero where no sample sees virtual geometry.
mod common;
use arlight_compositor::{Compositor, CompositorInput, ObjectPose, VirtualObject, VirtualShape};
use common::*;
use glam::Vec3;

fn red_box() -> VirtualObject {
    VirtualObject {
        name: "red box".into(),
        shape: VirtualShape::Box {
            size: [0.2, 0.2, 0.2],
        },
        albedo: [0.9, 0.1, 0.1],
        t_world_object: ObjectPose {
            translation: [0.0, 0.38, 0.3],
            ..ObjectPose::default()
        },
        scale: 1.0,
    }
}

#[test]
fn a_red_box_reddens_the_white_wall_beside_it_and_nothing_far_away() {
    // The wall y = 0.5 faces the camera (−y); the box's back face is 2 cm in front of it. The
    // camera looks from the right so the box's lit +x face, which faces the wall, is in view.
    let k = intrinsics(160, 120, 150.0);
    let wall = [Solid::Plane {
        point: Vec3::new(0.0, 0.5, 0.0),
        normal: Vec3::NEG_Y,
    }];
    let input = CompositorInput {
        gr: gbuffer(k, look_at([1.0, -1.0, 0.6], [0.15, 0.5, 0.3]), &wall, 180),
        aux: Default::default(),
        light: directional_light(Vec3::new(1.0, -1.0, 0.5), 0.6, 0.03),
    };
    let compositor = Compositor::new(config(vec![red_box()])).unwrap();
    let layers = compositor.layers(&input).unwrap();
    let out = compositor.composite(&input).unwrap();
    let (mut near_ratio, mut near_n, mut far_n) = (0.0f32, 0, 0);
    let (mut near_ii, mut near_ig) = (0.0f32, 0.0f32);
    for v in 0..k.height {
        for u in 0..k.width {
            if *out.virtual_mask.get(u, v) == 1 {
                continue;
            }
            let p = input.gr.world_point(u, v).unwrap();
            let ii = *layers.ri_prime.get(u, v);
            if p.x > 0.12 && p.x < 0.2 && (p.z - 0.3).abs() < 0.08 {
                let [r, g, _] = out.image.get(u, v).map(|c| c as f32);
                near_ratio += r / g;
                near_n += 1;
                near_ii += ii.x;
                near_ig += ii.y;
            }
            // Beyond the sample radius from the box (x ≤ 0.1) no sample can see it.
            if p.x > 0.1 + 0.25 + 0.05 {
                assert_eq!(ii, Vec3::ZERO, "Ii at ({u}, {v}) = {p}");
                far_n += 1;
            }
        }
    }
    let near_ratio = near_ratio / near_n as f32;
    println!("wall beside the box: red/green {near_ratio:.3} over {near_n} pixels (camera 1.0), mean R′i.r {:.4}; {far_n} far pixels with Ii = 0", near_ii / near_n as f32);
    assert!(near_n > 50 && far_n > 1000, "{near_n} {far_n}");
    // Measured 1.010: the paper's "subtle effects of indirect illumination". In linear light the
    // bounce is colored by the box's albedo (0.9, 0.1, 0.1): red well above green.
    assert!(near_ratio > 1.005, "{near_ratio}");
    assert!(
        near_ii > 0.0 && near_ii > 5.0 * near_ig,
        "{near_ii} vs {near_ig}"
    );
    // Without the indirect term the wall beside the box stays gray (but on the pixels the
    // box's outline crosses, which show some of the box).
    let mut c = config(vec![red_box()]);
    c.indirect = false;
    let plain = Compositor::new(c).unwrap().composite(&input).unwrap();
    let mask = &plain.virtual_mask;
    let beside_outline = |u: u32, v: u32| {
        (-1..=1)
            .any(|dv| (-1..=1).any(|du| mask.get_checked(u as i64 + du, v as i64 + dv) == Some(&1)))
    };
    for v in 0..mask.height() {
        for u in 0..mask.width() {
            let a = plain.image.get(u, v);
            if !beside_outline(u, v) {
                assert!(a[0] == a[1] && a[1] == a[2], "({u}, {v}): {a:?}");
            }
        }
    }
}

/// R′i of the virtual sphere's lowest visible pixels over a real floor of camera gray `gray`.
fn underside_bounce(gray: u8) -> f32 {
    let k = intrinsics(160, 120, 150.0);
    let floor = [Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    }];
    let input = CompositorInput {
        gr: gbuffer(k, look_at([0.0, -1.2, 1.0], [0.0, 0.0, 0.0]), &floor, gray),
        aux: Default::default(),
        light: directional_light(Vec3::new(1.0, -0.3, 0.8), 0.5, 0.03),
    };
    let c = Compositor::new(config(vec![sphere("ball", [0.0, 0.0, 0.1], 0.1, [0.8; 3])])).unwrap();
    let layers = c.layers(&input).unwrap();
    let labels = &layers.labels[0];
    let lowest = (0..labels.height())
        .rev()
        .find(|&v| (0..labels.width()).any(|u| *labels.get(u, v) != u16::MAX))
        .expect("the sphere is in view");
    let (mut sum, mut n) = (0.0, 0.0);
    for v in lowest - 3..=lowest - 1 {
        for u in 0..labels.width() {
            if *labels.get(u, v) != u16::MAX {
                sum += layers.ri_prime.get(u, v).x;
                n += 1.0;
            }
        }
    }
    sum / n
}

/// The floor under a virtual sphere is its underside's light: R′i there follows what the camera
/// records of the floor (a brighter floor, proportionally more bounce), and is a good part of the
/// A_r·Ic a surface facing straight down onto it would get — the samples within the sample
/// radius see only part of the floor, but each blocked direction brings its whole solid angle
/// (eq 10; SSDO's patch-area form gave under an eighth).
#[test]
fn the_floor_lights_the_underside_of_a_virtual_sphere_as_the_camera_sees_it() {
    let (dim, bright) = (underside_bounce(100), underside_bounce(140));
    let lin = |g: u8| arlight_core::image::srgb_to_linear(g);
    let expected = lin(140) / lin(100);
    assert!(
        (bright / dim - expected).abs() < 0.05 * expected,
        "bounce {dim} → {bright}, floor ×{expected}"
    );
    let full = 0.5 * lin(140);
    assert!(
        bright > 0.125 * full && bright < full,
        "{bright} against A_r·Ic = {full}"
    );
}
