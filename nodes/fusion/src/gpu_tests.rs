//! The WGSL integration against the CPU's on the Mitsuba desk (ground-truth poses), and the
//! param struct against its WGSL struct.
#[path = "../tests/common/mod.rs"]
mod common;

use super::*;
use crate::config::VolumeConfig;
use crate::ProjectiveIntegrator;
use arlight_gpu::check_wgsl_layout;
use std::time::{Duration, Instant};

#[test]
fn param_struct_matches_its_wgsl_struct() {
    let check = check_wgsl_layout!(
        &integrate_wgsl(),
        IntegrateParams {
            camera_from_world,
            world_from_camera,
            origin,
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            depth_min,
            depth_max,
            resolution,
            voxel_size,
            truncation,
            max_weight,
            frame_weight,
            listed,
            _pad0,
            _pad1,
        }
    );
    assert_eq!(check, Ok(()));
}

/// Integrates frames 0, 10 and 20 (320×240) into a `resolution`³ volume on both backends and
/// compares every voxel. Tolerance (see the module docs of `gpu`): the same blocks, weights that
/// differ on at most 0.1 % of the observed voxels, and F (in units of µ) within 1e-4 on 99.9 %
/// of the voxels both observed. Measured on lavapipe: no voxel differs at all. Prints the time
/// per frame of each backend (whole integrate call; the GPU's includes uploading and reading
/// back F and W).
fn backends_agree(resolution: u32) {
    let (k, frames) = common::frames(0..21, 1);
    let frames: Vec<_> = frames.into_iter().step_by(10).collect();
    let config = VolumeConfig {
        resolution,
        ..VolumeConfig::default()
    };
    let (mut cpu, mut gpu) = (
        TsdfVolume::new(&config).unwrap(),
        TsdfVolume::new(&config).unwrap(),
    );
    let range = common::depth_range();
    let integrator = ProjectiveIntegrator::new(range);
    let mut twin = GpuIntegrator::new(range).expect("a Vulkan adapter (tools/env.sh)");
    twin.check_volume(resolution).expect("V fits a binding");
    let (mut cpu_time, mut gpu_time) = (Duration::ZERO, Duration::ZERO);
    for f in &frames {
        let start = Instant::now();
        let a = integrator.integrate(&mut cpu, &f.depth, &k, &f.t_world_camera);
        cpu_time += start.elapsed();
        let start = Instant::now();
        let b = twin
            .integrate(&mut gpu, &f.depth, &k, &f.t_world_camera)
            .unwrap();
        gpu_time += start.elapsed();
        assert_eq!(a.blocks, b.blocks, "marked blocks");
        let dv = a.voxels.abs_diff(b.voxels);
        assert!(dv * 1000 <= a.voxels, "updated voxels {a:?} vs {b:?}");
    }
    let (ct, cw, co) = cpu.planes_mut();
    let (gt, gw, go) = gpu.planes_mut();
    assert_eq!(co, go, "observed blocks");
    let observed = cw.iter().filter(|&&w| w > 0.0).count();
    assert!(observed > 10_000, "a real surface ({observed} voxels)");
    let weight_differs = cw.iter().zip(gw.iter()).filter(|(a, b)| a != b).count();
    let (mut far, mut max) = (0usize, 0f32);
    for i in 0..ct.len() {
        if cw[i] > 0.0 && gw[i] > 0.0 {
            let d = (ct[i] - gt[i]).abs();
            max = max.max(d);
            far += usize::from(d > 1e-4);
        }
    }
    let n = frames.len() as u32;
    eprintln!(
        "{resolution}³: cpu {:?}, wgpu {:?} per frame",
        cpu_time / n,
        gpu_time / n
    );
    eprintln!(
        "{resolution}³: {observed} voxels observed; weight differs on {weight_differs} \
         ({:.5} %), F beyond 1e-4 on {far} ({:.5} %), max |ΔF| {max:.2e}",
        100.0 * weight_differs as f64 / observed as f64,
        100.0 * far as f64 / observed as f64,
    );
    assert!(
        weight_differs * 1000 <= observed,
        "weights differ on {weight_differs}"
    );
    assert!(far * 1000 <= observed, "F differs beyond 1e-4 on {far}");
}

#[test]
fn integration_matches_the_cpu_at_128() {
    backends_agree(128);
}

/// The largest volume the adapter binds, up to 512³ (F and W of both volumes take 2 GiB of host
/// memory there): lavapipe binds 128 MiB, so 320³; a GPU, 512³.
#[test]
fn integration_matches_the_cpu_at_the_largest_volume_the_adapter_binds() {
    let gpu = GpuContext::shared().expect("a Vulkan adapter (tools/env.sh)");
    let max = gpu.limits.max_storage_buffer_binding_size;
    let resolution = common::largest_bound_resolution(max).min(512);
    eprintln!(
        "adapter `{}` binds {max} bytes: {resolution}³",
        gpu.info.name
    );
    assert!(
        resolution >= 256,
        "a 256³ volume (64 MiB planes) fits: {max} bytes"
    );
    backends_agree(resolution);
}
