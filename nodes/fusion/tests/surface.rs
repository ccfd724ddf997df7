//! V against the Mitsuba ground truth: frames integrated at their true poses, then raycast —
//! Gv's depth, its normals, and the orthographic top buffer.
mod common;

use arlight_core::{GBuffer, Se3};
use arlight_fusion::config::AuxConfig;
use arlight_fusion::{
    aux_views, EmptySpace, ProjectiveIntegrator, RayStarts, RaycastView, Raycaster, TsdfVolume,
};
use common::*;
use glam::{DVec3, Vec3};
use std::sync::OnceLock;
use std::time::Instant;

/// Frames 0, 3, … 27 integrated at their true poses into a 128³ volume at 320×240: built once
/// and shared by the tests of this file.
fn fused() -> &'static TsdfVolume {
    static VOLUME: OnceLock<TsdfVolume> = OnceLock::new();
    VOLUME.get_or_init(|| {
        let (k, frames) = frames(0..FRAMES, 1);
        let mut volume = TsdfVolume::new(&desk_volume(128)).unwrap();
        let integrator = ProjectiveIntegrator::new(depth_range());
        let start = Instant::now();
        for f in frames.iter().step_by(3) {
            let stats = integrator.integrate(&mut volume, &f.depth, &k, &f.t_world_camera);
            assert!(stats.voxels > 10_000, "{stats:?}");
        }
        eprintln!("integrated 10 frames in {:?}", start.elapsed());
        volume
    })
}

/// Gv at frame 13's true pose (not among the integrated frames: V predicts a new view) and the
/// frame itself, computed once.
fn camera_raycast() -> &'static (GBuffer, Frame) {
    static GV: OnceLock<(GBuffer, Frame)> = OnceLock::new();
    GV.get_or_init(|| {
        let (k, mut f) = frames(13..14, 1);
        let f = f.remove(0);
        let start = Instant::now();
        let gv = Raycaster.raycast(
            fused(),
            &RaycastView::camera(k, f.t_world_camera, depth_range()),
        );
        eprintln!("raycast 320x240 in {:?}", start.elapsed());
        gv.validate().unwrap();
        (gv, f)
    })
}

fn percentile(mut v: Vec<f32>, p: f32) -> f32 {
    v.sort_by(f32::total_cmp);
    v[((v.len() - 1) as f32 * p).round() as usize]
}

/// Gv's depth against the true depth of `truth` on the true surfaces inside the workspace (away
/// from its faces): the absolute errors where Gv has a surface, and how many pixels it could have.
fn depth_errors(gv: &GBuffer, truth: &Frame) -> (Vec<f32>, usize) {
    let (lo, hi) = fused().bounds();
    let (mut errors, mut inside) = (Vec::new(), 0usize);
    for (i, (&dv, &d)) in gv
        .depth
        .as_slice()
        .iter()
        .zip(truth.depth.as_slice())
        .enumerate()
    {
        let (u, v) = (i as u32 % gv.depth.width(), i as u32 / gv.depth.width());
        let p = truth
            .t_world_camera
            .to_affine()
            .transform_point3(gv.projection.unproject(u as f32, v as f32, d));
        if !(d.is_finite() && p.cmpgt(lo + 0.05).all() && p.cmplt(hi - 0.05).all()) {
            continue;
        }
        inside += 1;
        if dv.is_finite() {
            errors.push((dv - d).abs());
        }
    }
    (errors, inside)
}

#[test]
fn raycast_depth_matches_the_true_depth() {
    let (gv, truth) = camera_raycast();
    let (errors, inside) = depth_errors(gv, truth);
    let coverage = errors.len() as f32 / inside as f32;
    let within_5mm = errors.iter().filter(|&&e| e < 0.005).count() as f32 / errors.len() as f32;
    let median = percentile(errors.clone(), 0.5);
    eprintln!(
        "Dv vs truth: {} px, coverage {coverage:.3}, median {:.2} mm, p95 {:.2} mm, within 5 mm {within_5mm:.3}",
        errors.len(),
        median * 1e3,
        percentile(errors.clone(), 0.95) * 1e3
    );
    assert!(coverage > 0.95, "coverage {coverage}");
    assert!(within_5mm >= 0.95, "{within_5mm}");
    assert!(median < 0.002, "median {median}");
    // Weights count the frames that saw a surface.
    let w = gv.weights.as_ref().unwrap();
    let max_w = w.as_slice().iter().cloned().fold(0.0, f32::max);
    assert!((5.0..=10.01).contains(&max_w), "max weight {max_w}");
}

/// Angles (degrees) between the world up and the floor's normals in `normals` (Gv's pixels).
fn floor_angles(gv: &GBuffer, truth: &Frame, normals: &arlight_core::Image<Vec3>) -> Vec<f32> {
    let r = truth.t_world_camera.to_affine().matrix3;
    let mut angles = Vec::new();
    for v in 0..gv.depth.height() {
        for u in 0..gv.depth.width() {
            let Some(p) = gv.world_point(u, v) else {
                continue;
            };
            // The floor, away from the box standing on it and the table legs.
            if p.z.abs() < 0.01 && p.x < 0.3 && p.x.abs() < 0.9 && p.y.abs() < 0.9 {
                let n = r * *normals.get(u, v);
                angles.push(n.dot(Vec3::Z).clamp(-1.0, 1.0).acos().to_degrees());
            }
        }
    }
    angles
}

