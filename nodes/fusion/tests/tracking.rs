//! Tracking through the public stage: the Mitsuba desk orbit from its true first pose (ATE and
//! rotation error), a single wall (degenerate: the free directions follow the motion prior), and a 50 cm jump (loss, then relocalisation).
mod common;

use arlight_core::{DepthImage, Image, Intrinsics, Se3};
use arlight_fusion::config::{AuxConfig, FusionConfig, VolumeConfig};
use arlight_fusion::{Fusion, FusionInput, RaycastView, Raycaster, TrackingStatus};
use common::*;
use glam::DVec3;
use std::time::Instant;

/// A 1.2 m workspace around the desk at 128³ (9.4 mm voxels): the debug-mode test's budget.
fn desk_only() -> VolumeConfig {
    VolumeConfig {
        resolution: 128,
        size_m: 1.2,
        centre: [0.0, 0.0, 0.5],
        ..VolumeConfig::default()
    }
}

fn config(volume: VolumeConfig) -> FusionConfig {
    FusionConfig {
        volume,
        aux: AuxConfig {
            enabled: false,
            ..AuxConfig::default()
        },
        ..FusionConfig::default()
    }
}

fn input(depth: DepthImage, k: Intrinsics, first_pose: Option<Se3>) -> FusionInput {
    FusionInput {
        depth,
        intrinsics: k,
        first_pose,
        light_direction: None,
        color: None,
    }
}

/// Every 2nd frame of the orbit: twice the motion between tracked frames that the sequence has
/// (a harder alignment per frame), at half the debug-mode test time.
const ORBIT_STEP: usize = 2;

#[test]
fn tracks_the_desk_orbit_from_its_true_first_pose() {
    let (k, frames) = frames(0..FRAMES, 1);
    let frames: Vec<Frame> = frames.into_iter().step_by(ORBIT_STEP).collect();
    let mut fusion = Fusion::new(config(desk_only())).unwrap();
    let start = Instant::now();
    let (mut sq, mut worst_rot, mut worst_cond) = (0.0, 0.0f64, 0.0f64);
    for (i, f) in frames.iter().enumerate() {
        let out = fusion
            .fuse(input(f.depth.clone(), k, Some(frames[0].t_world_camera)))
            .unwrap();
        let expected = if i == 0 {
            TrackingStatus::Bootstrapped
        } else {
            TrackingStatus::Tracking
        };
        let frame = i * ORBIT_STEP;
        assert_eq!(out.status, expected, "frame {frame}: {:?}", out.icp);
        let err = out
            .t_world_camera
            .translation
            .distance(f.t_world_camera.translation);
        let rot = out
            .t_world_camera
            .rotation_angle_to(&f.t_world_camera)
            .to_degrees();
        sq += err * err;
        worst_rot = worst_rot.max(rot);
        if let Some(icp) = out.icp {
            worst_cond = worst_cond.max(icp.condition);
            eprintln!(
                "frame {frame}: err {:.2} mm, rot {rot:.3}°, rmse {:.2} mm, inliers {:.2}, cond {:.0}",
                err * 1e3,
                icp.rmse * 1e3,
                icp.inlier_ratio,
                icp.condition
            );
        }
    }
    let ate = (sq / frames.len() as f64).sqrt();
    eprintln!(
        "{} frames 320x240 in {:?}: ATE RMSE {:.2} mm, worst rotation {worst_rot:.3}°, worst condition {worst_cond:.0}",
        frames.len(),
        start.elapsed(),
        ate * 1e3
    );
    assert!(ate < 0.01, "ATE RMSE {ate} m");
    assert!(worst_rot < 1.0, "rotation error {worst_rot}°");
}

/// A camera at the origin looking at a wall 1 m ahead that fills the view.
fn wall(depth: f32) -> (Intrinsics, DepthImage) {
    let k = Intrinsics::kinect_vga().downsampled(2);
    (k, Image::filled(k.width, k.height, depth))
}

