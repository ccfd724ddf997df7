//! Radiance transfer (Section 5.1, eqs 6–7): for a surface point x with normal n,
//! Rd(x) = A(x) Σj K(x, ωj) L(ωj) (ωj·n) dωj. With L in SH, L(ω) = Σz l(z) Yz(ω), this is
//! Rd(x) = A(x) Σz T(x, z) l(z) with the per-pixel transfer vector
//! T(x, z) = Σj K(x, ωj) max(0, ωj·n) Yz(ωj) 4π/N, the 16 floats this module computes. The albedo
//! A is left to the light solve ([`crate::solve`]), which fits A·l. Everything is in the world
//! frame (points and normals rotated by Gr's `t_world_view`), so l is the world's light.
use crate::directions::SamplingPattern;
use crate::visibility::{Occluder, Occluders, OcclusionView, VisibilityMode};
use arlight_core::sh::{basis, irradiance_from_radiance, ShCoeffs, COEFFS};
use arlight_core::{GBuffer, Image};
use glam::{Affine3A, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tracing::info_span;

/// Which pixels get a transfer vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TransferMode {
    /// Every pixel of Gr.
    #[default]
    Full,
    /// One pixel per 4×4 block, the paper's OursFast (the compositor upsamples).
    Fast,
}

impl TransferMode {
    /// Gr pixels per transfer sample along each axis.
    pub fn stride(self) -> u32 {
        match self {
            TransferMode::Full => 1,
            TransferMode::Fast => 4,
        }
    }

    /// Size of the transfer grid for a `width × height` Gr.
    pub fn grid_size(self, width: u32, height: u32) -> (u32, u32) {
        let s = self.stride();
        (width.div_ceil(s), height.div_ceil(s))
    }

    /// The Gr pixel that grid cell (i, j) samples: the cell's centre-most pixel, inside Gr.
    pub fn grid_pixel(self, i: u32, j: u32, width: u32, height: u32) -> (u32, u32) {
        let s = self.stride();
        let centre = s / 2 - (s > 1) as u32;
        (
            (i * s + centre).min(width.saturating_sub(1)),
            (j * s + centre).min(height.saturating_sub(1)),
        )
    }
}

/// A grid of transfer vectors T(x); NaN where the sampled pixel has no surface.
pub type TransferImage = Image<ShCoeffs>;

/// The transfer computation: sampling pattern, sample radius, depth bias and visibility mode.
#[derive(Debug, Clone)]
pub struct RadianceTransfer {
    pattern: SamplingPattern,
    sample_radius: f32,
    bias: f32,
    visibility: VisibilityMode,
}

/// One sample of [`RadianceTransfer::visit_samples`].
#[derive(Debug, Clone, Copy)]
pub struct SampleVisit<'a> {
    /// ωj (world frame).
    pub omega: Vec3,
    /// The sample point yj = x + r·fj·ωj.
    pub y: Vec3,
    /// Y(ωj)·4π/N.
    pub weight: &'a ShCoeffs,
    /// ωj·n(x) > 0.
    pub cosine: f32,
    /// K(x, ωj) of eq 8 (1 = unblocked).
    pub k: f32,
    /// The surface sj that blocks yj, when one does.
    pub occluder: Option<Occluder>,
}

/// A Gr pixel's surface point x and unit normal n in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    pub x: Vec3,
    pub n: Vec3,
}

impl RadianceTransfer {
    /// `sample_radius`: largest displacement |yj − x| in metres; `bias`: depth (metres) by which
    /// sj must be in front of yj to count as an occluder.
    pub fn new(
        pattern: SamplingPattern,
        sample_radius: f32,
        bias: f32,
        visibility: VisibilityMode,
    ) -> Self {
        Self {
            pattern,
            sample_radius,
            bias,
            visibility,
        }
    }

    pub fn pattern(&self) -> &SamplingPattern {
        &self.pattern
    }

