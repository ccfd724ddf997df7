//! The depth filter's passes and full chain at 640×480 (the Kinect's VGA), on the synthetic
//! lagging-volume frame of the tests: `cargo bench -p arlight-depth-filter`. The full chain runs
//! on both backends (`backend: cpu` and `backend: wgpu`, the WGSL passes; on a machine without a
//! GPU that is Mesa's lavapipe, so the wgpu number is a CPU's too — see docs/gpu.md).
#[path = "../tests/common/mod.rs"]
mod common;

use arlight_core::image::luma;
use arlight_core::{Image, Se3, Stage};
use arlight_depth_filter::{
    trusted_dv, Backend, DepthFilter, DepthFilterConfig, DepthMerge, FilterInput,
    JointBilateralMedian, MedianCleanup, Scratch,
};
use common::*;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

const W: u32 = 640;
const H: u32 = 480;

fn passes(c: &mut Criterion) {
    let config = DepthFilterConfig::default();
    let now = Scene::new(W, H).with_paddle(440, 32);
    let before = Scene::new(W, H).with_paddle(40, 32);
    let (truth, color) = now.render();
    let dc = sensor_depth(&truth, 1);
    let gv = volume(&before, Se3::IDENTITY);
    let intensity = color.map(|&rgb| luma(rgb));
    let mut dv = Image::filled(W, H, f32::NAN);
    trusted_dv(&gv, config.min_weight, &mut dv);
    let mut scratch = Scratch::new();
    let (mut d1, mut d2, mut d3) = (dv.clone(), dv.clone(), dv.clone());

    let merge = DepthMerge::new(&config.merge);
    c.bench_function("merge_d1 640x480", |b| {
        b.iter(|| merge.merge_d1(&dc, &intensity, &dv, &mut d1, &mut scratch))
    });
    let paper = DepthFilterConfig::paper_exact();
    for (name, denoise) in [
        ("denoise_d2 640x480", &config.denoise),
        ("denoise_d2 paper-exact (no guard) 640x480", &paper.denoise),
    ] {
        let denoise = JointBilateralMedian::new(denoise);
        c.bench_function(name, |b| {
            b.iter(|| denoise.denoise_d2(&d1, &dc, &intensity, &mut d2, &mut scratch))
        });
    }
    let cleanup = MedianCleanup::new(&config.cleanup);
    c.bench_function("cleanup_d3 640x480", |b| {
        b.iter(|| cleanup.cleanup_d3(&d2, &mut d3, &mut scratch))
    });

    let input = FilterInput {
        depth: dc,
        color,
        intrinsics: camera(W, H),
        t_world_camera: Se3::IDENTITY,
        volume: Some(gv.into()),
    };
    for backend in [Backend::Cpu, Backend::Wgpu] {
        let mut filter = DepthFilter::new(DepthFilterConfig { backend, ..config })
            .unwrap_or_else(|e| panic!("backend {backend}: {e}"));
        c.bench_function(
            &format!("full chain (luma, D′, D″, D‴, normals, mask) 640x480 backend {backend}"),
            |b| {
                b.iter_batched(
                    || input.clone(),
                    |input| filter.process(input),
                    BatchSize::LargeInput,
                )
            },
        );
    }
}

criterion_group!(benches, passes);
criterion_main!(benches);
