//! The wgpu backend (`backend: wgpu`): D′, D″ and D‴ as WGSL compute kernels, the twins of
//! [`crate::merge`], [`crate::denoise`] and [`crate::cleanup`]:
//!
//! | CPU (reference)                          | WGSL (`shaders/depth_filter/`)      |
//! |------------------------------------------|-------------------------------------|
//! | `DepthMerge::merge_d1` (eqs 1–3)         | `merge.wgsl`, `merge_d1`            |
//! | `JointBilateralMedian::denoise_d2` (eq 4)| `denoise.wgsl`, `denoise_d2`        |
//! | `MedianCleanup::cleanup_d3` (eq 5)       | `cleanup.wgsl`, `cleanup_d3`        |
//! | `window.rs`, `median.rs`                 | `window.wgsl` (prepended to each)   |
//!
//! Each pass's per-pixel rule is the CPU one line for line, and the medians select the same two
//! middle values, so the output is bit-identical to the CPU's (NaN where missing; held by
//! `tests/gpu_matches_cpu.rs`). Only the three passes run on the GPU, with D′ → D″ → D‴ staying
//! in GPU memory between them: Ic's luma, the trusted Dv, and everything after the passes (Gr's
//! normals and static/dynamic mask) are O(pixels) loops that stay on the CPU, in
//! [`crate::filter`], for both backends.
//!
//! Buffers and bind groups are created for the first frame of a size and reused; a frame uploads
//! Dc, Ic (and Dv), runs the passes in one submission and reads back the final depth.
use crate::config::DepthFilterConfig;
use crate::merge::{MIN_SUPPORT, SIDE_SHARE};
use crate::window::Window;
use arlight_core::{DepthImage, Image};
use arlight_gpu::wgpu;
use arlight_gpu::{
    read_f32, storage_buffer, uniform_buffer, upload, with_constants, GpuContext, GpuError, Kernel,
};
use bytemuck::{Pod, Zeroable};

/// `shaders/depth_filter/window.wgsl`: the window and median every pass shares.
pub const WINDOW_WGSL: &str = include_str!("../../../../shaders/depth_filter/window.wgsl");
/// `shaders/depth_filter/merge.wgsl`: D′.
pub const MERGE_WGSL: &str = include_str!("../../../../shaders/depth_filter/merge.wgsl");
/// `shaders/depth_filter/denoise.wgsl`: D″.
pub const DENOISE_WGSL: &str = include_str!("../../../../shaders/depth_filter/denoise.wgsl");
/// `shaders/depth_filter/cleanup.wgsl`: D‴.
pub const CLEANUP_WGSL: &str = include_str!("../../../../shaders/depth_filter/cleanup.wgsl");

/// The window samples one D′ invocation can hold (`MAX_SAMPLES` of merge.wgsl): merge.k ≤ 30.
pub const MAX_MERGE_SAMPLES: usize = 961;
/// The window samples one D″ invocation can hold (`MAX_SAMPLES` of denoise.wgsl).
pub const MAX_DENOISE_SAMPLES: usize = 81;
/// The window samples one D‴ invocation can hold (`MAX_SAMPLES` of cleanup.wgsl): cleanup.k ≤ 8.
pub const MAX_CLEANUP_SAMPLES: usize = 81;

/// One pass's WGSL file and the constants it shares with its CPU twin and this module, which
/// are declared in front of it from their Rust definitions ([`with_constants`]).
#[derive(Debug, Clone, Copy)]
pub struct Pass {
    pub file: &'static str,
    pub source: &'static str,
    pub constants: &'static [(&'static str, u32)],
}

/// D′: merge.wgsl with its window capacity and [`crate::merge`]'s support rules.
pub const MERGE: Pass = Pass {
    file: "merge.wgsl",
    source: MERGE_WGSL,
    constants: &[
        ("MAX_SAMPLES", MAX_MERGE_SAMPLES as u32),
        ("MIN_SUPPORT", MIN_SUPPORT),
        ("SIDE_SHARE", SIDE_SHARE as u32),
    ],
};
/// D″: denoise.wgsl with its window capacity.
pub const DENOISE: Pass = Pass {
    file: "denoise.wgsl",
    source: DENOISE_WGSL,
    constants: &[("MAX_SAMPLES", MAX_DENOISE_SAMPLES as u32)],
};
/// D‴: cleanup.wgsl with its window capacity.
pub const CLEANUP: Pass = Pass {
    file: "cleanup.wgsl",
    source: CLEANUP_WGSL,
    constants: &[("MAX_SAMPLES", MAX_CLEANUP_SAMPLES as u32)],
};

impl Pass {
    /// The pass's full WGSL: its constants, window.wgsl's helpers, then the pass.
    pub fn wgsl(&self) -> String {
        with_constants(self.constants, &format!("{WINDOW_WGSL}\n{}", self.source))
    }

