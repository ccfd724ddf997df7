//! `backend: wgpu` against `backend: cpu` through the stage's interface, [`LightEstimator`]: the
//! radiance transfer T of every grid cell (`LightEstimator::transfer_image`, Full and Fast) and
//! the light estimate made from the M samples' T.
//!
//! Input: frame 10 of the Mitsuba reference desk at 640×480 as Gr (true depth), and the four
//! orthographic auxiliary buffers (left, right, top, light) that arlight-fusion raycasts from V
//! after integrating frames 0, 5 and 10: perspective and orthographic occlusion tests both run.
//!
//! Tolerance. The shader is the CPU's code operation for operation, but the shader compiler may
//! fuse multiply-adds and WGSL's division may differ by an ulp, so a sample point yj projecting
//! within rounding of a pixel border reads the neighbouring pixel, or a depth test within
//! rounding of `bias` flips. That moves one sample's (1 − K)·cos·Y(ωj)·4π/N — at most
//! `max|Y|·4π/N` (0.147 at N = 64) per coefficient — into or out of T. So: the same cells have a
//! surface (NaN pattern identical); at least 99.9 % of the cells within 1e-4 on all 16
//! coefficients; and no cell further off than two such flipped samples. Measured on lavapipe
//! (LLVM 15): see the printed lines (numbers in the module docs of `nodes/illumination/src/gpu/mod.rs`).
//!
//! Skipped, with a message, where no Vulkan adapter exists; under `CI=true` that fails instead
//! ([`arlight_core::skip`]).
mod common;

use arlight_core::sh::basis;
use arlight_core::skip::skip;
use arlight_core::{GBuffer, Stage};
use arlight_fusion::{Fusion, FusionConfig, FusionInput};
use arlight_gpu::{GpuContext, GpuError};
use arlight_illumination::{
    Backend, IlluminationConfig, IlluminationInput, LightEstimator, TransferConfig, TransferMode,
    VisibilityMode,
};
use common::*;
use std::time::Instant;

/// False (and a message; a failure under `CI=true`) where the wgpu backend cannot run.
fn have_gpu(test: &str) -> bool {
    match GpuContext::shared() {
        Ok(gpu) => {
            eprintln!("{test}: on `{}` ({:?})", gpu.info.name, gpu.info.backend);
            true
        }
        Err(e @ GpuError::NoAdapter { .. }) => {
            // The error names the fix (a Vulkan driver, WGPU_BACKEND).
            skip(test, &format!("no wgpu adapter: {e}"));
            false
        }
        Err(e) => panic!("{test}: {e}"),
    }
}

/// The raw frames of the desk at 640×480, and the aux buffers fusion raycasts after frames
/// 0, 5 and 10 (true first pose, tracked after; every 5th frame updates them).
fn desk_with_aux() -> (Vec<RawFrame>, Vec<GBuffer>) {
    let frames = tum_frames(&mitsuba_dir(), "depth", 0);
    let mut config = FusionConfig::default();
    config.aux.every_n_frames = 5;
    let mut fusion = Fusion::new(config).expect("fusion config");
    let mut aux = vec![];
    for f in frames.iter().take(11).step_by(5) {
        let out = fusion
            .process(FusionInput {
                depth: f.depth.clone(),
                intrinsics: f.intrinsics,
                first_pose: Some(f.t_world_camera),
                light_direction: Some(f.light_world.as_dvec3()),
                color: None,
            })
            .expect("fusion");
        if !out.aux.is_empty() {
            aux = out.aux;
        }
    }
    assert_eq!(aux.len(), 4, "left, right, top and light buffers");
    (frames, aux)
}

/// Largest |Y_z(ω)| over the sphere and the 16 coefficients, bounded on a dense lattice.
fn max_basis() -> f32 {
    arlight_core::sh::fibonacci_sphere(20_000)
        .into_iter()
        .flat_map(basis)
        .fold(0.0f32, |m, y| m.max(y.abs()))
}

