//! Real geometry in front of a virtual object hides it exactly where the real depth is smaller,
//! and without visible virtual geometry the composite is the camera image (differential
//! rendering's core promise).
mod common;
use arlight_compositor::{Compositor, CompositorInput, LightUsed};
use arlight_core::{LightEstimate, Se3};
use common::*;
use glam::Vec3;

#[test]
fn a_real_box_in_front_hides_the_virtual_sphere_where_it_is_nearer() {
    // Identity pose: world = optical frame. A wall at z = 3 and a box face at z = 0.9 covering
    // x < 0 (the left half of the image); a virtual sphere r = 0.3 at z = 1.5 straddles both.
    let k = intrinsics(160, 120, 150.0);
    let solids = [
        Solid::Plane {
            point: Vec3::new(0.0, 0.0, 3.0),
            normal: Vec3::NEG_Z,
        },
        Solid::Aabb {
            min: Vec3::new(-2.0, -2.0, 0.9),
            max: Vec3::new(0.0, 2.0, 1.0),
        },
    ];
    let gr = gbuffer(k, Se3::IDENTITY, &solids, 128);
    let (centre, radius) = (Vec3::new(0.0, 0.0, 1.5), 0.3f32);
    let compositor = Compositor::new(config(vec![sphere(
        "ball",
        centre.to_array(),
        radius,
        [0.8; 3],
    )]))
    .unwrap();
    let out = compositor
        .composite(&CompositorInput {
            gr,
            aux: Default::default(),
            light: directional_light(Vec3::new(0.3, -1.0, -0.5), 0.6, 0.05),
        })
        .unwrap();
    // Analytic: pixels right of the box edge whose centre ray meets the sphere.
    let hits = |u: u32, v: u32| {
        let d = k.unproject(u as f32, v as f32, 1.0).normalize();
        let b = d.dot(centre);
        b * b - (centre.length_squared() - radius * radius) >= 0.0
    };
    let (mut expected, mut got, mut left, mut disagree) = (0, 0, 0, 0);
    for v in 0..k.height {
        for u in 0..k.width {
            let m = *out.virtual_mask.get(u, v) == 1;
            let visible = (u as f32) > k.cx && hits(u, v);
            expected += visible as usize;
            got += m as usize;
            left += (m && (u as f32) < k.cx) as usize;
            disagree += (m != visible) as usize;
        }
    }
    assert_eq!(
        left, 0,
        "the box hides every virtual pixel left of its edge"
    );
    let perimeter = (std::f32::consts::PI * radius * k.fx / 1.5) as usize;
    println!(
        "mask {got} pixels, analytic {expected}, disagree {disagree} (half perimeter {perimeter})"
    );
    assert!(expected > 1000, "{expected}");
    // Only silhouette pixels of the tessellated sphere may differ (measured: 4 of 1472).
    assert!(
        disagree <= expected / 100,
        "{disagree} pixels differ from the analytic disk"
    );
    assert_eq!(out.light, LightUsed::Estimate);
}

#[test]
fn without_visible_virtual_geometry_the_composite_is_the_camera_image() {
    let k = intrinsics(96, 72, 90.0);
    let eye = [0.0, -1.2, 1.0];
    let floor = [Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    }];
    let mut gr = gbuffer(k, look_at(eye, [0.0, 0.0, 0.0]), &floor, 0);
    // A textured camera image, so equality means bit-identical, not "both gray".
    gr.color = Some(arlight_core::Image::from_fn(96, 72, |u, v| {
        [(u * 2) as u8, (v * 3) as u8, ((u + v) % 256) as u8]
    }));
    let light = directional_light(Vec3::new(1.0, 0.0, 1.0), 0.5, 0.05);
    let input = CompositorInput {
        gr: gr.clone(),
        aux: Default::default(),
        light,
    };
    for objects in [
        vec![],
        vec![sphere("behind", [0.0, -3.0, 1.0], 0.2, [0.8; 3])],
    ] {
        let out = Compositor::new(config(objects))
            .unwrap()
            .composite(&input)
            .unwrap();
        assert_eq!(&out.image, gr.color.as_ref().unwrap());
        assert!(out.virtual_mask.as_slice().iter().all(|&m| m == 0));
        assert!(out.shadow.as_slice().iter().all(|&s| s == 0.0));
    }
    // Confidence 0: still a frame, never NaN; the object appears under ambient light.
    let out = Compositor::new(config(vec![sphere("ball", [0.0, 0.0, 0.1], 0.1, [0.8; 3])]))
        .unwrap()
        .composite(&CompositorInput {
            light: LightEstimate::default(),
            ..input
        })
        .unwrap();
    assert_eq!(out.light, LightUsed::Ambient);
    assert!(out.virtual_mask.as_slice().contains(&1));
    assert!(out.shadow.as_slice().iter().all(|s| s.is_finite()));
}

#[test]
fn malformed_inputs_are_errors_naming_the_problem() {
    let k = intrinsics(32, 24, 30.0);
    let mut gr = gbuffer(k, Se3::IDENTITY, &[], 0);
    gr.color = None;
    let c = Compositor::new(config(vec![])).unwrap();
    let input = CompositorInput {
        gr,
        aux: Default::default(),
        light: LightEstimate::default(),
    };
    let err = c.composite(&input).unwrap_err().to_string();
    assert!(err.contains("no color"), "{err}");
    let mut input = input;
    input.gr.color = Some(arlight_core::Image::filled(8, 8, [0; 3]));
    let err = c.composite(&input).unwrap_err().to_string();
    assert!(err.contains("color is 8x8"), "{err}");
}
