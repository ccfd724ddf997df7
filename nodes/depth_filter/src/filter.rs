//! The depth filter stage: Dc, Ic and Gv in, Gr out — D′ → D″ → D‴, normals, static/dynamic mask.
use crate::cleanup::MedianCleanup;
use crate::config::{Backend, DepthFilterConfig, SECTION};
use crate::denoise::JointBilateralMedian;
use crate::error::{check_size, size, FilterError, SetupError};
use crate::gpu::GpuPasses;
use crate::merge::{trusted_dv, DepthMerge};
use crate::normals::gr_normals;
use crate::window::{fit, is_depth, Scratch};
use arlight_core::image::luma;
use arlight_core::{
    ColorImage, DepthImage, GBuffer, Image, Intrinsics, PixelSource, Projection, Se3, Stage,
};
use rayon::prelude::*;
use std::sync::Arc;
use tracing::info_span;

/// One frame for the depth filter: the sensor's registered depth and color and, when fusion
/// produced one for the same stamp, the volume's raycast Gv.
#[derive(Debug, Clone)]
pub struct FilterInput {
    /// Dc, metres, NaN = no measurement (registered to the color camera).
    pub depth: DepthImage,
    /// Ic, 8-bit sRGB; its luma (0–255) is the intensity of eqs 1 and 4.
    pub color: ColorImage,
    /// The color camera, whose size every image must have.
    pub intrinsics: Intrinsics,
    /// The tracked camera pose of this frame, copied into Gr.
    pub t_world_camera: Se3,
    /// Gv = (Dv, Nv, weights) raycast from the volume in this frame's pose; `None` when fusion has
    /// not produced one (start-up, tracking lost, a dropped message). Shared with fusion, which
    /// keeps it to predict the next frame's ray starts.
    pub volume: Option<Arc<GBuffer>>,
}

/// The depth filter (Section 4): owns its passes and every intermediate buffer, reused from frame
/// to frame, so a frame allocates only the Gr it returns. With `backend: wgpu` the passes D′,
/// D″, D‴ run as the WGSL twins (bit-identical output); luma, the trusted Dv, normals and the
/// mask stay on the CPU either way.
#[derive(Debug)]
pub struct DepthFilter {
    config: DepthFilterConfig,
    merge: DepthMerge,
    /// D″ after D′ (leaving D′'s holes with `merge.trusted_fill`).
    denoise: JointBilateralMedian,
    /// D″ on Dc when there is no Gv (D′ skipped): eq 4 votes Dc's holes.
    denoise_dc: JointBilateralMedian,
    cleanup: Option<MedianCleanup>,
    intensity: Image<f32>,
    dv: DepthImage,
    d1: DepthImage,
    d2: DepthImage,
    d3: DepthImage,
    scratch: Scratch,
    /// The WGSL passes when `backend: wgpu`.
    gpu: Option<GpuPasses>,
}

impl DepthFilter {
    /// A filter with `config`, rejected when [`DepthFilterConfig::validate`] rejects it or, with
    /// `backend: wgpu`, when no Vulkan device can be had (the error says what to install).
    pub fn new(config: DepthFilterConfig) -> Result<Self, SetupError> {
        config.validate()?;
        let gpu = match config.backend {
            Backend::Cpu => None,
            Backend::Wgpu => Some(GpuPasses::new(&config)?),
        };
        let empty = || Image::filled(0, 0, f32::NAN);
        Ok(Self {
            config,
            merge: DepthMerge::new(&config.merge),
            denoise: JointBilateralMedian::new(&config.denoise)
                .keeping_holes(config.merge.trusted_fill),
            denoise_dc: JointBilateralMedian::new(&config.denoise),
            cleanup: config
                .cleanup
                .enabled
                .then(|| MedianCleanup::new(&config.cleanup)),
            intensity: empty(),
            dv: empty(),
            d1: empty(),
            d2: empty(),
            d3: empty(),
            scratch: Scratch::new(),
            gpu,
        })
    }

    pub fn config(&self) -> &DepthFilterConfig {
        &self.config
    }

