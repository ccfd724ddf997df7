//! Each WGSL pass against its CPU twin, pass by pass (D′ alone, D″ on D′, D‴ on D″), and the
//! param structs against the WGSL structs.
#[path = "../../tests/common/mod.rs"]
mod common;

use super::*;
use crate::window::Scratch;
use crate::{DepthMerge, JointBilateralMedian, MedianCleanup};
use arlight_core::image::luma;
use arlight_core::Se3;
use arlight_gpu::check_wgsl_layout;
use common::*;

#[test]
fn param_structs_match_their_wgsl_structs() {
    let (merge, denoise, cleanup) = (MERGE.wgsl(), DENOISE.wgsl(), CLEANUP.wgsl());
    let checks = [
        check_wgsl_layout!(
            &merge,
            MergeParams {
                width,
                height,
                taps,
                lambda_i,
                lambda_d,
                trusted_fill
            }
        ),
        check_wgsl_layout!(
            &denoise,
            DenoiseParams {
                width,
                height,
                taps,
                lambda_i,
                lambda_d,
                depth_guard,
                keep_holes
            }
        ),
        check_wgsl_layout!(
            &cleanup,
            CleanupParams {
                width,
                height,
                taps,
                fill_missing
            }
        ),
    ];
    for check in checks {
        assert_eq!(check, Ok(()));
    }
}

/// Pixels whose values differ (NaN equals NaN; otherwise the bits must agree).
fn mismatches(gpu: &DepthImage, cpu: &DepthImage) -> usize {
    assert_eq!((gpu.width(), gpu.height()), (cpu.width(), cpu.height()));
    let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    let pairs = gpu.as_slice().iter().zip(cpu.as_slice());
    pairs.filter(|&(&a, &b)| !same(a, b)).count()
}

/// The moving-paddle frame at `w × h` with garbage depths (±∞, 0, −1, a denormal) sprinkled
/// into Dc and Dv: Dc, Ic's luma and the trusted Dv.
fn frame(w: u32, h: u32) -> (DepthImage, Image<f32>, DepthImage) {
    let now = Scene::new(w, h).with_paddle(w * 11 / 16, h / 4);
    let before = Scene::new(w, h).with_paddle(w / 16, h / 4);
    let (truth, color) = now.render();
    let mut dc = sensor_depth(&truth, 3);
    let mut dv = Image::filled(w, h, f32::NAN);
    crate::trusted_dv(&volume(&before, Se3::IDENTITY), 2.0, &mut dv);
    let garbage = [f32::INFINITY, f32::NEG_INFINITY, 0.0, -1.0, 1e-40, -0.0];
    for (i, z) in dc.as_mut_slice().iter_mut().enumerate().step_by(97) {
        *z = garbage[i % garbage.len()];
    }
    for (i, z) in dv.as_mut_slice().iter_mut().enumerate().step_by(89) {
        *z = garbage[i % garbage.len()];
    }
    (dc, color.map(|&rgb| luma(rgb)), dv)
}

/// D′, D″ and D‴ on the CPU and on the GPU for `config`; asserts each pass's GPU output equals
/// the CPU's exactly.
fn passes_agree(config: &DepthFilterConfig, w: u32, h: u32) {
    let (dc, intensity, dv) = frame(w, h);
    let mut scratch = Scratch::new();
    let mut cpu = [0; 3].map(|_| Image::filled(w, h, f32::NAN));
    DepthMerge::new(&config.merge)
        .merge_d1(&dc, &intensity, &dv, &mut cpu[0], &mut scratch)
        .unwrap();
    let [d1, d2, d3] = &mut cpu;
    JointBilateralMedian::new(&config.denoise)
        .keeping_holes(config.merge.trusted_fill)
        .denoise_d2(d1, &dc, &intensity, d2, &mut scratch)
        .unwrap();
    MedianCleanup::new(&config.cleanup).cleanup_d3(d2, d3, &mut scratch);

    let mut passes = GpuPasses::new(config).expect("a Vulkan adapter and WGSL that builds");
    let mut out = Image::filled(1, 1, 0.0);
    for (stop, cpu, name) in [
        (Some(StopAfter::D1), &cpu[0], "D′"),
        (Some(StopAfter::D2), &cpu[1], "D″"),
        (None, &cpu[2], "D‴"),
    ] {
        match stop {
            Some(stop) => passes.run_until(&dc, &intensity, Some(&dv), stop, &mut out),
            None => passes.filter_depth(&dc, &intensity, Some(&dv), &mut out),
        }
        .unwrap();
        let holes = cpu.as_slice().iter().filter(|z| z.is_nan()).count();
        assert!(
            holes < (w * h) as usize / 2,
            "{name}: a real image, not all missing"
        );
        assert_eq!(mismatches(&out, cpu), 0, "{name} at {w}x{h}, {config:?}");
    }
}

#[test]
fn each_pass_equals_its_cpu_twin_with_the_default_config() {
    passes_agree(&DepthFilterConfig::default(), 160, 120);
}

#[test]
fn each_pass_equals_its_cpu_twin_with_the_paper_exact_config() {
    passes_agree(&DepthFilterConfig::paper_exact(), 160, 120);
}

#[test]
fn each_pass_equals_its_cpu_twin_with_the_largest_gpu_windows_and_odd_sizes() {
    let mut config = DepthFilterConfig::default();
    // 31×31 for D′ (quickselect over up to 961 samples), 9×9 unsubsampled D″, 9×9 D‴.
    (config.merge.k, config.denoise.subsample, config.cleanup.k) = (30, 9, 8);
    config.cleanup.fill_missing = true;
    passes_agree(&config, 123, 77);
    // And the smallest: 1×1 windows everywhere.
    (config.merge.k, config.denoise.k, config.cleanup.k) = (1, 1, 1);
    config.denoise.subsample = 1;
    passes_agree(&config, 33, 17);
}