/// Compares T of both backends on `mode`'s grid, prints the agreement and the time of each, and
/// asserts the tolerance of the module docs.
fn compare(
    name: &str,
    config: IlluminationConfig,
    gr: &GBuffer,
    aux: &[GBuffer],
    mode: TransferMode,
) {
    let run = |backend| {
        let estimator = LightEstimator::new(IlluminationConfig { backend, ..config })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        // The first call compiles the pipeline and sizes the buffers: time the second.
        estimator.transfer_image(gr, aux, mode).expect("transfer");
        let start = Instant::now();
        let t = estimator.transfer_image(gr, aux, mode).expect("transfer");
        (t, start.elapsed())
    };
    let (cpu, cpu_time) = run(Backend::Cpu);
    let (gpu, gpu_time) = run(Backend::Wgpu);
    assert_eq!((gpu.width(), gpu.height()), (cpu.width(), cpu.height()));
    let cells = cpu.as_slice().len();
    let mut surfaces = 0;
    let mut exact = 0;
    let mut within = 0;
    let mut worst = 0.0f32;
    for (g, c) in gpu.as_slice().iter().zip(cpu.as_slice()) {
        assert_eq!(
            c[0].is_nan(),
            g[0].is_nan(),
            "{name}: the backends disagree on which cells have a surface"
        );
        if c[0].is_nan() {
            assert!(
                g.iter().chain(c).all(|x| x.is_nan()),
                "{name}: partly NaN T"
            );
            exact += 1;
            within += 1;
            continue;
        }
        surfaces += 1;
        let d = g
            .iter()
            .zip(c)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(d.is_finite(), "{name}: non-finite T {g:?} vs {c:?}");
        exact += usize::from(g.iter().zip(c).all(|(a, b)| a.to_bits() == b.to_bits()));
        within += usize::from(d <= 1e-4);
        worst = worst.max(d);
    }
    let n = config.transfer.n_directions as f32;
    let flipped_sample = max_basis() * 4.0 * std::f32::consts::PI / n;
    let share = within as f64 / cells as f64;
    eprintln!(
        "{name}: {cells} cells ({surfaces} with a surface, {} of them bit-identical), {} beyond 1e-4 \
         ({:.4} % within), largest difference {worst:.3e} (one flipped sample: up to \
         {flipped_sample:.3}); cpu {cpu_time:.2?}, wgpu {gpu_time:.2?}",
        exact,
        cells - within,
        100.0 * share,
    );
    assert!(surfaces > cells / 2, "{name}: Gr has surfaces ({surfaces})");
    assert!(
        share >= 0.999,
        "{name}: only {:.3} % of cells within 1e-4",
        100.0 * share
    );
    assert!(
        worst <= 2.0 * flipped_sample,
        "{name}: a cell differs by {worst}, more than two flipped samples explain"
    );
}

#[test]
fn transfer_image_matches_cpu_full_and_fast_with_aux_buffers() {
    if !have_gpu("transfer_image") {
        return;
    }
    let (frames, aux) = desk_with_aux();
    let gr = frames[10].perfect().gr;
    let config = IlluminationConfig::default();
    compare("Full, Gr + 4 aux", config, &gr, &aux, TransferMode::Full);
    compare("Fast, Gr + 4 aux", config, &gr, &aux, TransferMode::Fast);
    compare("Full, Gr alone", config, &gr, &[], TransferMode::Full);
    let binary = IlluminationConfig {
        transfer: TransferConfig {
            visibility: VisibilityMode::Binary,
            n_directions: 32,
            ..config.transfer
        },
        ..config
    };
    compare(
        "Fast, binary K, N = 32",
        binary,
        &gr,
        &aux,
        TransferMode::Fast,
    );
}

#[test]
fn light_estimate_on_wgpu_equals_cpu_within_a_tenth_of_a_degree() {
    if !have_gpu("light estimate") {
        return;
    }
    let (frames, aux) = desk_with_aux();
    for mode in [TransferMode::Full, TransferMode::Fast] {
        let run = |backend| {
            let config = IlluminationConfig {
                backend,
                mode,
                ..IlluminationConfig::default()
            };
            let mut stage = LightEstimator::new(config).expect("config");
            frames
                .iter()
                .step_by(5)
                .map(|f| {
                    let f = f.perfect();
                    let input = IlluminationInput {
                        t_world_camera: f.gr.t_world_view,
                        gr: f.gr.into(),
                        aux: aux.clone().into(),
                        stamp: f.stamp,
                    };
                    stage.process(input).expect("estimate")
                })
                .collect::<Vec<_>>()
        };
        let (cpu, gpu) = (run(Backend::Cpu), run(Backend::Wgpu));
        for (i, (c, g)) in cpu.iter().zip(&gpu).enumerate() {
            let angle = angle_deg(c.dominant_direction_world, g.dominant_direction_world);
            eprintln!(
                "{mode:?} frame {}: cpu {:?} wgpu {:?}, {angle:.4}° apart, confidence {:.4} vs {:.4}",
                5 * i,
                c.dominant_direction_world,
                g.dominant_direction_world,
                c.confidence,
                g.confidence
            );
            assert!(angle < 0.1, "{mode:?} frame {}: {angle}°", 5 * i);
            assert!((c.confidence - g.confidence).abs() < 1e-3);
            assert_eq!(c.sample_count, g.sample_count);
        }
    }
}

#[test]
fn more_views_than_the_shader_holds_is_an_error_naming_the_limit() {
    if !have_gpu("too many views") {
        return;
    }
    let frame = tum_frames(&mitsuba_dir(), "depth", 2)
        .swap_remove(0)
        .perfect();
    let config = IlluminationConfig {
        backend: Backend::Wgpu,
        ..IlluminationConfig::default()
    };
    let estimator = LightEstimator::new(config).expect("config");
    let aux = vec![frame.gr.clone(); arlight_illumination::MAX_GPU_VIEWS];
    let err = estimator
        .transfer_image(&frame.gr, &aux, TransferMode::Fast)
        .unwrap_err();
    assert!(err.to_string().contains("at most 8 buffers"), "{err}");
    let ok = estimator.transfer_image(&frame.gr, &aux[1..], TransferMode::Fast);
    assert!(ok.is_ok());
}
