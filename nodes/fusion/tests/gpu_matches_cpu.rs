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
            (out.t_world_camera, std::sync::Arc::unwrap_or_clone(out.gv))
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

/// The refusal on the adapter at hand, whatever it binds: the smallest resolution whose V plane
/// (resolution³ × f32) exceeds the adapter's storage binding is refused before anything is
/// allocated, naming the buffer, the sizes and both fixes. Lavapipe binds 128 MiB (328³
/// refused, 320³ fits); a GPU binding 4 GiB − 1 refuses 1024³. Vulkan's maxStorageBufferRange
/// is a uint32_t and the config allows 1024³ = 2³² bytes per plane, so on every Vulkan adapter
/// some valid volume is refused. The largest that fits is accepted and matches the CPU (voxel by
/// voxel, `src/gpu_tests.rs`).
#[test]
fn a_volume_beyond_one_storage_binding_is_refused_naming_the_fix() {
    let gpu = arlight_gpu::GpuContext::shared().expect("a Vulkan adapter (tools/env.sh)");
    let max = gpu.limits.max_storage_buffer_binding_size;
    let resolution = largest_bound_resolution(max) + arlight_fusion::config::BLOCK;
    eprintln!(
        "adapter `{}` binds {max} bytes: {resolution}³ is refused",
        gpu.info.name
    );
    assert!(
        resolution <= 1024,
        "adapter `{}` binds {max} bytes, more than the largest V plane (1024³ × 4 bytes)",
        gpu.info.name
    );
    let config = FusionConfig {
        volume: VolumeConfig {
            resolution,
            ..VolumeConfig::default()
        },
        backend: Backend::Wgpu,
        ..FusionConfig::default()
    };
    let err = Fusion::new(config)
        .expect_err("a plane beyond the binding")
        .to_string();
    let bytes = u64::from(resolution).pow(3) * 4;
    assert!(
        err.starts_with("fusion.backend = wgpu: buffer `V (fusion.volume.resolution³ × f32)`"),
        "{err}"
    );
    assert!(err.contains(&format!("needs {bytes} bytes")), "{err}");
    assert!(err.contains(&format!("binds at most {max} bytes")), "{err}");
    assert!(err.contains("`backend: cpu`"), "{err}");
}