    /// The buffers of one frame: Gr, then `aux` (each used through its own projection and pose).
    pub fn occluders<'a>(&self, gr: &'a GBuffer, aux: &'a [GBuffer]) -> Occluders<'a> {
        let views = std::iter::once(gr).chain(aux).map(OcclusionView::new);
        Occluders::new(
            views.collect(),
            self.visibility,
            self.pattern.chi(),
            self.bias,
        )
    }

    /// T(x) of eqs 6–7 for surface `s`, with the displacements of block position `block`.
    ///
    /// Evaluated as Σj K·cos·Y·dω = ∫ max(0, ω·n) Y dω − Σj (1 − K)·cos·Y·dω: the unoccluded
    /// clamped cosine has an exact SH projection (Â_b·Y(n) per band b, Ramamoorthi & Hanrahan),
    /// so only the blocked part is left to the N-direction quadrature. An open surface then gets
    /// its exact transfer instead of a 30-direction estimate of it, whose band-2 error otherwise
    /// biases the light's elevation; and unblocked directions cost no SH arithmetic.
    pub fn transfer_t(&self, occluders: &Occluders, s: Surface, block: (u32, u32)) -> ShCoeffs {
        self.transfer_t_visiting(occluders, s, block, |_| {})
    }

    /// [`Self::transfer_t`], handing every sample to `visit` as well, so a caller that needs
    /// more from the same samples (the compositor's indirect light, eqs 10–12) walks them once.
    pub fn transfer_t_visiting(
        &self,
        occluders: &Occluders,
        s: Surface,
        block: (u32, u32),
        mut visit: impl FnMut(&SampleVisit),
    ) -> ShCoeffs {
        let mut t = irradiance_from_radiance(&basis(s.n));
        self.visit_samples(occluders, s, block, |sample| {
            let blocked = 1.0 - sample.k;
            if blocked > 0.0 {
                for (tz, yz) in t.iter_mut().zip(sample.weight) {
                    *tz -= blocked * sample.cosine * yz;
                }
            }
            visit(&sample);
        });
        t
    }

    /// The SSDO sample loop of eqs 6–8 for surface `s`: every direction ωj above the surface
    /// (ωj·n > 0), its sample point yj = x + r·fj·ωj with the displacements of block position
    /// `block`, and the visibility K(x, ωj) with the occluder sj it came from. [`Self::transfer_t`]
    /// sums these into T(x); the compositor's indirect light (eqs 10–12) sums them differently.
    #[inline]
    pub fn visit_samples(
        &self,
        occluders: &Occluders,
        s: Surface,
        block: (u32, u32),
        mut visit: impl FnMut(SampleVisit),
    ) {
        let offsets = self.pattern.offsets(block.0, block.1);
        let directions = self.pattern.omega().iter().zip(self.pattern.weights());
        for ((&omega, weight), &fraction) in directions.zip(offsets) {
            let cosine = omega.dot(s.n);
            if cosine <= 0.0 {
                continue;
            }
            let y = s.x + omega * (self.sample_radius * fraction);
            let (k, occluder) = occluders.occlusion(s.x, y, omega);
            visit(SampleVisit {
                omega,
                y,
                weight,
                cosine,
                k,
                occluder,
            });
        }
    }

    /// Largest displacement |yj − x| in metres.
    pub fn sample_radius(&self) -> f32 {
        self.sample_radius
    }

