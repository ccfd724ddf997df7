//! One-bounce indirect light (Section 5.3, eqs 10–12): a sample yj found blocked by a surface
//! point sj makes sj a small diffuse emitter lit by the dominant light LD (without a further
//! visibility test, as in the paper), colored by its albedo A(sj).
//!
//! Eq 10 as implemented, in the units of Rd = T·l (the intensity of a real surface of the
//! reference albedo A_r, module [`crate::config`]):
//!
//!   Ri(x) = (1/π) Σj (1 − K(x, ωj)) A(sj) I_D max(0, n(sj)·LD) max(0, n(x)·tj) ΔΩj,
//!   ΔΩj = min(ΔA·max(0, n(sj)·(−tj))/|x − sj|², 4π/N),
//!
//! with I_D the estimate's dominant intensity (SH a·Y(LD), so I_D·max(0, n·LD) is the direct
//! intensity of an A_r surface) and tj = (sj − x)/|sj − x|. The area form of eq 11's "form factor"
//! F = (n(x)·tj)(n(sj)·(−tj))/(π|x − sj|²) needs the patch area ΔA that sample j stands for, which
//! the paper leaves implicit; we take SSDO's ΔA = π r²/N_hemisphere (Ritschel et al. 2009) with
//! N/2 directions per hemisphere, ΔA = 2π r²/N, and cap the solid angle of one patch at its
//! direction's 4π/N so a contact point cannot emit without bound.
//!
//! Signs: light travels from sj to x, so x must face sj (n(x)·tj > 0) and sj must face x
//! (n(sj)·(−tj) > 0). Eq 12 as printed, G = max(0, sgn(n(x)·(−tj))), would pass only when x faces
//! away from sj, where eq 11's first factor is negative; we read G as "sj faces x" (Fig. 5b: "s1
//! faces away from x and hence does not reflect light") and clamp both cosines.
use crate::raster::REAL;
use arlight_core::image::srgb_to_linear;
use arlight_core::{GBuffer, Image};
use arlight_illumination::SampleVisit;
use glam::{Affine3A, Vec3};
use std::f32::consts::PI;

/// What the indirect light of one frame reads about the sources sj.
#[derive(Clone, Copy)]
pub struct Sources<'a> {
    /// G′ (view 0) and the auxiliary buffers with the virtual objects, in the order of the
    /// occluders the samples were tested against.
    pub views: &'a [GBuffer],
    /// Per view: its `t_world_view` as an affine map (normals into the world).
    pub world_from_view: &'a [Affine3A],
    /// Per view: the object seen at each pixel, [`REAL`] for real geometry.
    pub labels: &'a [Image<u16>],
    /// Albedo of each virtual object.
    pub albedo: &'a [Vec3],
    /// Rd of the camera view (real albedo estimate Ic/Rd of real sources seen by the camera).
    pub rd: &'a Image<f32>,
    /// Ic of the camera view.
    pub color: &'a Image<[u8; 3]>,
    /// The dominant light: unit direction toward it and intensity I_D.
    pub toward_light: Vec3,
    pub intensity: f32,
    /// A_r.
    pub reference_albedo: f32,
    /// ΔA = 2π r²/N.
    pub patch_area: f32,
    /// 4π/N.
    pub solid_angle: f32,
}

impl Sources<'_> {
    /// The contribution of one sample to Ri(x) for the surface (x, n), without the 1/π and I_D
    /// factors ([`Self::finish`] applies them); zero unless a source blocks it, and with
    /// `virtual_only` unless that source is virtual geometry.
    #[inline]
    pub fn sample(&self, x: Vec3, n: Vec3, sample: &SampleVisit, virtual_only: bool) -> Vec3 {
        let Some(occ) = sample.occluder else {
            return Vec3::ZERO;
        };
        let blocked = 1.0 - sample.k;
        if blocked <= 0.0 {
            return Vec3::ZERO;
        }
        let (view, (u, v)) = (&self.views[occ.view], occ.pixel);
        let label = *self.labels[occ.view].get(u, v);
        if virtual_only && label == REAL {
            return Vec3::ZERO;
        }
        let n_s = self.world_from_view[occ.view].transform_vector3(*view.normals.get(u, v));
        let Some(n_s) = n_s.try_normalize() else {
            return Vec3::ZERO;
        };
        let d = occ.s - x;
        let r2 = d.length_squared();
        let Some(t) = d.try_normalize() else {
            return Vec3::ZERO;
        };
        let (cos_x, cos_s, lit) = (n.dot(t), -n_s.dot(t), n_s.dot(self.toward_light));
        if cos_x <= 0.0 || cos_s <= 0.0 || lit <= 0.0 {
            return Vec3::ZERO;
        }
        let omega = (self.patch_area * cos_s / r2).min(self.solid_angle);
        let albedo = if label != REAL {
            self.albedo[label as usize]
        } else if occ.view == 0 {
            self.real_albedo(u, v)
        } else {
            Vec3::splat(self.reference_albedo)
        };
        albedo * (blocked * lit * cos_x * omega)
    }

    /// Σ of [`Self::sample`] → Ri(x).
    #[inline]
    pub fn finish(&self, sum: Vec3) -> Vec3 {
        sum * (self.intensity / PI)
    }

    /// The albedo of a real camera pixel, A_r·Ic/Rd per channel in [0, 1] (A_r where Rd is 0).
    pub fn real_albedo(&self, u: u32, v: u32) -> Vec3 {
        let rd = *self.rd.get(u, v);
        let ic = Vec3::from(self.color.get(u, v).map(srgb_to_linear));
        relative_albedo(ic, rd, self.reference_albedo) * self.reference_albedo
    }
}

/// A real pixel's albedo relative to A_r, Ic/Rd per channel, in [0, 1/A_r]; 1 (the reference)
/// where Rd is not positive and finite.
#[inline]
pub fn relative_albedo(ic_linear: Vec3, rd: f32, reference_albedo: f32) -> Vec3 {
    if rd.is_finite() && rd > 1e-4 {
        (ic_linear / rd).clamp(Vec3::ZERO, Vec3::splat(1.0 / reference_albedo))
    } else {
        Vec3::ONE
    }
}
