//! The illumination stage: Gr (+ auxiliary buffers, pose, stamp) in, [`LightEstimate`] out —
//! sample selection → radiance transfer T at the samples → normal equations of T·l = Ic →
//! temporal filter → regularised solve → dominant-light readout → its strength and the ambient
//! light refitted with the light's shadow traced (module [`crate::direct`]) → confidence.
//!
//! Unknown albedo: Ic = A·T·l, and one white light cannot be told from a lighter surface, so
//! the fit returns A·l (per channel for the rgb SH). The dominant direction and the ratio of
//! directional to ambient light survive unchanged; absolute intensities are albedo-scaled.
use crate::bounce::RealBounce;
use crate::config::{Backend, IlluminationConfig, SECTION};
use crate::direct::{DirectEquations, Row};
use crate::error::IlluminationError;
use crate::gpu::GpuTransfer;
use crate::normals::fit_normals;
use crate::planes::snap_to_planes;
use crate::readout::{dominant, Dominant};
use crate::selection::select_samples;
use crate::shadow::RealMarch;
use crate::solve::{LightSolution, NormalEquations};
use crate::temporal::TemporalFilter;
use crate::transfer::{surface, RadianceTransfer, TransferImage, TransferMode};
use arlight_core::sh::{fibonacci_sphere, to_arcore_rgb};
use arlight_core::shading_input::check_shading_inputs;
use arlight_core::{GBuffer, Intrinsics, LightEstimate, LightValidity, Se3, Stage, Stamp};
use glam::Vec3;
use std::sync::Arc;
use tracing::info_span;

/// Candidate directions of the readout searches (≈ 4.5° apart, then refined locally).
const SEARCH_DIRECTIONS: usize = 2048;

/// One frame for the illumination stage.
#[derive(Debug, Clone)]
pub struct IlluminationInput {
    /// Gr from the depth filter: perspective, with color Ic and (ideally) the static mask;
    /// shared, as the compositor reads the same Gr.
    pub gr: Arc<GBuffer>,
    /// Auxiliary buffers of the volume (left, right, top, light view), any projection; shared,
    /// as fusion raycasts them only every few frames and the compositor reads the same set.
    pub aux: Arc<Vec<GBuffer>>,
    /// The tracked pose of this frame; it replaces Gr's `t_world_view` (the node takes it from tf).
    pub t_world_camera: Se3,
    /// The stamp of Gr.
    pub stamp: Stamp,
}

/// The light estimator (Section 5.2) with its temporal state.
#[derive(Debug, Clone)]
pub struct LightEstimator {
    config: IlluminationConfig,
    transfer: RadianceTransfer,
    /// T's WGSL twin when `backend: wgpu` (shared by clones: one set of GPU buffers).
    gpu: Option<Arc<GpuTransfer>>,
    search: Vec<Vec3>,
    temporal: TemporalFilter,
    /// The refit's equations over the same history as `temporal`'s.
    direct: DirectEquations,
}

impl LightEstimator {
    /// An estimator with `config`, rejected when [`IlluminationConfig::validate`] rejects it, and
    /// with `backend: wgpu` when no Vulkan device can be had or the kernels fail to build.
    pub fn new(config: IlluminationConfig) -> Result<Self, IlluminationError> {
        config.validate()?;
        let transfer = config.transfer.radiance_transfer()?;
        let t = &config.transfer;
        let gpu = match config.backend {
            Backend::Cpu => None,
            Backend::Wgpu => Some(Arc::new(GpuTransfer::new(
                transfer.pattern(),
                t.sample_radius,
                t.bias,
                t.visibility,
            )?)),
        };
        Ok(Self {
            gpu,
            transfer,
            search: fibonacci_sphere(SEARCH_DIRECTIONS),
            temporal: TemporalFilter::new(
                config.time_constant,
                config.restart_share,
                config.regularization,
            ),
            direct: DirectEquations::default(),
            config,
        })
    }

    pub fn config(&self) -> &IlluminationConfig {
        &self.config
    }

    pub fn transfer(&self) -> &RadianceTransfer {
        &self.transfer
    }

