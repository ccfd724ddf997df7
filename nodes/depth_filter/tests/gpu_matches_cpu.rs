//! `backend: wgpu` against `backend: cpu` through the stage's one interface, [`DepthFilter`]:
//! the whole Gr (depth, static/dynamic mask, normals) must be identical, bit for bit. Medians
//! select existing values and every comparison and the even-count mean 0.5·(a + b) are single
//! IEEE operations in both, so there is no float-order tolerance to grant: the tolerance is
//! zero and the tests report the mismatch fraction (measured: 0 of 307 200 pixels in every case).
//!
//! Inputs: the synthetic 640×480 frame of the other tests (slanted wall, box, a paddle that moved
//! since the volume saw it — Fig. 3a's lagging volume), its Kinect-like Dc (noise, projector
//! shadows, dropout holes, NaN) with ±∞, 0, −1 and a denormal sprinkled in; with and without Gv,
//! under the default, the paper-exact and the no-D‴ configs; and the Mitsuba desk with Kinect
//! noise (gray table on gray floor, the hard case for eq 4).
mod common;

use arlight_core::{ColorImage, GBuffer, Image, Intrinsics, Se3, Stage};
use arlight_depth_filter::{Backend, DepthFilter, DepthFilterConfig, FilterInput};
use common::*;

const W: u32 = 640;
const H: u32 = 480;

/// The lagging-volume frame: the paddle is at `u = 440` now, the volume still has it at 40.
fn paddle_frame(with_volume: bool) -> FilterInput {
    let now = Scene::new(W, H).with_paddle(440, 120);
    let before = Scene::new(W, H).with_paddle(40, 120);
    let (truth, color) = now.render();
    let mut depth = sensor_depth(&truth, 7);
    let garbage = [f32::INFINITY, f32::NEG_INFINITY, 0.0, -1.0, 1e-40];
    for (i, z) in depth.as_mut_slice().iter_mut().enumerate().step_by(101) {
        *z = garbage[i % garbage.len()];
    }
    FilterInput {
        depth,
        color,
        intrinsics: camera(W, H),
        t_world_camera: Se3::IDENTITY,
        volume: with_volume.then(|| volume(&before, Se3::IDENTITY).into()),
    }
}

/// Pixels where the two Gr differ in depth (bits; NaN = NaN), mask or normal (bits).
fn mismatches(gpu: &GBuffer, cpu: &GBuffer) -> usize {
    let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    let (gs, cs) = (gpu.source.as_ref(), cpu.source.as_ref());
    let (gs, cs) = (gs.expect("Gr has a mask"), cs.expect("Gr has a mask"));
    (0..gpu.depth.len())
        .filter(|&i| {
            let (gn, cn) = (gpu.normals.as_slice()[i], cpu.normals.as_slice()[i]);
            !(same(gpu.depth.as_slice()[i], cpu.depth.as_slice()[i])
                && gs.as_slice()[i] == cs.as_slice()[i]
                && (0..3).all(|k| same(gn[k], cn[k])))
        })
        .count()
}

/// Filters `input` with both backends under `config`, prints the mismatch fraction and asserts
/// there is none; returns Gr for further checks.
fn both_backends(name: &str, config: DepthFilterConfig, input: FilterInput) -> GBuffer {
    let run = |backend| {
        let mut filter = DepthFilter::new(DepthFilterConfig { backend, ..config })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        filter.process(input.clone()).expect("a consistent frame")
    };
    let (cpu, gpu) = (run(Backend::Cpu), run(Backend::Wgpu));
    let n = mismatches(&gpu, &cpu);
    let total = cpu.depth.len();
    eprintln!(
        "{name}: {n} of {total} pixels differ (mismatch fraction {:.6})",
        n as f64 / total as f64
    );
    assert_eq!(n, 0, "{name}: wgpu and cpu Gr differ");
    let valid = cpu
        .depth
        .as_slice()
        .iter()
        .filter(|z| z.is_finite())
        .count();
    assert!(valid > total / 2, "{name}: Gr has depth ({valid} px)");
    cpu
}

