//! Radiance transfer (Full and Fast), the plane normals and the light solve at 640×480 on frame
//! 0 of the Mitsuba reference: `cargo bench -p arlight-illumination`. The transfer runs on both backends (the wgpu
//! cases are skipped without a Vulkan adapter; without a GPU that is lavapipe, software Vulkan on
//! the same cores), with Gr alone and with four orthographic auxiliary buffers (256², the
//! defaults of `fusion.aux`) raycast from the volume of frame 0.
#[path = "../tests/common/mod.rs"]
mod common;

use arlight_core::sh::fibonacci_sphere;
use arlight_core::{GBuffer, Stage};
use arlight_fusion::{Fusion, FusionConfig, FusionInput};
use arlight_illumination::planes::snap_to_planes;
use arlight_illumination::readout::dominant;
use arlight_illumination::{Backend, IlluminationConfig, LightEstimator, TransferMode};
use criterion::{criterion_group, criterion_main, Criterion};

/// The aux buffers fusion raycasts on frame 0 (left, right, top, light).
fn aux_buffers(frame: &common::RawFrame) -> Vec<GBuffer> {
    let mut fusion = Fusion::new(FusionConfig::default()).expect("fusion config");
    fusion
        .process(FusionInput {
            depth: frame.depth.clone(),
            intrinsics: frame.intrinsics,
            first_pose: Some(frame.t_world_camera),
            light_direction: Some(frame.light_world.as_dvec3()),
            color: None,
        })
        .expect("fusion")
        .aux
}

fn transfer(c: &mut Criterion) {
    let raw = common::tum_frames(&common::mitsuba_dir(), "depth", 0).swap_remove(0);
    let frame = raw.perfect();
    let aux = aux_buffers(&raw);
    let config = IlluminationConfig::default();
    let mut group = c.benchmark_group("illumination 640x480");
    group.sample_size(10);
    for backend in [Backend::Cpu, Backend::Wgpu] {
        let estimator = match LightEstimator::new(IlluminationConfig { backend, ..config }) {
            Ok(e) => e,
            Err(e) => {
                eprintln!("backend {backend} skipped: {e}");
                continue;
            }
        };
        for (mode, what) in [
            (TransferMode::Full, "Full (every pixel)"),
            (TransferMode::Fast, "Fast (4x4 subsampling)"),
        ] {
            for (aux, with) in [(&aux[..], "Gr + 4 aux"), (&[][..], "Gr")] {
                group.bench_function(format!("{backend}: transfer {what}, {with}"), |b| {
                    b.iter(|| estimator.transfer_image(&frame.gr, aux, mode).expect("T"))
                });
            }
        }
        group.bench_function(
            format!("{backend}: frame equations (select M=2000, T at samples), Gr + 4 aux"),
            |b| b.iter(|| estimator.frame_equations(&frame.gr, &aux)),
        );
    }
    let bounds = config
        .plane_bounds()
        .expect("plane normals are on by default");
    group.bench_function("plane normals: detect + snap (module planes)", |b| {
        b.iter(|| {
            snap_to_planes(
                &frame.gr.depth,
                frame.gr.normals.clone(),
                &raw.intrinsics,
                &bounds,
                config.transfer.seed,
            )
        })
    });
    let estimator = LightEstimator::new(config).expect("default config is valid");
    let eq = estimator
        .frame_equations(&frame.gr, &[])
        .expect("valid frame");
    let search = fibonacci_sphere(2048);
    group.bench_function("solve + directional_ambient readout", |b| {
        b.iter(|| {
            let s = eq.solve(config.regularization).expect("solvable");
            dominant(config.readout, &eq, &s.l[0], &search)
        })
    });
    group.finish();
}

criterion_group!(benches, transfer);
criterion_main!(benches);
