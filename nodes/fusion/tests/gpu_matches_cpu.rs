//! `backend: wgpu` against `backend: cpu` through the stage, [`Fusion`]: tracking 8 frames of the
//! Mitsuba desk orbit (every 2nd, 320×240, 128³), whose integration runs as the WGSL twin, gives
//! the same poses and the same Gv. The stage-level tolerance: poses within 0.1 mm, Gv depth
//! agreeing (within 1 mm) on 99.9 % of the pixels; measured on lavapipe: identical (0 m, 100 %),
//! as the voxel-level test in src/gpu_tests.rs finds V identical.
mod common;

use arlight_core::Se3;
use arlight_fusion::config::{AuxConfig, Backend, FusionConfig, VolumeConfig};
use arlight_fusion::{Fusion, FusionInput};
use common::*;

fn run(backend: Backend) -> Vec<(Se3, arlight_core::GBuffer)> {
    let (k, frames) = frames(0..16, 1);
    let config = FusionConfig {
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
        backend,
        ..FusionConfig::default()
    };
    let mut fusion = Fusion::new(config).unwrap_or_else(|e| panic!("backend {backend}: {e}"));
    let first = frames[0].t_world_camera;
    frames
        .iter()
        .step_by(2)
        .map(|f| {
            let out = fusion
                .fuse(FusionInput {
                    depth: f.depth.clone(),
                    intrinsics: k,
                    first_pose: Some(first),
                    light_direction: None,
                    color: None,
                })
                .expect("a tracked frame");
            (out.t_world_camera, out.gv)
        })
        .collect()
}

#[test]
fn tracking_with_the_wgsl_integration_matches_the_cpu() {
    let (cpu, gpu) = (run(Backend::Cpu), run(Backend::Wgpu));
    for (i, ((pc, gc), (pg, gg))) in cpu.iter().zip(&gpu).enumerate() {
        let dt = (pc.translation - pg.translation).length();
        let agreement = depth_agreement(gc, gg);
        eprintln!(
            "frame {i}: pose differs by {dt:.2e} m, Gv agrees on {:.4} %",
            agreement * 100.0
        );
        assert!(dt < 1e-4, "frame {i}: poses differ by {dt} m");
        assert!(agreement > 0.999, "frame {i}: Gv agrees on {agreement}");
    }
}

#[test]
fn a_volume_beyond_one_storage_binding_is_refused_naming_the_fix() {
    let config = FusionConfig {
        volume: VolumeConfig {
            resolution: 512,
            ..VolumeConfig::default()
        },
        backend: Backend::Wgpu,
        ..FusionConfig::default()
    };
    // 512³ × f32 = 512 MiB per plane; lavapipe binds 128 MiB (a GPU binding that much passes).
    let Err(err) = Fusion::new(config) else {
        return;
    };
    let err = err.to_string();
    assert!(err.starts_with("fusion.backend = wgpu: buffer `V"), "{err}");
    assert!(err.contains("`backend: cpu`"), "{err}");
}
