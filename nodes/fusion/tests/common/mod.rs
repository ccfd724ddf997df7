//! The Mitsuba reference sequence `desk_front_left` (30 noiseless 640×480 frames in TUM layout,
//! ground-truth T_world_camera) for the fusion tests and benchmark, read with the `image` crate —
//! deliberately not through arlight-sensor, so this crate's tests depend on the data alone.
#![allow(dead_code)] // each test binary uses a different part

use arlight_core::pose::read_tum_trajectory;
use arlight_core::{DepthImage, GBuffer, Intrinsics, Se3};
use arlight_fusion::config::{DepthRange, VolumeConfig};
use arlight_fusion::pyramid::half_size;
use std::path::{Path, PathBuf};

/// TUM depth PNGs hold 1/5000 m.
const TUM_DEPTH_SCALE: f32 = 5000.0;
/// The sequence's length.
pub const FRAMES: usize = 30;

pub fn sequence_dir() -> PathBuf {
    arlight_core::test_data::mitsuba_sequence()
}

/// The sequence's camera (calibration.yaml: Kinect VGA).
pub fn intrinsics() -> Intrinsics {
    Intrinsics::kinect_vga()
}

/// One frame: its depth and ground-truth pose.
#[derive(Debug, Clone)]
pub struct Frame {
    pub depth: DepthImage,
    pub t_world_camera: Se3,
}

/// Reads a 16-bit TUM depth PNG into metres (0 → NaN).
pub fn read_depth(path: &Path) -> DepthImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_luma16();
    let (w, h) = img.dimensions();
    DepthImage::from_u16(w, h, img.as_raw(), TUM_DEPTH_SCALE).expect("PNG size matches its data")
}

/// The sequence's frames `range` at pyramid level `level` (0 = 640×480, 1 = 320×240 …), each
/// halving by [`half_size`] so the camera is `intrinsics().downsampled(level)`.
pub fn frames(range: std::ops::Range<usize>, level: u32) -> (Intrinsics, Vec<Frame>) {
    let dir = sequence_dir();
    let poses = read_tum_trajectory(&dir.join("groundtruth.txt")).expect("ground truth");
    let frames = range
        .map(|i| {
            let stamp = poses[i].stamp;
            let mut depth = read_depth(&dir.join(format!("depth/{stamp:.6}.png")));
            for _ in 0..level {
                depth = half_size(&depth, 0.05);
            }
            Frame {
                depth,
                t_world_camera: poses[i].t_world_camera,
            }
        })
        .collect();
    (intrinsics().downsampled(level), frames)
}

/// A volume over the desk scene: the default 2 m workspace (floor at z = 0 inside) at `resolution`.
pub fn desk_volume(resolution: u32) -> VolumeConfig {
    VolumeConfig {
        resolution,
        ..VolumeConfig::default()
    }
}

pub fn depth_range() -> DepthRange {
    DepthRange::default()
}

/// The fraction of pixels where `a` and `b` agree: both without a surface, or both with one
/// within 1 mm in depth.
pub fn depth_agreement(a: &GBuffer, b: &GBuffer) -> f32 {
    let agree = a
        .depth
        .as_slice()
        .iter()
        .zip(b.depth.as_slice())
        .filter(|(&x, &y)| (x.is_nan() && y.is_nan()) || (x - y).abs() <= 1e-3)
        .count();
    agree as f32 / a.depth.as_slice().len() as f32
}

/// The largest resolution V may have (a multiple of the 8³ block, `VolumeConfig::validate`)
/// whose planes (resolution³ × f32 each) fit one storage binding of `max_binding` bytes: what
/// `backend: wgpu` accepts on an adapter with that limit; one block more is refused.
pub fn largest_bound_resolution(max_binding: u64) -> u32 {
    let block = arlight_fusion::config::BLOCK;
    let mut r = 0;
    while u64::from(r + block).pow(3) * 4 <= max_binding {
        r += block;
    }
    r
}