    /// T on `mode`'s grid over the whole of Gr (for the compositor and the benchmark).
    pub fn transfer_image(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
        mode: TransferMode,
    ) -> TransferImage {
        let _span = info_span!("radiance_transfer", ?mode).entered();
        let (w, h) = (gr.depth.width(), gr.depth.height());
        let (gw, gh) = mode.grid_size(w, h);
        let occluders = self.occluders(gr, aux);
        let world_from_view = gr.t_world_view.to_affine();
        let mut out = Image::filled(gw, gh, [f32::NAN; COEFFS]);
        if gw == 0 {
            return out;
        }
        out.as_mut_slice()
            .par_chunks_mut(gw as usize)
            .enumerate()
            .for_each(|(j, row)| {
                for (i, t) in row.iter_mut().enumerate() {
                    let (i, j) = (i as u32, j as u32);
                    let (u, v) = mode.grid_pixel(i, j, w, h);
                    if let Some(s) = surface(gr, &world_from_view, u, v) {
                        *t = self.transfer_t(&occluders, s, (i, j));
                    }
                }
            });
        out
    }

    /// T at chosen grid cells of `mode` (the light estimate's samples); a cell without a surface
    /// gets zeros — callers pick cells that have one.
    pub fn transfer_at(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
        mode: TransferMode,
        cells: &[(u32, u32)],
    ) -> Vec<ShCoeffs> {
        let _span = info_span!("radiance_transfer_samples", n = cells.len()).entered();
        let (w, h) = (gr.depth.width(), gr.depth.height());
        let occluders = self.occluders(gr, aux);
        let world_from_view = gr.t_world_view.to_affine();
        cells
            .par_iter()
            .map(|&(i, j)| {
                let (u, v) = mode.grid_pixel(i, j, w, h);
                surface(gr, &world_from_view, u, v)
                    .map_or([0.0; COEFFS], |s| self.transfer_t(&occluders, s, (i, j)))
            })
            .collect()
    }
}

/// The world-frame surface of Gr pixel (u, v), `None` without a finite depth and unit normal.
#[inline]
pub fn surface(gr: &GBuffer, world_from_view: &Affine3A, u: u32, v: u32) -> Option<Surface> {
    let z = *gr.depth.get(u, v);
    let n = *gr.normals.get(u, v);
    if !(z.is_finite() && z > 0.0 && n.is_finite()) {
        return None;
    }
    let x = gr.projection.unproject(u as f32, v as f32, z);
    Some(Surface {
        x: world_from_view.transform_point3(x),
        n: world_from_view.transform_vector3(n).try_normalize()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_of_fast_mode_covers_gr() {
        let m = TransferMode::Fast;
        assert_eq!(m.grid_size(640, 480), (160, 120));
        assert_eq!(m.grid_size(10, 5), (3, 2));
        assert_eq!(m.grid_pixel(0, 0, 640, 480), (1, 1));
        assert_eq!(m.grid_pixel(2, 1, 10, 5), (9, 4));
        assert_eq!(TransferMode::Full.grid_pixel(7, 3, 640, 480), (7, 3));
    }

    #[test]
    fn unoccluded_transfer_is_the_clamped_cosine() {
        // Without occluders T(x)·l is the irradiance: for any light, T·l ≈ E(n).
        let pattern = SamplingPattern::new(512, 5).unwrap();
        let rt = RadianceTransfer::new(pattern, 0.2, 0.01, VisibilityMode::Continuous);
        let occ = Occluders::new(vec![], VisibilityMode::Continuous, 0.97, 0.01);
        let n = Vec3::new(0.3, -0.2, 0.9).normalize();
        let t = rt.transfer_t(&occ, Surface { x: Vec3::ZERO, n }, (0, 0));
        let light = basis(Vec3::new(0.0, 0.6, 0.8));
        let e: f32 = irradiance_from_radiance(&light)
            .iter()
            .zip(basis(n))
            .map(|(a, b)| a * b)
            .sum();
        let ours: f32 = t.iter().zip(&light).map(|(a, b)| a * b).sum();
        assert!((ours - e).abs() < 0.06 * e.abs().max(0.5), "{ours} vs {e}");
        // Band 0: ∫ max(0, cos) Y₀₀ = π·Y₀₀.
        assert!(
            (t[0] - std::f32::consts::PI * 0.282_094_8).abs() < 0.03,
            "{}",
            t[0]
        );
    }
}
