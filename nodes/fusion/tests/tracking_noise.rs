//! Tracking on the built-in synthetic desk orbit (the scene Mitsuba's reference was made of),
//! noiseless and with the Kinect-like depth noise of arlight-synth (axial σ growing with z²,
//! lateral edge jitter, projector shadows, dropouts at grazing angles): the trajectory's ATE RMSE
//! in the TUM convention (positions rigidly aligned, as evo_ape `-a` and evaluate_ate.py) must stay
//! within the floors, 2 cm noiseless and 4 cm with noise.
use arlight_core::pose::StampedPose;
use arlight_core::{DepthImage, Intrinsics, Se3};
use arlight_fusion::config::{AuxConfig, FusionConfig, VolumeConfig};
use arlight_fusion::pyramid::half_size;
use arlight_fusion::{Fusion, FusionInput};
use arlight_synth::{DepthNoise, RenderSettings, Renderer, Scene};

/// The default sequence length of the demo.
const FRAMES: usize = 30;

/// 320×240 tracking input (one pyramid halving of VGA) and a 1.2 m workspace at 128³: the
/// test's time budget, coarser than the node's defaults, so the floors hold with margin at full size.
const LEVEL: u32 = 1;

fn config() -> FusionConfig {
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

/// Depth of the orbit's frames with `noise` (one sample per pixel: only depth is used) and the
/// true trajectory.
fn orbit(noise: DepthNoise) -> (Intrinsics, Vec<(DepthImage, StampedPose)>) {
    let settings = RenderSettings {
        spp: 1,
        max_depth: 2,
        noise,
        ..RenderSettings::default()
    };
    let k = settings.intrinsics;
    let r = Renderer::new(Scene::load("desk").unwrap(), "front_left", FRAMES, settings).unwrap();
    let frames = (0..FRAMES)
        .map(|i| {
            let f = r.render_frame(i);
            let mut depth = f.depth;
            for _ in 0..LEVEL {
                depth = half_size(&depth, 0.05);
            }
            let truth = StampedPose {
                stamp: f.stamp,
                t_world_camera: f.t_world_camera,
            };
            (depth, truth)
        })
        .collect();
    (k.downsampled(LEVEL), frames)
}

/// ATE RMSE (metres) of fusion's trajectory over `frames`, bootstrapped at the true first pose.
fn tracked_ate(k: Intrinsics, frames: &[(DepthImage, StampedPose)]) -> f64 {
    let mut fusion = Fusion::new(config()).unwrap();
    let first: Se3 = frames[0].1.t_world_camera;
    let estimate: Vec<StampedPose> = frames
        .iter()
        .map(|(depth, truth)| {
            let out = fusion
                .fuse(FusionInput {
                    depth: depth.clone(),
                    intrinsics: k,
                    first_pose: Some(first),
                    light_direction: None,
                })
                .unwrap();
            assert!(
                out.status.integrates(),
                "frame {}: {:?}",
                truth.stamp,
                out.status
            );
            StampedPose {
                stamp: truth.stamp,
                t_world_camera: out.t_world_camera,
            }
        })
        .collect();
    let reference: Vec<StampedPose> = frames.iter().map(|f| f.1).collect();
    arlight_eval::metrics::ate(&estimate, &reference, 0.01)
        .unwrap()
        .stats
        .rmse
}

#[test]
fn desk_orbit_ate_noiseless_and_with_kinect_noise() {
    for (noise, floor) in [(DepthNoise::None, 0.02), (DepthNoise::Kinect, 0.04)] {
        let (k, frames) = orbit(noise);
        let ate = tracked_ate(k, &frames);
        eprintln!(
            "synthetic desk orbit, {FRAMES} frames at {}x{}, noise {noise:?}: ATE RMSE {:.2} mm",
            k.width,
            k.height,
            ate * 1e3
        );
        assert!(ate <= floor, "{noise:?}: ATE RMSE {ate} m > {floor} m");
    }
}