    /// Its name in errors, whose line numbers count the constants' lines and window.wgsl's first.
    fn name(&self) -> String {
        let n = self.constants.len();
        format!(
            "{n} constants + shaders/depth_filter/window.wgsl + {}",
            self.file
        )
    }
}

/// `MergeParams` of merge.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MergeParams {
    pub width: u32,
    pub height: u32,
    pub taps: u32,
    pub lambda_i: f32,
    pub lambda_d: f32,
    pub trusted_fill: u32,
}

/// `DenoiseParams` of denoise.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct DenoiseParams {
    pub width: u32,
    pub height: u32,
    pub taps: u32,
    pub lambda_i: f32,
    pub lambda_d: f32,
    pub depth_guard: u32,
    pub keep_holes: u32,
}

/// `CleanupParams` of cleanup.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CleanupParams {
    pub width: u32,
    pub height: u32,
    pub taps: u32,
    pub fill_missing: u32,
}

/// The three passes on the GPU: kernels and window offsets (per config), frame buffers (per size).
#[derive(Debug)]
pub struct GpuPasses {
    gpu: &'static GpuContext,
    merge: Kernel,
    merge_holes: Kernel,
    denoise: Kernel,
    cleanup: Option<Kernel>,
    offsets: [wgpu::Buffer; 3],
    params: (MergeParams, DenoiseParams, CleanupParams),
    frame: Option<FrameBuffers>,
}

/// One image size's buffers and bind groups.
#[derive(Debug)]
struct FrameBuffers {
    width: u32,
    height: u32,
    dc: wgpu::Buffer,
    intensity: wgpu::Buffer,
    dv: wgpu::Buffer,
    d1: wgpu::Buffer,
    d2: wgpu::Buffer,
    d3: wgpu::Buffer,
    /// D′'s list of the pixels without a valid Dc (a count, then pixel indices).
    holes: wgpu::Buffer,
    merge: wgpu::BindGroup,
    merge_holes: wgpu::BindGroup,
    /// D″ reading D′.
    denoise: wgpu::BindGroup,
    /// D″ reading Dc as D′ (no Gv: D′ is skipped).
    denoise_dc: wgpu::BindGroup,
    cleanup: Option<wgpu::BindGroup>,
    _params: [wgpu::Buffer; 4],
}

/// The pass after which a test's run stops, to read that pass's output.
#[cfg_attr(not(test), allow(dead_code))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopAfter {
    D1,
    D2,
}

impl GpuPasses {
    /// The kernels for `config` (assumed validated: its windows fit the WGSL arrays), on the
    /// process's shared device. Errors when there is no Vulkan adapter or a kernel fails to build.
    pub fn new(config: &DepthFilterConfig) -> Result<Self, GpuError> {
        let gpu = GpuContext::shared()?;
        let merge_window = Window::full(config.merge.k);
        let denoise_window = Window::subsampled(config.denoise.k, config.denoise.subsample);
        let cleanup_window = Window::full(config.cleanup.k);
        let offsets_buffer = |label: &str, window: &Window| -> Result<wgpu::Buffer, GpuError> {
            let buffer = storage_buffer(gpu, label, window.offsets().len())?;
            upload(gpu, &buffer, window.offsets());
            Ok(buffer)
        };
        let kernel = |pass: Pass, entry: &str| Kernel::new(gpu, &pass.name(), &pass.wgsl(), entry);
        Ok(Self {
            gpu,
            merge: kernel(MERGE, "merge_d1")?,
            merge_holes: kernel(MERGE, "merge_d1_holes")?,
            denoise: kernel(DENOISE, "denoise_d2")?,
            cleanup: match config.cleanup.enabled {
                true => Some(kernel(CLEANUP, "cleanup_d3")?),
                false => None,
            },
            offsets: [
                offsets_buffer("merge offsets", &merge_window)?,
                offsets_buffer("denoise offsets", &denoise_window)?,
                offsets_buffer("cleanup offsets", &cleanup_window)?,
            ],
            params: (
                MergeParams {
                    width: 0,
                    height: 0,
                    taps: merge_window.offsets().len() as u32,
                    lambda_i: config.merge.lambda_i,
                    lambda_d: config.merge.lambda_d,
                    trusted_fill: u32::from(config.merge.trusted_fill),
                },
                DenoiseParams {
                    width: 0,
                    height: 0,
                    taps: denoise_window.offsets().len() as u32,
                    lambda_i: config.denoise.lambda_i,
                    lambda_d: config.denoise.lambda_d,
                    depth_guard: u32::from(config.denoise.depth_guard),
                    keep_holes: u32::from(config.merge.trusted_fill),
                },
                CleanupParams {
                    width: 0,
                    height: 0,
                    taps: cleanup_window.offsets().len() as u32,
                    fill_missing: u32::from(config.cleanup.fill_missing),
                },
            ),
            frame: None,
        })
    }