    /// T on `mode`'s grid over the whole of Gr ([`RadianceTransfer::transfer_image`]) on the
    /// configured backend, with this estimator's pattern, radius, bias and visibility. Errors
    /// only with `backend: wgpu` (a failed upload or readback).
    pub fn transfer_image(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
        mode: TransferMode,
    ) -> Result<TransferImage, IlluminationError> {
        match &self.gpu {
            None => Ok(self.transfer.transfer_image(gr, aux, mode)),
            Some(gpu) => gpu.transfer_image(gr, aux, mode),
        }
    }

    /// Forgets the temporal state.
    pub fn reset(&mut self) {
        self.temporal.reset();
        self.direct = DirectEquations::default();
    }

    /// This frame's normal equations alone (no temporal state), from Gr at its own
    /// `t_world_view`: selected samples, their T and Ic.
    pub fn frame_equations(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
    ) -> Result<NormalEquations, IlluminationError> {
        Ok(self.frame_rows(gr, aux)?.0)
    }

    /// [`Self::frame_equations`] and the rows they sum, for the refit of [`crate::direct`].
    fn frame_rows(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
    ) -> Result<(NormalEquations, Vec<Row>), IlluminationError> {
        let intrinsics = check_inputs(gr, aux)?;
        let refit;
        let c = &self.config;
        let planes = c.plane_bounds();
        let gr = if c.normal_radius > 0.0 || planes.is_some() {
            let _span = info_span!("fit_normals").entered();
            let normals = fit_normals(gr, &intrinsics, c.normal_radius);
            let normals = match planes {
                Some(bounds) => {
                    snap_to_planes(&gr.depth, normals, &intrinsics, &bounds, c.transfer.seed)
                }
                None => normals,
            };
            refit = GBuffer {
                normals,
                ..gr.clone()
            };
            &refit
        } else {
            gr
        };
        let aux = if self.config.use_aux { aux } else { &[] };
        let samples = {
            let _span = info_span!("select_samples").entered();
            select_samples(gr, &intrinsics, self.config.mode, &self.config)
        };
        let cells: Vec<_> = samples.iter().map(|s| s.cell).collect();
        let mode = self.config.mode;
        let t = match &self.gpu {
            None => self.transfer.transfer_at(gr, aux, mode, &cells),
            Some(gpu) => gpu.transfer_at(gr, aux, mode, &cells)?,
        };
        let world_from_view = gr.t_world_view.to_affine();
        let (w, h) = (gr.depth.width(), gr.depth.height());
        let rows: Vec<Row> = samples
            .iter()
            .zip(t)
            .filter_map(|(&sample, t)| {
                let (u, v) = mode.grid_pixel(sample.cell.0, sample.cell.1, w, h);
                let surface = surface(gr, &world_from_view, u, v)?;
                Some(Row { sample, surface, t })
            })
            .collect();
        let mut eq = NormalEquations::default();
        for row in &rows {
            eq.add_weighted_row(&row.t, row.sample.ic, row.sample.weight);
        }
        Ok((eq, rows))
    }

    /// The filtered estimate after folding in `input`.
    pub fn estimate(
        &mut self,
        input: IlluminationInput,
    ) -> Result<LightEstimate, IlluminationError> {
        let _span = info_span!("illumination").entered();
        let IlluminationInput {
            mut gr,
            aux,
            t_world_camera,
            stamp,
        } = input;
        if gr.t_world_view != t_world_camera {
            Arc::make_mut(&mut gr).t_world_view = t_world_camera;
        }
        let (frame, rows) = self.frame_rows(&gr, &aux)?;
        let filtered = self.temporal.update(stamp, &frame).clone();
        let factor = self.temporal.last_factor();
        let _span = info_span!("light_solve").entered();
        let solution = filtered.solve(self.config.regularization);
        let dominant = solution
            .as_ref()
            .and_then(|s| dominant(self.config.readout, &filtered, &s.l[0], &self.search));
        let frame_direct = match &dominant {
            Some(d) => {
                let _span = info_span!("direct_refit").entered();
                let aux = if self.config.use_aux { &aux[..] } else { &[] };
                let march = RealMarch::new(
                    std::iter::once(&*gr).chain(aux),
                    self.config.shadow_distance,
                );
                let bounce = RealBounce::new(
                    &self.transfer,
                    &gr,
                    aux,
                    self.config.transfer.reference_albedo,
                );
                DirectEquations::of_rows(&rows, d.direction, &march, Some(&bounce))
            }
            None => DirectEquations::default(),
        };
        self.direct.decay_and_add(factor, &frame_direct);
        // Where no lit row is left (the march shadows every sample), the SH fit's strengths stand.
        let dominant = dominant.map(|d| {
            let refit = self.direct.dominant(d.direction);
            if refit.intensity > 0.0 {
                refit
            } else {
                d
            }
        });
        Ok(light_estimate(
            &filtered,
            solution.as_ref(),
            dominant,
            &self.config,
            t_world_camera,
            stamp,
            frame.rows,
        ))
    }
}

