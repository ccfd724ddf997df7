//! Integrate, raycast and ICP at 640×480 into a 256³ volume over the 2 m desk workspace, on the
//! Mitsuba reference sequence: `cargo bench -p arlight-fusion`.
#[path = "../tests/common/mod.rs"]
mod common;

use arlight_fusion::config::FusionConfig;
use arlight_fusion::{
    aux_views, DepthPyramid, EmptySpace, IcpTracker, ProjectiveIntegrator, RayStarts, RaycastView,
    Raycaster, TsdfVolume,
};
use common::*;
use criterion::{criterion_group, criterion_main, Criterion};

fn steps(c: &mut Criterion) {
    let config = FusionConfig::default();
    let (k, frames) = frames(0..10, 0);
    let mut volume = TsdfVolume::new(&desk_volume(256)).expect("default volume is valid");
    let integrator = ProjectiveIntegrator::new(config.depth_range);
    for f in &frames[..9] {
        integrator.integrate(&mut volume, &f.depth, &k, &f.t_world_camera);
    }
    let (prev, next) = (&frames[8], &frames[9]);
    let stats = integrator.integrate(&mut volume.clone(), &next.depth, &k, &next.t_world_camera);
    eprintln!(
        "one frame touches {} blocks, {} voxels of 16.7 M",
        stats.blocks, stats.voxels
    );

    let mut scratch = volume.clone();
    c.bench_function("integrate 640x480 into 256^3", |b| {
        b.iter(|| integrator.integrate(&mut scratch, &next.depth, &k, &next.t_world_camera))
    });
    let view = RaycastView::camera(k, prev.t_world_camera, config.depth_range);
    // Block skipping against the straightforward µ-stepping marcher, in the same run.
    for (name, empty_space) in [
        ("skip blocks", EmptySpace::SkipBlocks),
        ("step truncation (reference)", EmptySpace::StepTruncation),
    ] {
        c.bench_function(&format!("raycast Gv 640x480 from 256^3, {name}"), |b| {
            b.iter(|| Raycaster.raycast_with(&volume, &view, empty_space))
        });
    }
    let model = Raycaster.raycast(&volume, &view);
    // What the pipeline raycasts: Gv from the starts the last Gv and this frame's depth predict,
    // and (every `aux.every_n_frames`) the auxiliary views.
    let next_view = RaycastView::camera(k, next.t_world_camera, config.depth_range);
    let starts = RayStarts::predict(
        k,
        &next.t_world_camera,
        &model,
        &next.depth,
        volume.truncation(),
    )
    .expect("Gv is a perspective buffer of k");
    c.bench_function("ray starts 640x480 from the last Gv", |b| {
        b.iter(|| {
            RayStarts::predict(
                k,
                &next.t_world_camera,
                &model,
                &next.depth,
                volume.truncation(),
            )
        })
    });
    c.bench_function("raycast Gv 640x480 from 256^3, predicted starts", |b| {
        b.iter(|| Raycaster.raycast_from(&volume, &next_view, &starts))
    });
    let aux = aux_views(&volume, &config.aux, &next.t_world_camera, None);
    c.bench_function("raycast 3 aux views 256x256 from 256^3", |b| {
        b.iter(|| {
            aux.iter()
                .map(|v| Raycaster.raycast(&volume, v))
                .collect::<Vec<_>>()
        })
    });
    let reference = Raycaster.raycast_with(&volume, &view, EmptySpace::StepTruncation);
    eprintln!(
        "skip blocks vs step truncation: depth within 1 mm on {:.4} of the pixels",
        depth_agreement(&model, &reference)
    );
    c.bench_function("depth pyramid (bilateral + 3 levels) 640x480", |b| {
        b.iter(|| {
            DepthPyramid::new(
                &next.depth,
                &k,
                &config.tracking.bilateral,
                &config.depth_range,
            )
        })
    });
    let pyramid = DepthPyramid::new(
        &next.depth,
        &k,
        &config.tracking.bilateral,
        &config.depth_range,
    );
    let icp = IcpTracker::new(&config.tracking);
    c.bench_function("ICP 640x480, 3 levels x [10, 5, 4]", |b| {
        b.iter(|| icp.align(&pyramid, &model, prev.t_world_camera))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = steps
}
criterion_main!(benches);
