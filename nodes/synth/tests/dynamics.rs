//! Dynamic scenes: an occluder that leaves the view keeps its shadow (Fig. 1 middle of the paper),
//! and a paddle moves through the view.
mod common;
use arlight_core::image::luma;
use arlight_synth::{RenderSettings, RenderedFrame, Renderer, Scene};
use glam::Vec3;

/// World points and luma of every pixel with depth.
fn points(f: &RenderedFrame, k: &arlight_core::Intrinsics) -> Vec<(Vec3, f32)> {
    let mut out = Vec::new();
    for v in 0..k.height {
        for u in 0..k.width {
            let z = *f.depth.get(u, v);
            if z.is_finite() {
                let p = f
                    .t_world_camera
                    .transform_point(k.unproject(u as f32, v as f32, z).as_dvec3());
                out.push((p.as_vec3(), luma(*f.color.get(u, v))));
            }
        }
    }
    out
}

fn mean_luma_near(pts: &[(Vec3, f32)], c: Vec3, r: f32) -> f32 {
    let near: Vec<f32> = pts
        .iter()
        .filter(|p| p.0.distance(c) < r)
        .map(|p| p.1)
        .collect();
    near.iter().sum::<f32>() / near.len().max(1) as f32
}

#[test]
fn leaves_leave_the_view_but_their_shadow_stays() {
    let k = common::small_camera(2);
    let settings = RenderSettings {
        intrinsics: k,
        spp: 8,
        ..RenderSettings::default()
    };
    let r = Renderer::new(
        Scene::load("plant_leaves_view").unwrap(),
        "front_left",
        60,
        settings,
    )
    .unwrap();
    let leaves = |p: &[(Vec3, f32)]| p.iter().filter(|x| x.0.z > 0.68).count();
    let first = r.render_frame(0);
    let a = points(&first, &k);
    assert!(leaves(&a) > 30, "{}", leaves(&a));
    // The first frame in which no leaf is in view.
    let gone = (1..60)
        .find(|&i| {
            let d = r.depth_at(i, r.pose(i));
            let f = RenderedFrame {
                depth: d,
                ..first.clone()
            };
            leaves(&points(&f, &k)) == 0
        })
        .expect("the leaves leave the view");
    eprintln!("leaves out of view from frame {gone}");
    let b = points(&r.render_frame(gone), &k);
    assert_eq!(leaves(&b), 0);
    let shadow = Vec3::new(-0.1, 0.0, 0.4);
    let lit = Vec3::new(0.3, -0.25, 0.4);
    for (name, pts) in [("first frame", &a), ("leaves gone", &b)] {
        let (s, l) = (
            mean_luma_near(pts, shadow, 0.03),
            mean_luma_near(pts, lit, 0.03),
        );
        eprintln!("{name}: table luma in the leaf shadow {s:.1}, in the open {l:.1}");
        assert!(s < 0.6 * l, "{name}: {s} vs {l}");
    }
}

#[test]
fn paddle_moves_through_the_view() {
    let k = common::small_camera(2);
    let settings = RenderSettings {
        intrinsics: k,
        spp: 1,
        ..RenderSettings::default()
    };
    let r = Renderer::new(Scene::load("desk_dynamic").unwrap(), "front", 60, settings).unwrap();
    let paddle_x = |i: usize| {
        // The board spans y = −0.16…−0.14 above every other object's top (z > 0.67 m).
        let p: Vec<Vec3> = points(&r.render_frame(i), &k)
            .into_iter()
            .map(|p| p.0)
            .filter(|p| p.z > 0.67 && (p.y + 0.15).abs() < 0.015)
            .collect();
        assert!(p.len() > 5, "frame {i}: paddle not in view");
        p.iter().map(|p| p.x).sum::<f32>() / p.len() as f32
    };
    let (x0, x30) = (paddle_x(0), paddle_x(30));
    // 1 s at 0.4 m/s.
    assert!((x30 - x0 - 0.4).abs() < 0.05, "{x0} → {x30}");
}