#[test]
fn floor_normals_point_up() {
    let (gv, truth) = camera_raycast();
    let angles = floor_angles(gv, truth, &gv.normals);
    let (median, p95) = (
        percentile(angles.clone(), 0.5),
        percentile(angles.clone(), 0.95),
    );
    eprintln!(
        "floor normals: {} px, median {median:.2}°, p95 {p95:.2}°",
        angles.len()
    );
    assert!(angles.len() > 2000, "{}", angles.len());
    assert!(median < 2.0 && p95 < 4.0, "median {median}° p95 {p95}°");
}

#[test]
fn top_buffer_sees_the_table_from_above() {
    let volume = fused();
    let (_, truth) = camera_raycast();
    let aux = AuxConfig {
        size: 128,
        ..AuxConfig::default()
    };
    let views = aux_views(volume, &aux, &truth.t_world_camera, None);
    let top = views.iter().find(|v| v.view == "top").unwrap();
    let start = Instant::now();
    let g = Raycaster.raycast(volume, top);
    eprintln!("top raycast 128x128 in {:?}", start.elapsed());
    g.validate().unwrap();
    let t_view_world: Se3 = g.t_world_view.inverse();
    // The surface height seen from above at world (x, y).
    // The surface height and world normal seen from above at world (x, y).
    let seen_at = |x: f64, y: f64| -> (f32, Vec3) {
        let p = t_view_world
            .transform_point(DVec3::new(x, y, 0.0))
            .as_vec3();
        let (uv, _) = g.projection.project(p).unwrap();
        let (u, v) = (uv.x.round() as u32, uv.y.round() as u32);
        let n = g.t_world_view.to_affine().matrix3 * *g.normals.get(u, v);
        let z = g.world_point(u, v).map_or(f32::NAN, |p| p.z);
        eprintln!("top view at ({x}, {y}): z = {z:.4}, normal {n:.3}");
        (z, n)
    };
    // The table top (z = 0.40) in two free corners: flat, facing up.
    for (x, y) in [(0.35, -0.25), (-0.4, 0.25)] {
        let (z, n) = seen_at(x, y);
        assert!(
            (z - 0.40).abs() < 0.005 && n.z > 0.995,
            "({x}, {y}): {z} {n}"
        );
    }
    // The sphere's top (0.80), whose free side above only grazing rays saw: the observed boundary.
    let (z, _) = seen_at(0.18, 0.05);
    assert!((z - 0.80).abs() < 0.015, "sphere top at {z}");
    // Orthographic: one buffer spans the whole workspace footprint.
    assert!(matches!(
        g.projection,
        arlight_core::Projection::Orthographic { .. }
    ));
}

/// The raycast that skips unobserved blocks finds what plain µ stepping finds (it takes the same
/// samples; only where a point on a block face rounds into the other block may one differ), in
/// the camera's perspective view and in the orthographic top view.
#[test]
fn block_skipping_raycast_equals_the_stepping_one() {
    let volume = fused();
    let (_, truth) = camera_raycast();
    let aux = AuxConfig {
        size: 128,
        ..AuxConfig::default()
    };
    let top = aux_views(volume, &aux, &truth.t_world_camera, None)
        .into_iter()
        .find(|v| v.view == "top")
        .unwrap();
    // Frame 13's view, not one V was integrated from, and the orthographic top view.
    let camera = RaycastView::camera(
        intrinsics().downsampled(1),
        truth.t_world_camera,
        depth_range(),
    );
    for view in [camera, top] {
        let fast = Raycaster.raycast(volume, &view);
        let reference = Raycaster.raycast_with(volume, &view, EmptySpace::StepTruncation);
        let agreement = depth_agreement(&fast, &reference);
        eprintln!(
            "{}: {} px with a surface, agreement {agreement:.5}",
            view.view,
            reference.depth.valid_count()
        );
        assert!(reference.depth.valid_count() > reference.depth.as_slice().len() / 20);
        assert!(agreement >= 0.999, "{}: {agreement}", view.view);
    }
}

/// Rays that start at the surface predicted from the previous frame's Gv (frame 12's, moved into
/// frame 13's camera) and frame 13's depth find what rays from the near plane find — but for
/// silhouettes and grazing surfaces, where the march's samples fall elsewhere along the ray —
/// and are as close to the true depth; most rays get a prediction.
#[test]
fn predicted_starts_find_the_surface_the_near_plane_finds() {
    let volume = fused();
    let (gv, truth) = camera_raycast();
    let (k, previous_frame) = frames(12..13, 1);
    let previous = Raycaster.raycast(
        volume,
        &RaycastView::camera(k, previous_frame[0].t_world_camera, depth_range()),
    );
    let starts = RayStarts::predict(
        k,
        &truth.t_world_camera,
        &previous,
        &truth.depth,
        volume.truncation(),
    )
    .unwrap();
    let view = RaycastView::camera(k, truth.t_world_camera, depth_range());
    let from_prediction = Raycaster.raycast_from(volume, &view, &starts);
    let agreement = depth_agreement(&from_prediction, gv);
    eprintln!(
        "predicted rays {:.3}, agreement {agreement:.5}",
        starts.predicted_fraction()
    );
    assert!(starts.predicted_fraction() > 0.5);
    assert!(agreement >= 0.997, "{agreement}");
    let within_5mm = |gv: &GBuffer| {
        let (errors, inside) = depth_errors(gv, truth);
        errors.iter().filter(|&&e| e < 0.005).count() as f32 / inside as f32
    };
    let (predicted, plain) = (within_5mm(&from_prediction), within_5mm(gv));
    eprintln!("within 5 mm of the truth: {predicted:.4} predicted, {plain:.4} from the near plane");
    assert!(predicted >= plain - 0.001, "{predicted} against {plain}");
}