    /// Filters one frame into Gr (view "camera", the camera's projection and pose):
    /// - depth: D‴ (D″ when the clean-up is disabled);
    /// - source: per [`classify_sources`];
    /// - normals: per [`gr_normals`] (Nv on Static pixels);
    /// - color: Ic; weights: none.
    ///
    /// Without a Gv, D′ is skipped (D′ = Dc): Dc goes through D″ and D‴ alone and every pixel
    /// with a depth is Dynamic. D″'s depth guard protects Dc's measured depths either way.
    /// Errors, before any work, when an image's size differs from the camera's or Gv is not a perspective buffer; NaN (and any non-positive or infinite depth)
    /// in the inputs is "missing" and ends up NaN/Invalid in Gr, never as a number.
    pub fn filter(&mut self, input: FilterInput) -> Result<GBuffer, FilterError> {
        let _span = info_span!("depth_filter").entered();
        let FilterInput {
            depth: dc,
            color,
            intrinsics,
            t_world_camera,
            volume,
        } = input;
        check_inputs(&dc, &color, &intrinsics, volume.as_deref())?;

        fit(&mut self.intensity, dc.width(), dc.height(), 0.0);
        self.intensity
            .as_mut_slice()
            .par_iter_mut()
            .zip(color.as_slice().par_iter())
            .for_each(|(i, &rgb)| *i = luma(rgb));

        match &volume {
            Some(gv) => trusted_dv(gv, self.config.min_weight, &mut self.dv),
            None => {
                fit(&mut self.dv, dc.width(), dc.height(), f32::NAN);
                self.dv.as_mut_slice().fill(f32::NAN);
            }
        }
        let depth = match &mut self.gpu {
            Some(gpu) => {
                let _span = info_span!("wgpu_passes").entered();
                let dv = volume.is_some().then_some(&self.dv);
                gpu.filter_depth(&dc, &self.intensity, dv, &mut self.d3)?;
                self.d3.clone()
            }
            None => self.cpu_passes(&dc, volume.is_some())?.clone(),
        };

        let _span = info_span!("gr_assemble").entered();
        let source = classify_sources(&depth, &self.dv, self.config.merge.lambda_d);
        let normals = gr_normals(
            &depth,
            &source,
            volume.as_ref().map(|gv| &gv.normals),
            &intrinsics,
        );
        Ok(GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(intrinsics),
            t_world_view: t_world_camera,
            depth,
            normals,
            weights: None,
            color: Some(color),
            source: Some(source),
        })
    }

    /// D′ (with a Gv, whose trusted Dv is in `self.dv`; else D′ = Dc), D″ and D‴ on the CPU;
    /// the filtered depth.
    fn cpu_passes(
        &mut self,
        dc: &DepthImage,
        with_volume: bool,
    ) -> Result<&DepthImage, FilterError> {
        match with_volume {
            true => {
                let _span = info_span!("merge_d1").entered();
                self.merge.merge_d1(
                    dc,
                    &self.intensity,
                    &self.dv,
                    &mut self.d1,
                    &mut self.scratch,
                )?;
            }
            false => {
                fit(&mut self.d1, dc.width(), dc.height(), f32::NAN);
                self.d1.as_mut_slice().copy_from_slice(dc.as_slice());
            }
        }
        {
            let _span = info_span!("denoise_d2").entered();
            let denoise = match with_volume {
                true => &self.denoise,
                false => &self.denoise_dc,
            };
            denoise.denoise_d2(
                &self.d1,
                dc,
                &self.intensity,
                &mut self.d2,
                &mut self.scratch,
            )?;
        }
        Ok(match &self.cleanup {
            Some(cleanup) => {
                let _span = info_span!("cleanup_d3").entered();
                cleanup.cleanup_d3(&self.d2, &mut self.d3, &mut self.scratch);
                &self.d3
            }
            None => &self.d2,
        })
    }
}

impl Stage for DepthFilter {
    type Input = FilterInput;
    type Output = GBuffer;
    type Error = FilterError;

    fn name(&self) -> &'static str {
        SECTION
    }

    fn process(&mut self, input: FilterInput) -> Result<GBuffer, FilterError> {
        self.filter(input)
    }
}

/// Gr's static/dynamic mask: Invalid where the filtered depth is missing; Static where it lies
/// within λD of the trusted Dv(p) — there Gr is the volume's surface, so Nv describes it; Dynamic
/// everywhere else (the sensor's surface: a changed scene, a hole the volume does not cover, a
/// weakly supported volume, or a depth edge D″ moved off the volume's surface). Decided on the
/// final depth rather than on D′'s choice, so a pixel whose depth D″/D‴ replaced is not given a
/// volume normal of another surface.
pub fn classify_sources(
    depth: &DepthImage,
    trusted_dv: &DepthImage,
    lambda_d: f32,
) -> Image<PixelSource> {
    let mut source = Image::filled(depth.width(), depth.height(), PixelSource::Invalid);
    source
        .as_mut_slice()
        .par_iter_mut()
        .zip(depth.as_slice().par_iter().zip(trusted_dv.as_slice()))
        .for_each(|(s, (&z, &zv))| {
            *s = if !is_depth(z) {
                PixelSource::Invalid
            } else if is_depth(zv) && (z - zv).abs() < lambda_d {
                PixelSource::Static
            } else {
                PixelSource::Dynamic
            };
        });
    source
}

fn check_inputs(
    dc: &DepthImage,
    color: &ColorImage,
    intrinsics: &Intrinsics,
    volume: Option<&GBuffer>,
) -> Result<(), FilterError> {
    intrinsics.validate()?;
    let camera = (intrinsics.width, intrinsics.height);
    const CAMERA: &str = "the camera (intrinsics)";
    check_size("Dc (depth)", size(dc), CAMERA, camera)?;
    check_size("Ic (color)", size(color), CAMERA, camera)?;
    if let Some(gv) = volume {
        if !matches!(gv.projection, Projection::Perspective(_)) {
            return Err(FilterError::NotPerspective {
                view: gv.view.clone(),
            });
        }
        gv.validate()?;
        check_size("Gv depth", size(&gv.depth), CAMERA, camera)?;
    }
    Ok(())
}
