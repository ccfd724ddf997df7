//! Helpers of the out-of-view shadow tests (`out_of_view_real.rs`, `out_of_view_virtual.rs`).
use super::*;
use arlight_compositor::{Compositor, CompositorConfig, Shadows, ToneMap};
use arlight_core::GBuffer;
use glam::Vec3;

pub const FLOOR: Solid = Solid::Plane {
    point: Vec3::ZERO,
    normal: Vec3::Z,
};

/// Whether every point of `points` is outside `gr`'s pinhole frustum beyond one and the same
/// image edge (so their convex hull, a box or a sphere's bounding box, is outside the view).
pub fn outside_frustum(gr: &GBuffer, points: &[Vec3]) -> bool {
    let view_from_world = gr.t_world_view.to_affine().inverse();
    let (w, h) = gr.projection.size();
    let uv: Vec<_> = points
        .iter()
        .map(|&p| {
            let q = view_from_world.transform_point3(p);
            (q.z > 0.0).then(|| gr.projection.project(q).unwrap().0)
        })
        .collect();
    if uv.iter().any(Option::is_none) {
        return false;
    }
    let uv: Vec<_> = uv.into_iter().flatten().collect();
    let beyond = [
        |q: glam::Vec2, _: f32, _: f32| q.x < -0.5,
        |q: glam::Vec2, w: f32, _: f32| q.x > w - 0.5,
        |q: glam::Vec2, _: f32, _: f32| q.y < -0.5,
        |q: glam::Vec2, _: f32, h: f32| q.y > h - 0.5,
    ];
    beyond
        .iter()
        .any(|edge| uv.iter().all(|&q| edge(q, w as f32, h as f32)))
}

pub fn corners(min: Vec3, max: Vec3) -> Vec<Vec3> {
    (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        })
        .collect()
}

pub fn compositor(objects: Vec<arlight_compositor::VirtualObject>, shadows: Shadows) -> Compositor {
    let c = CompositorConfig {
        shadows,
        // `sh` is the paper's path, which tone maps by eq 13.
        tone_map: match shadows {
            Shadows::Sh => ToneMap::Reinhard,
            Shadows::Directional => ToneMap::Differential,
        },
        // Only the shadowing is measured here (the bounce light has its own tests).
        indirect: false,
        ..config(objects)
    };
    Compositor::new(c).unwrap()
}

pub fn max_channel_diff(a: [u8; 3], b: [u8; 3]) -> i32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as i32 - y as i32).abs())
        .max()
        .unwrap()
}
