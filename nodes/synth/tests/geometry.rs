//! Depth is geometry: two frames back-projected with their true poses give the same surfaces.
mod common;
use arlight_core::{DepthImage, Intrinsics, Se3};
use arlight_synth::{RenderSettings, Renderer, Scene};
use glam::DVec3;
use std::collections::HashMap;

fn world_points(depth: &DepthImage, k: &Intrinsics, t_world_camera: &Se3) -> Vec<DVec3> {
    let mut out = Vec::new();
    for v in 0..depth.height() {
        for u in 0..depth.width() {
            let z = *depth.get(u, v);
            if z.is_finite() {
                let p = k.unproject(u as f32, v as f32, z).as_dvec3();
                out.push(t_world_camera.transform_point(p));
            }
        }
    }
    out
}

/// Median distance from each point of `query` to its nearest neighbour in `cloud` (voxel hash of
/// 2 cm cells, 27-cell search; queries farther than 2 cm count as 2 cm).
fn median_nn(query: &[DVec3], cloud: &[DVec3]) -> f64 {
    let cell = 0.02;
    let key = |p: DVec3| {
        let c = (p / cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<DVec3>> = HashMap::new();
    for p in cloud {
        grid.entry(key(*p)).or_default().push(*p);
    }
    let mut d: Vec<f64> = query
        .iter()
        .step_by(7)
        .map(|q| {
            let (x, y, z) = key(*q);
            let mut best = cell;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for p in grid.get(&(x + dx, y + dy, z + dz)).into_iter().flatten() {
                            best = best.min(p.distance(*q));
                        }
                    }
                }
            }
            best
        })
        .collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

#[test]
fn two_frames_back_project_to_coincident_clouds() {
    let k = common::small_camera(0);
    let settings = RenderSettings {
        intrinsics: k,
        ..RenderSettings::default()
    };
    let r = Renderer::new(Scene::load("desk").unwrap(), "front_left", 30, settings).unwrap();
    let (a, b) = (0, 10);
    let (pa, pb) = (r.pose(a), r.pose(b));
    assert!(
        pa.translation.distance(pb.translation) > 0.2,
        "the views must differ"
    );
    let ca = world_points(&r.depth_at(a, pa), &k, &pa);
    let cb = world_points(&r.depth_at(b, pb), &k, &pb);
    let med = median_nn(&cb, &ca);
    eprintln!(
        "median nearest-neighbour distance frame {b} → {a}: {:.2} mm",
        med * 1e3
    );
    // Pixel footprint at ~1.8 m is 1.8/525 ≈ 3.5 mm: the median NN of two samplings of the same
    // surfaces is under that (Mitsuba's verify.json: 1.8 mm); a wrong pose gives centimetres.
    assert!(med < 0.003, "{med}");
    // A wrong pose (frame a's depth with frame b's pose) does not coincide.
    let wrong = world_points(&r.depth_at(a, pa), &k, &pb);
    assert!(median_nn(&wrong, &ca) > 0.015);
}