#[test]
fn a_single_wall_is_degenerate_not_a_wild_pose() {
    let volume = VolumeConfig {
        resolution: 64,
        centre: [0.0, 0.0, 1.0],
        ..VolumeConfig::default()
    };
    let mut fusion = Fusion::new(config(volume)).unwrap();
    let (k, d) = wall(1.0);
    let out = fusion.fuse(input(d, k, Some(Se3::IDENTITY))).unwrap();
    assert_eq!(out.status, TrackingStatus::Bootstrapped);
    // The camera stepped 2 cm back: only z (and the tilts) are observable, x, y and the roll
    // are not. ICP finds the step back; the free directions follow the motion prior, which has
    // no sideways motion or roll: no wild pose, and the frame is integrated at it.
    for _ in 0..3 {
        let (k, d) = wall(1.02);
        let out = fusion.fuse(input(d, k, None)).unwrap();
        let icp = out.icp.unwrap();
        eprintln!(
            "wall: {:?}, condition {:e}, {} directions from the prior, pose {:?}",
            out.status, icp.condition, icp.degenerate_directions, out.t_world_camera
        );
        assert_eq!(out.status, TrackingStatus::Degenerate);
        assert!(out.status.integrates());
        assert!(icp.condition > 1e5);
        assert_eq!(icp.degenerate_directions, 3);
        let t = out.t_world_camera;
        assert!(
            t.translation.distance(DVec3::new(0.0, 0.0, -0.02)) < 1e-3,
            "{t:?}"
        );
        assert!(
            t.rotation_angle_to(&Se3::IDENTITY).to_degrees() < 0.05,
            "{t:?}"
        );
        // Gv is served at the tracked pose.
        assert!(out.gv.depth.valid_count() > (k.pixel_count() * 9) / 10);
    }
}

#[test]
fn a_half_metre_jump_is_detected_and_relocalised() {
    let (k, frames) = frames(0..12, 2);
    let mut fusion = Fusion::new(config(desk_only())).unwrap();
    let mut last_good = Se3::IDENTITY;
    for f in &frames[..11] {
        let out = fusion
            .fuse(input(f.depth.clone(), k, Some(frames[0].t_world_camera)))
            .unwrap();
        assert!(out.status.integrates(), "{:?}", out.status);
        last_good = out.t_world_camera;
    }
    // A frame seen 50 cm to the side of frame 11's pose (V's own raycast there).
    let next = &frames[11];
    let jumped = Se3::new(
        next.t_world_camera.rotation,
        next.t_world_camera.translation + DVec3::new(0.5, 0.0, 0.0),
    );
    let view = RaycastView::camera(k, jumped, depth_range());
    let jump_depth = Raycaster.raycast(fusion.volume(), &view).depth;
    let observed_before = fusion.volume().observed_voxels();
    let out = fusion.fuse(input(jump_depth, k, None)).unwrap();
    eprintln!("jump: {:?} {:?}", out.status, out.icp);
    assert_eq!(out.status, TrackingStatus::Lost);
    assert_eq!(
        out.t_world_camera, last_good,
        "a lost frame keeps the last good pose"
    );
    assert_eq!(
        fusion.volume().observed_voxels(),
        observed_before,
        "a lost frame is not integrated"
    );
    // The camera is back where it was: relocalised from the last good pose.
    let out = fusion.fuse(input(next.depth.clone(), k, None)).unwrap();
    let err = out
        .t_world_camera
        .translation
        .distance(next.t_world_camera.translation);
    eprintln!(
        "after the jump: {:?}, error {:.2} mm",
        out.status,
        err * 1e3
    );
    assert_eq!(out.status, TrackingStatus::Relocalised);
    // 160×120 frames: relocalisation lands within the orbit test's 160×120 accuracy.
    assert!(err < 0.015, "{err}");
}