#[test]
fn lagging_volume_frame_is_identical_on_both_backends() {
    let gr = both_backends(
        "paddle + Gv, default",
        DepthFilterConfig::default(),
        paddle_frame(true),
    );
    let mask = gr.source.expect("mask");
    let statics = mask
        .as_slice()
        .iter()
        .filter(|s| **s == arlight_core::PixelSource::Static);
    assert!(
        statics.count() > (W * H / 2) as usize,
        "most of the frame comes from the volume"
    );
}

#[test]
fn paper_exact_and_mobile_configs_are_identical_on_both_backends() {
    both_backends(
        "paddle + Gv, paper_exact",
        DepthFilterConfig::paper_exact(),
        paddle_frame(true),
    );
    let mut mobile = DepthFilterConfig::default();
    (mobile.cleanup.enabled, mobile.denoise.depth_guard) = (false, false);
    both_backends("paddle + Gv, no D‴", mobile, paddle_frame(true));
}

#[test]
fn frame_without_gv_is_identical_on_both_backends() {
    both_backends(
        "paddle, no Gv",
        DepthFilterConfig::default(),
        paddle_frame(false),
    );
}

#[test]
fn frames_of_changing_size_reuse_the_gpu_buffers_correctly() {
    let mut cpu = DepthFilter::new(DepthFilterConfig::default()).expect("valid");
    let mut gpu = DepthFilter::new(DepthFilterConfig {
        backend: Backend::Wgpu,
        ..DepthFilterConfig::default()
    })
    .expect("a Vulkan adapter (tools/env.sh)");
    for (w, h, volume) in [(160, 120, true), (64, 48, false), (160, 120, true)] {
        let scene = Scene::new(w, h).with_paddle(w / 2, h / 8);
        let (truth, color) = scene.render();
        let input = FilterInput {
            depth: sensor_depth(&truth, u64::from(w)),
            color,
            intrinsics: camera(w, h),
            t_world_camera: Se3::IDENTITY,
            volume: volume.then(|| common::volume(&Scene::new(w, h), Se3::IDENTITY).into()),
        };
        let a = gpu.process(input.clone()).expect("ok");
        let b = cpu.process(input).expect("ok");
        assert_eq!(mismatches(&a, &b), 0, "{w}x{h}");
    }
}

/// Frame 0 of the Mitsuba desk (shared data, as tests/noisy_desk.rs reads it) with
/// Kinect-like noise: (Dc, Ic).
fn mitsuba_frame() -> (arlight_core::DepthImage, ColorImage) {
    let dir = arlight_core::test_data::mitsuba_sequence();
    let list = std::fs::read_to_string(dir.join("associations.txt"))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let line = list.lines().find(|l| !l.starts_with('#')).expect("a frame");
    let f: Vec<&str> = line.split_whitespace().collect();
    let open = |name: &str| {
        image::open(dir.join(name)).unwrap_or_else(|e| panic!("{}/{name}: {e}", dir.display()))
    };
    let color = open(f[1]).into_rgb8();
    let depth = open(f[3]).into_luma16();
    let (w, h) = depth.dimensions();
    let truth = arlight_core::DepthImage::from_u16(w, h, depth.as_raw(), 5000.0)
        .expect("PNG size matches its data");
    let color = Image::from_fn(w, h, |u, v| color.get_pixel(u, v).0);
    (sensor_depth(&truth, 5), color)
}

#[test]
fn noisy_mitsuba_desk_is_identical_on_both_backends() {
    let (depth, color) = mitsuba_frame();
    let input = FilterInput {
        depth,
        color,
        intrinsics: Intrinsics::kinect_vga(),
        t_world_camera: Se3::IDENTITY,
        volume: None,
    };
    both_backends(
        "mitsuba desk + noise, no Gv",
        DepthFilterConfig::default(),
        input,
    );
}
