//! The synthetic orbits of arlight-synth's built-in scenes for the tracking tests: depth and colour
//! at 320×240 (one pyramid halving of VGA) with the true trajectory, and fusion's ATE over them in
//! the TUM convention (positions rigidly aligned, as evo_ape `-a` and evaluate_ate.py).
use arlight_core::pose::StampedPose;
use arlight_core::{ColorImage, DepthImage, Image, Intrinsics, Se3};
use arlight_fusion::config::{AuxConfig, FusionConfig, VolumeConfig};
use arlight_fusion::pyramid::half_size;
use arlight_fusion::{Fusion, FusionInput, TrackingStatus};
use arlight_synth::{DepthNoise, RenderSettings, Renderer, Scene};

/// The demo's sequence length.
pub const FRAMES: usize = 30;
/// Pyramid halvings of the VGA render.
const LEVEL: u32 = 1;

/// A 1.2 m workspace around the scenes at 128³: the test's time budget, coarser than the node's
/// defaults, so the floors hold with margin at full size.
pub fn config() -> FusionConfig {
    FusionConfig {
        volume: VolumeConfig {
            resolution: 128,
            size_m: 1.2,
            centre: [0.0, 0.0, 0.5],
            ..VolumeConfig::default()
        },
        aux: AuxConfig {
            enabled: false,
            ..AuxConfig::default()
        },
        ..FusionConfig::default()
    }
}

pub struct Frame {
    pub depth: DepthImage,
    pub color: ColorImage,
    pub truth: StampedPose,
}

/// `scene`'s orbit under the front_left lamp with depth `noise`, rendered at `spp` samples per
/// pixel (colour matters only to the photometric term) and halved to 320×240.
pub fn orbit(scene: &str, noise: DepthNoise, spp: u32) -> (Intrinsics, Vec<Frame>) {
    let settings = RenderSettings {
        spp,
        max_depth: 2,
        noise,
        ..RenderSettings::default()
    };
    let k = settings.intrinsics;
    let r = Renderer::new(Scene::load(scene).unwrap(), "front_left", FRAMES, settings).unwrap();
    let frames = (0..FRAMES)
        .map(|i| {
            let f = r.render_frame(i);
            let (mut depth, mut color) = (f.depth, f.color);
            for _ in 0..LEVEL {
                depth = half_size(&depth, 0.05);
                color = half_color(&color);
            }
            Frame {
                depth,
                color,
                truth: StampedPose {
                    stamp: f.stamp,
                    t_world_camera: f.t_world_camera,
                },
            }
        })
        .collect();
    (k.downsampled(LEVEL), frames)
}

/// The 2×2 box average, matching `half_size`'s pixel centres.
fn half_color(c: &ColorImage) -> ColorImage {
    Image::from_fn(c.width() / 2, c.height() / 2, |u, v| {
        let mut sum = [0u32; 3];
        for (du, dv) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let p = c.get(2 * u + du, 2 * v + dv);
            for (s, &x) in sum.iter_mut().zip(p) {
                *s += x as u32;
            }
        }
        sum.map(|s| ((s + 2) / 4) as u8)
    })
}

/// Fusion over `frames` from the true first pose, with or without colour: the ATE RMSE (metres)
/// and each frame's status.
pub fn tracked(k: Intrinsics, frames: &[Frame], color: bool) -> (f64, Vec<TrackingStatus>) {
    let mut fusion = Fusion::new(config()).unwrap();
    let first: Se3 = frames[0].truth.t_world_camera;
    let mut statuses = Vec::new();
    let estimate: Vec<StampedPose> = frames
        .iter()
        .map(|f| {
            let out = fusion
                .fuse(FusionInput {
                    depth: f.depth.clone(),
                    intrinsics: k,
                    first_pose: Some(first),
                    light_direction: None,
                    color: color.then(|| f.color.clone()),
                })
                .unwrap();
            statuses.push(out.status);
            StampedPose {
                stamp: f.truth.stamp,
                t_world_camera: out.t_world_camera,
            }
        })
        .collect();
    let reference: Vec<StampedPose> = frames.iter().map(|f| f.truth).collect();
    let ate = arlight_eval::metrics::ate(&estimate, &reference, 0.01)
        .unwrap()
        .stats
        .rmse;
    (ate, statuses)
}
