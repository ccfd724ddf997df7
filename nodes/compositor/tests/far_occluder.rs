//! A real surface far from a virtual object does not block its light: a side view's depth test
//! finds whatever lies in front of a point along that view's ray — here a wall 65 cm from the
//! object, between the side camera and it — and only surfaces within reach may count as
//! blocking: for the SSDO samples (`compositor.rs`'s `OCCLUDER_REACH`) and for the real-shadow
//! march toward the light (`march.rs`'s `MARCH_THICKNESS`). Without those bounds the wall put
//! the whole frame in shadow and took the light of the object's side facing it.
mod common;
use arlight_compositor::{Compositor, CompositorInput};
use common::*;
use glam::Vec3;

#[test]
fn a_wall_across_the_room_in_a_side_view_leaves_the_virtual_object_as_it_was() {
    let floor = Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    };
    // The wall: 65 cm on −x of the sphere, 1 m tall, between it and the side camera.
    let wall = Solid::Aabb {
        min: Vec3::new(-0.70, -1.0, 0.0),
        max: Vec3::new(-0.65, 1.0, 1.0),
    };
    let k = intrinsics(128, 96, 120.0);
    let gr = gbuffer(k, look_at([0.0, -1.0, 0.6], [0.0, 0.0, 0.1]), &[floor], 150);
    let side = gbuffer(
        intrinsics(96, 96, 60.0),
        look_at([-1.5, 0.0, 0.3], [0.0, 0.0, 0.1]),
        &[floor, wall],
        150,
    );
    let compositor =
        Compositor::new(config(vec![sphere("ball", [0.0, 0.0, 0.1], 0.1, [0.8; 3])])).unwrap();
    let light = directional_light(Vec3::new(0.3, -0.5, 0.8), 0.5, 0.08);
    let shade = |aux: Vec<_>| {
        compositor
            .composite(&CompositorInput {
                gr: gr.clone(),
                aux: aux.into(),
                light: light.clone(),
            })
            .unwrap()
    };
    let (alone, with_side) = (shade(vec![]), shade(vec![side]));
    let (mut n, mut sum, mut max) = (0usize, 0f64, 0i32);
    for v in 0..k.height {
        for u in 0..k.width {
            let (a, b) = (alone.image.get(u, v), with_side.image.get(u, v));
            let d = (0..3)
                .map(|c| (a[c] as i32 - b[c] as i32).abs())
                .max()
                .unwrap();
            sum += d as f64;
            max = max.max(d);
            n += usize::from(*alone.virtual_mask.get(u, v) == 1);
        }
    }
    let mean = sum / (k.width * k.height) as f64;
    println!("{n} virtual pixels; over the frame: mean change {mean:.3}, max {max}");
    assert!(n > 300, "{n}");
    assert!(mean < 0.05 && max <= 2, "mean {mean:.3}, max {max}");
}
