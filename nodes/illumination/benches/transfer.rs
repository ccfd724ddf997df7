//! Radiance transfer (Full and Fast) and the light solve at 640×480 on frame 0 of the Mitsuba
//! reference: `cargo bench -p arlight-illumination`.
#[path = "../tests/common/mod.rs"]
mod common;

use arlight_core::sh::fibonacci_sphere;
use arlight_illumination::readout::dominant;
use arlight_illumination::{IlluminationConfig, LightEstimator, TransferMode};
use criterion::{criterion_group, criterion_main, Criterion};

fn transfer(c: &mut Criterion) {
    let frame = common::mitsuba_frames(0).swap_remove(0);
    let config = IlluminationConfig::default();
    let estimator = LightEstimator::new(config).expect("default config is valid");
    let rt = estimator.transfer();
    let mut group = c.benchmark_group("illumination 640x480");
    group.sample_size(10);
    group.bench_function("transfer Full (every pixel)", |b| {
        b.iter(|| rt.transfer_image(&frame.gr, &[], TransferMode::Full))
    });
    group.bench_function("transfer Fast (4x4 subsampling)", |b| {
        b.iter(|| rt.transfer_image(&frame.gr, &[], TransferMode::Fast))
    });
    group.bench_function("frame equations (select M=2000, T at samples)", |b| {
        b.iter(|| estimator.frame_equations(&frame.gr, &[]))
    });
    let eq = estimator
        .frame_equations(&frame.gr, &[])
        .expect("valid frame");
    let search = fibonacci_sphere(2048);
    group.bench_function("solve + directional_ambient readout", |b| {
        b.iter(|| {
            let s = eq.solve(config.regularization).expect("solvable");
            dominant(config.readout, &eq, &s.l[0], config.ambient, &search)
        })
    });
    group.finish();
}

criterion_group!(benches, transfer);
criterion_main!(benches);