/// The estimate from solved normal equations and the dominant light read from them; confidence
/// 0 (and the default light) without a solution, a dominant light, or `min_samples` rows in this
/// frame.
fn light_estimate(
    eq: &NormalEquations,
    solution: Option<&LightSolution>,
    dominant: Option<Dominant>,
    config: &IlluminationConfig,
    t_world_camera: Se3,
    stamp: Stamp,
    frame_rows: f64,
) -> LightEstimate {
    let empty = LightEstimate {
        stamp,
        sample_count: frame_rows as u32,
        ..LightEstimate::default()
    };
    let Some(s) = solution else {
        return empty;
    };
    let Some(d) = dominant else {
        return LightEstimate {
            sh_world: s.l[0],
            ..empty
        };
    };
    let camera = t_world_camera
        .rotation
        .conjugate()
        .mul_vec3(d.direction.as_dvec3())
        .as_vec3();
    let fresh = frame_rows >= config.min_samples as f64;
    let trust = if fresh && d.intensity > 0.0 {
        confidence(s, eq.rows, config.min_samples)
    } else {
        0.0
    };
    LightEstimate {
        stamp,
        sh_world: s.l[0],
        ambient_sh_rgb: to_arcore_rgb(&s.l[1], &s.l[2], &s.l[3]),
        dominant_direction_world: d.direction,
        dominant_direction_camera: camera,
        intensity: d.intensity,
        intensity_rgb: d.intensity_rgb,
        ambient_sh_world: d.ambient,
        residual: s.residual_rms[0],
        confidence: trust,
        // Tracking is the graph's to say (`LightValidity::LostTracking`); here the fit alone.
        validity: LightValidity::judge(trust, false),
        sample_count: eq.rows.round() as u32,
    }
}

/// Confidence in [0, 1]: the product of a fit term 1/(1 + (rel/0.3)²) with rel the RMS residual
/// relative to the RMS intensity, a count term rows/(rows + min_samples), and a conditioning
/// term rising from 0 at λmin/λmax = 10⁻⁶ to 1 at 10⁻² (bands 0–2). Never NaN.
pub fn confidence(s: &LightSolution, rows: f64, min_samples: u32) -> f32 {
    let rel = s.residual_rms[0] / s.intensity_rms[0].max(f32::MIN_POSITIVE);
    let fit = 1.0 / (1.0 + (rel / 0.3).powi(2));
    let count = (rows / (rows + min_samples as f64)) as f32;
    let conditioning = ((s.conditioning.max(1e-30).log10() + 6.0) / 4.0).clamp(0.0, 1.0);
    let c = fit * count * conditioning;
    if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Gr must be a valid perspective buffer with color; aux buffers must be valid.
fn check_inputs(gr: &GBuffer, aux: &[GBuffer]) -> Result<Intrinsics, IlluminationError> {
    let (k, _) = check_shading_inputs(gr, aux, "the light fit needs the observed intensities")?;
    Ok(k)
}

impl Stage for LightEstimator {
    type Input = IlluminationInput;
    type Output = LightEstimate;
    type Error = IlluminationError;

    fn name(&self) -> &'static str {
        SECTION
    }

    fn process(&mut self, input: IlluminationInput) -> Result<LightEstimate, IlluminationError> {
        self.estimate(input)
    }
}
