//! Test fixtures: the Mitsuba reference sequence as Gr frames (true depth, central-difference
//! normals, true poses, downsampled for debug-build speed) and small analytic scenes.
#![allow(dead_code)] // each test binary uses part of the fixtures

use arlight_core::ground_truth::LightsFile;
use arlight_core::pose::read_tum_trajectory;
use arlight_core::{GBuffer, Image, Intrinsics, PixelSource, Projection, Se3, Stamp};
use arlight_illumination::selection::srgb_to_linear;
use arlight_illumination::{IlluminationConfig, IlluminationInput, LightEstimator};
use glam::Vec3;
use std::path::{Path, PathBuf};

pub fn mitsuba_dir() -> PathBuf {
    arlight_core::test_data::mitsuba_sequence()
}

pub mod graph;

/// One frame of the reference: Gr (pose in `t_world_view`), its stamp, the true light direction.
pub struct Frame {
    pub gr: GBuffer,
    pub stamp: Stamp,
    pub light_world: Vec3,
}

/// One RGB-D frame as a sensor gives it: depth (metres, NaN = none), color, the true pose and
/// light direction.
#[derive(Clone)]
pub struct RawFrame {
    pub intrinsics: Intrinsics,
    pub depth: Image<f32>,
    pub color: Image<[u8; 3]>,
    pub t_world_camera: Se3,
    pub stamp: Stamp,
    pub light_world: Vec3,
}

impl RawFrame {
    /// Gr from this frame's depth taken as true (see [`gbuffer`]).
    pub fn perfect(&self) -> Frame {
        Frame {
            gr: gbuffer(
                self.intrinsics,
                self.t_world_camera,
                self.depth.clone(),
                self.color.clone(),
            ),
            stamp: self.stamp,
            light_world: self.light_world,
        }
    }
}

/// The 30 Mitsuba frames as Gr from true depth, each downsampled by 2^`level`.
pub fn mitsuba_frames(level: u32) -> Vec<Frame> {
    tum_frames(&mitsuba_dir(), "depth", level)
        .iter()
        .map(RawFrame::perfect)
        .collect()
}

/// The frames of a TUM-layout dataset with lights.json (depth from the `depth_dir` column
/// folder, e.g. `depth` or `depth_gt`), each downsampled by 2^`level` (block means: linear
/// color, depth where the whole block has one).
pub fn tum_frames(dir: &Path, depth_dir: &str, level: u32) -> Vec<RawFrame> {
    let lights = LightsFile::load(&dir.join("lights.json")).expect("lights.json");
    let poses = read_tum_trajectory(&dir.join("groundtruth.txt")).expect("groundtruth.txt");
    let assoc = std::fs::read_to_string(dir.join("associations.txt")).expect("associations.txt");
    let k = Intrinsics::kinect_vga().downsampled(level);
    assoc
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            let stamp = Stamp::parse_seconds(f[0]).expect("stamp");
            let rgb = image::open(dir.join(f[1])).expect("rgb png").to_rgb8();
            let depth_file = f[3].replacen("depth", depth_dir, 1);
            let depth = image::open(dir.join(depth_file))
                .expect("depth png")
                .to_luma16();
            let pose = poses
                .iter()
                .find(|p| p.stamp == stamp)
                .expect("pose for stamp")
                .t_world_camera;
            let truth = lights.frame_at(stamp).expect("light for stamp");
            let s = 1u32 << level;
            let depth = Image::from_fn(k.width, k.height, |u, v| {
                let mut sum = 0.0;
                for dv in 0..s {
                    for du in 0..s {
                        let d = depth.get_pixel(u * s + du, v * s + dv)[0];
                        if d == 0 {
                            return f32::NAN;
                        }
                        sum += d as f32 / 5000.0;
                    }
                }
                sum / (s * s) as f32
            });
            let color = Image::from_fn(k.width, k.height, |u, v| {
                let mut sum = [0f32; 3];
                for dv in 0..s {
                    for du in 0..s {
                        let p = rgb.get_pixel(u * s + du, v * s + dv).0;
                        for c in 0..3 {
                            sum[c] += srgb_to_linear(p[c]);
                        }
                    }
                }
                sum.map(|x| linear_to_srgb(x / (s * s) as f32))
            });
            let [x, y, z] = truth.dominant_light_dir_world;
            RawFrame {
                intrinsics: k,
                depth,
                color,
                t_world_camera: pose,
                stamp,
                light_world: Vec3::new(x as f32, y as f32, z as f32),
            }
        })
        .collect()
}