    /// The filtered depth of one frame into `out` (resized if needed): D′ from Dc, Ic and the
    /// trusted Dv when `dv` is given (else D′ = Dc), then D″, then D‴ when the clean-up is
    /// enabled — the chain of [`crate::DepthFilter::filter`]. The images must have Dc's size.
    pub fn filter_depth(
        &mut self,
        dc: &DepthImage,
        intensity: &Image<f32>,
        dv: Option<&DepthImage>,
        out: &mut DepthImage,
    ) -> Result<(), GpuError> {
        self.run(dc, intensity, dv, None, out)
    }

    /// [`Self::filter_depth`] stopped after `last` (D′ needs `dv`), reading that pass's output:
    /// for the tests that hold each pass to its CPU twin.
    #[cfg(test)]
    pub fn run_until(
        &mut self,
        dc: &DepthImage,
        intensity: &Image<f32>,
        dv: Option<&DepthImage>,
        last: StopAfter,
        out: &mut DepthImage,
    ) -> Result<(), GpuError> {
        self.run(dc, intensity, dv, Some(last), out)
    }

    fn run(
        &mut self,
        dc: &DepthImage,
        intensity: &Image<f32>,
        dv: Option<&DepthImage>,
        last: Option<StopAfter>,
        out: &mut DepthImage,
    ) -> Result<(), GpuError> {
        let (width, height) = (dc.width(), dc.height());
        if self
            .frame
            .as_ref()
            .is_none_or(|f| (f.width, f.height) != (width, height))
        {
            self.frame = Some(self.frame_buffers(width, height)?);
        }
        let gpu = self.gpu;
        let frame = self
            .frame
            .as_ref()
            .expect("frame buffers were created above");
        upload(gpu, &frame.dc, dc.as_slice());
        upload(gpu, &frame.intensity, intensity.as_slice());
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let mut result = &frame.d1;
        let denoise_input = match dv {
            Some(dv) => {
                upload(gpu, &frame.dv, dv.as_slice());
                encoder.clear_buffer(&frame.holes, 0, Some(4));
                self.merge
                    .dispatch(&mut encoder, &frame.merge, width, height);
                self.merge_holes
                    .dispatch(&mut encoder, &frame.merge_holes, width, height);
                &frame.denoise
            }
            None => &frame.denoise_dc,
        };
        if last != Some(StopAfter::D1) {
            self.denoise
                .dispatch(&mut encoder, denoise_input, width, height);
            result = &frame.d2;
            if let (Some(kernel), Some(bind), false) =
                (&self.cleanup, &frame.cleanup, last == Some(StopAfter::D2))
            {
                kernel.dispatch(&mut encoder, bind, width, height);
                result = &frame.d3;
            }
        }
        if out.width() != width || out.height() != height {
            *out = Image::filled(width, height, f32::NAN);
        }
        read_f32(gpu, encoder, result, "filtered depth", out.as_mut_slice())
    }

    fn frame_buffers(&self, width: u32, height: u32) -> Result<FrameBuffers, GpuError> {
        let gpu = self.gpu;
        let len = width as usize * height as usize;
        let image = |label: &str| storage_buffer(gpu, label, len);
        let (dc, intensity, dv) = (image("Dc")?, image("Ic")?, image("Dv")?);
        let (d1, d2, d3) = (image("D′")?, image("D″")?, image("D‴")?);
        let holes = storage_buffer(gpu, "D′ holes", len + 1)?;
        let (mut merge, mut denoise, mut cleanup) = self.params;
        (merge.width, merge.height) = (width, height);
        (denoise.width, denoise.height) = (width, height);
        (cleanup.width, cleanup.height) = (width, height);
        // Without a Gv, D′ is skipped and D″ votes Dc's holes (JointBilateralMedian::new).
        let denoise_dc = DenoiseParams {
            keep_holes: 0,
            ..denoise
        };
        let params = [
            uniform_buffer(gpu, "MergeParams", &merge),
            uniform_buffer(gpu, "DenoiseParams", &denoise),
            uniform_buffer(gpu, "CleanupParams", &cleanup),
            uniform_buffer(gpu, "DenoiseParams (no Gv)", &denoise_dc),
        ];
        let [merge_offsets, denoise_offsets, cleanup_offsets] = &self.offsets;
        let merge_buffers = [&params[0], merge_offsets, &dc, &intensity, &dv, &d1, &holes];
        Ok(FrameBuffers {
            merge: self.merge.bind(gpu, &merge_buffers),
            merge_holes: self.merge_holes.bind(gpu, &merge_buffers),
            denoise: self.denoise.bind(
                gpu,
                &[&params[1], denoise_offsets, &d1, &dc, &intensity, &d2],
            ),
            denoise_dc: self.denoise.bind(
                gpu,
                &[&params[3], denoise_offsets, &dc, &dc, &intensity, &d2],
            ),
            cleanup: self
                .cleanup
                .as_ref()
                .map(|k| k.bind(gpu, &[&params[2], cleanup_offsets, &d2, &d3])),
            width,
            height,
            dc,
            intensity,
            dv,
            d1,
            d2,
            d3,
            holes,
            _params: params,
        })
    }
}

#[cfg(test)]
mod tests;
