//! The shading buffers of differential rendering (Section 5.4): Rd = T·l on Gr (real) and
//! R′d = T′·l on G′ (real + virtual), with T the illumination stage's own transfer (eqs 6–8, the
//! same K/χ visibility against the same auxiliary buffers), and the indirect light R′i (eqs
//! 10–12, module [`crate::indirect`]) from the same samples as T′.
use crate::field::{self, NO_SURFACE};
use crate::indirect::Sources;
use crate::raster::REAL;
use arlight_core::sh::{ShCoeffs, COEFFS};
use arlight_core::{GBuffer, Image, LightEstimate};
use arlight_illumination::selection::linear_intensity;
use arlight_illumination::transfer::surface;
use arlight_illumination::{Occluders, RadianceTransfer, TransferMode};
use glam::Vec3;
use std::f32::consts::PI;

/// Y₀₀.
const Y00: f32 = 0.282_094_8;

/// Which light shaded a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightUsed {
    /// The estimate's l, with its dominant direction for the indirect light.
    Estimate,
    /// The estimate had confidence 0 (or was not finite): a constant ambient light as bright as
    /// the camera image's mean real intensity, no indirect light. The virtual objects still
    /// appear, with ambient occlusion and contact shadows but no directional shadow — a
    /// direction the fit did not trust would put it in the wrong place.
    Ambient,
}

/// The light a frame is shaded with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub sh: ShCoeffs,
    /// Unit direction toward the dominant light and its intensity I_D (no indirect light without).
    pub dominant: Option<(Vec3, f32)>,
    pub used: LightUsed,
}

impl Light {
    /// The estimate's light when it may be used, else the ambient fallback from `gr`'s colors.
    pub fn for_frame(estimate: &LightEstimate, gr: &GBuffer) -> Self {
        let trusted = estimate.confidence > 0.0
            && estimate.confidence.is_finite()
            && estimate.sh_world.iter().all(|c| c.is_finite());
        if trusted {
            let d = estimate.dominant_direction_world.try_normalize();
            let i = estimate.intensity;
            return Self {
                sh: estimate.sh_world,
                dominant: d.filter(|_| i.is_finite() && i > 0.0).map(|d| (d, i)),
                used: LightUsed::Estimate,
            };
        }
        let (mut sum, mut n) = (0f64, 0usize);
        if let Some(color) = &gr.color {
            for (rgb, z) in color.as_slice().iter().zip(gr.depth.as_slice()) {
                if z.is_finite() {
                    sum += linear_intensity(*rgb)[0] as f64;
                    n += 1;
                }
            }
        }
        let mean = if n == 0 { 0.5 } else { (sum / n as f64) as f32 };
        let mut sh = [0.0; COEFFS];
        // An open surface's T has T₀ = π·Y₀₀ (the clamped cosine), so T·l = mean.
        sh[0] = mean / (PI * Y00);
        Self {
            sh,
            dominant: None,
            used: LightUsed::Ambient,
        }
    }
}

#[inline]
fn dot(t: &ShCoeffs, l: &ShCoeffs) -> f32 {
    t.iter().zip(l).map(|(a, b)| a * b).sum()
}

/// Per-pixel class of `buffer` for the fast mode's joint upsampling: `labels` where given
/// (virtual objects), [`REAL`] on other surfaces, [`NO_SURFACE`] where there is none.
pub fn classes(buffer: &GBuffer, labels: Option<&Image<u16>>) -> Image<u16> {
    Image::from_fn(buffer.depth.width(), buffer.depth.height(), |u, v| {
        let (z, n) = (*buffer.depth.get(u, v), *buffer.normals.get(u, v));
        if !(z.is_finite() && z > 0.0 && n.is_finite()) {
            NO_SURFACE
        } else {
            labels.map_or(REAL, |l| *l.get(u, v))
        }
    })
}

/// T(x)·l over `gr` (real geometry), NaN where no surface; not clamped (the caller adds the
/// direct term, if any, and clamps: [`finish`]).
pub fn direct(
    transfer: &RadianceTransfer,
    occluders: &Occluders,
    gr: &GBuffer,
    mode: TransferMode,
    l: &ShCoeffs,
) -> Image<f32> {
    let _span = tracing::info_span!("rd").entered();
    let world_from_view = gr.t_world_view.to_affine();
    let class = classes(gr, None);
    field::evaluate(mode, &class, |u, v, block| {
        let s = surface(gr, &world_from_view, u, v)?;
        Some([dot(&transfer.transfer_t(occluders, s, block), l)])
    })
    .map(|r| r[0])
}

/// T′·l (not clamped) and R′i over `g_prime` (labels: the objects in view 0), one walk over the
/// samples. R′i holds, per eq 14, only light interaction that involves virtual geometry: on a
/// real pixel the bounce from virtual sources sj alone (the real-to-real bounce is already in
/// Ic), on a virtual pixel the bounce from every source. Zero without `sources`.
pub fn direct_and_indirect(
    transfer: &RadianceTransfer,
    occluders: &Occluders,
    g_prime: &GBuffer,
    labels: &Image<u16>,
    mode: TransferMode,
    l: &ShCoeffs,
    sources: Option<&Sources>,
) -> (Image<f32>, Image<Vec3>) {
    let _span = tracing::info_span!("rd_prime_ri").entered();
    let world_from_view = g_prime.t_world_view.to_affine();
    let class = classes(g_prime, Some(labels));
    let both = field::evaluate(mode, &class, |u, v, block| {
        let s = surface(g_prime, &world_from_view, u, v)?;
        let virtual_only = *labels.get(u, v) == REAL;
        let mut ri = Vec3::ZERO;
        let t = match sources {
            Some(src) => transfer.transfer_t_visiting(occluders, s, block, |sample| {
                ri += src.sample(s.x, s.n, sample, virtual_only);
            }),
            None => transfer.transfer_t(occluders, s, block),
        };
        let ri = sources.map_or(Vec3::ZERO, |src| src.finish(ri));
        Some([dot(&t, l), ri.x, ri.y, ri.z])
    });
    (
        both.map(|x| x[0]),
        both.map(|x| Vec3::new(x[1], x[2], x[3])),
    )
}

/// max(0, sh + direct) per pixel (`direct` absent: max(0, sh)); NaN stays NaN.
pub fn finish(sh: &Image<f32>, direct: Option<&Image<f32>>) -> Image<f32> {
    match direct {
        None => sh.map(|&r| if r.is_nan() { r } else { r.max(0.0) }),
        Some(d) => Image::from_fn(sh.width(), sh.height(), |u, v| {
            let (a, b) = (*sh.get(u, v), *d.get(u, v));
            if a.is_nan() {
                a
            } else {
                (a + if b.is_finite() { b } else { 0.0 }).max(0.0)
            }
        }),
    }
}