pub fn linear_to_srgb(x: f32) -> u8 {
    let c = if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Gr from a true depth image: central-difference normals (camera frame, facing the camera),
/// every pixel with a depth Static.
pub fn gbuffer(k: Intrinsics, pose: Se3, depth: Image<f32>, color: Image<[u8; 3]>) -> GBuffer {
    let point = |u: i64, v: i64| {
        depth
            .get_checked(u, v)
            .filter(|z| z.is_finite())
            .map(|&z| k.unproject(u as f32, v as f32, z))
    };
    let normals = Image::from_fn(k.width, k.height, |u, v| {
        let (u, v) = (u as i64, v as i64);
        match (
            point(u - 1, v),
            point(u + 1, v),
            point(u, v - 1),
            point(u, v + 1),
        ) {
            (Some(l), Some(r), Some(t), Some(b)) => {
                (b - t).cross(r - l).try_normalize().unwrap_or(Vec3::NAN)
            }
            _ => Vec3::NAN,
        }
    });
    let source = depth.map(|z| {
        if z.is_finite() {
            PixelSource::Static
        } else {
            PixelSource::Invalid
        }
    });
    GBuffer {
        view: "camera".into(),
        projection: Projection::Perspective(k),
        t_world_view: pose,
        depth,
        normals,
        weights: None,
        color: Some(color),
        source: Some(source),
    }
}

/// An infinite plane through `point` with unit `normal` (world frame), facing the viewer.
#[derive(Debug, Clone, Copy)]
pub struct Plane {
    pub point: Vec3,
    pub normal: Vec3,
}

/// Depth of the first of `planes` along each pixel ray of a view (the inside of a convex room:
/// the nearest hit in front). Gray color, Static mask.
pub fn raycast(planes: &[Plane], projection: Projection, pose: Se3) -> GBuffer {
    let (w, h) = projection.size();
    let world = pose.to_affine();
    let depth = Image::from_fn(w, h, |u, v| {
        let (u, v) = (u as f32, v as f32);
        let origin = world.transform_point3(projection.unproject(u, v, 0.0));
        let ahead = world.transform_point3(projection.unproject(u, v, 1.0)) - origin;
        planes
            .iter()
            .filter_map(|p| {
                let denom = ahead.dot(p.normal);
                let t = (p.point - origin).dot(p.normal) / denom;
                (denom.abs() > 1e-9 && t > 0.0).then_some(t)
            })
            .min_by(f32::total_cmp)
            .unwrap_or(f32::NAN)
    });
    let k = match projection {
        Projection::Perspective(k) => k,
        Projection::Orthographic { .. } => {
            // Orthographic buffers only need depth and normals (occlusion tests).
            let normals = Image::filled(w, h, Vec3::NAN);
            return GBuffer {
                view: "aux".into(),
                projection,
                t_world_view: pose,
                depth,
                normals,
                weights: None,
                color: None,
                source: None,
            };
        }
    };
    gbuffer(k, pose, depth, Image::filled(w, h, [128; 3]))
}

/// Angle in degrees between two directions.
pub fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.normalize()
        .dot(b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// The `q`-quantile (0..1) of `v`.
pub fn quantile(v: &[f32], q: f32) -> f32 {
    let mut s = v.to_vec();
    s.sort_by(f32::total_cmp);
    s[((s.len() - 1) as f32 * q).round() as usize]
}

/// Dominant-direction errors (degrees) of the stage with `config`, run over `frames` in order
/// (temporal filter included), as the node runs it.
pub fn stage_errors(frames: &[Frame], config: IlluminationConfig) -> Vec<f32> {
    let mut stage = LightEstimator::new(config).expect("config");
    frames
        .iter()
        .map(|f| {
            let input = IlluminationInput {
                gr: f.gr.clone().into(),
                aux: Default::default(),
                t_world_camera: f.gr.t_world_view,
                stamp: f.stamp,
            };
            let e = stage.estimate(input).expect("estimate");
            angle_deg(e.dominant_direction_world, f.light_world)
        })
        .collect()
}
