//! One-bounce indirect light (Section 5.3, eqs 10–12): a sample yj found blocked by a surface
//! point sj makes sj a small diffuse emitter toward x.
//!
//! Eq 10 as implemented, in the units of Rd = T·l (the intensity of a real surface of the
//! reference albedo A_r, module [`crate::config`]):
//!
//!   Ri(x) = (A_r/π) Σj (1 − K(x, ωj)) Is(sj) max(0, n(x)·tj) ΔΩj,   ΔΩj = 4π/N,
//!
//! with tj = (sj − x)/|sj − x| and Is(sj) the source's intensity in image units: for a real
//! surface the camera sees, Ic there (what it really sends, shadows, colour and its own bounce
//! light included); otherwise the paper's model, a surface of albedo A(sj) lit by the dominant
//! light without a further visibility test, (A(sj)/A_r)·I_D·max(0, n(sj)·LD) (I_D the
//! estimate's dominant intensity, SH a·Y(LD), so I_D·max(0, n·LD) is the direct intensity of an
//! A_r surface). ΔΩj is the solid angle of direction j, the same the transfer T of eqs 6–8
//! weights that direction's light with: the bounce light replaces exactly the light the source
//! blocks, so a point enclosed by surfaces of intensity Is gets what they send, A_r·Is. The area
//! form of eq 11's "form factor" (SSDO's patch ΔA = 2πr²/N over |x − sj|², Ritschel et al.
//! 2009) is not: sources farther than the sample radius's patch spacing got less than the
//! solid angle they block, a virtual sphere's shadowed half a third of the light the table
//! sends it.
//!
//! Signs: light travels from sj to x, so x must face sj (n(x)·tj > 0) and sj must face x
//! (n(sj)·(−tj) > 0). Eq 12 as printed, G = max(0, sgn(n(x)·(−tj))), would pass only when x faces
//! away from sj, where eq 11's first factor is negative; we read G as "sj faces x" (Fig. 5b: "s1
//! faces away from x and hence does not reflect light") and clamp both cosines.
use crate::raster::REAL;
use arlight_core::image::srgb_to_linear;
use arlight_core::{GBuffer, Image};
use arlight_illumination::bounce::source_weight;
use arlight_illumination::{Occluder, SampleVisit};
use glam::{Affine3A, Vec3};

/// What the indirect light of one frame reads about the sources sj.
#[derive(Clone, Copy)]
pub struct Sources<'a> {
    /// G′ (view 0) and the auxiliary buffers with the virtual objects, in the order of the
    /// occluders the samples were tested against.
    pub views: &'a [GBuffer],
    /// Per view: its `t_world_view` as an affine map (normals into the world).
    pub world_from_view: &'a [Affine3A],
    /// Per view: the object seen at each pixel, [`REAL`] for real geometry.
    /// `None`: real geometry only (Gr alone).
    pub labels: Option<&'a [Image<u16>]>,
    /// Albedo of each virtual object.
    pub albedo: &'a [Vec3],
    /// Ic of the camera view.
    pub color: &'a Image<[u8; 3]>,
    /// The dominant light: unit direction toward it and intensity I_D.
    pub toward_light: Vec3,
    pub intensity: f32,
    /// A_r.
    pub reference_albedo: f32,
    /// 4π/N.
    pub solid_angle: f32,
}

impl Sources<'_> {
    /// The contribution of one sample to Ri(x) for the surface (x, n): (A_r/π)·Is·cos·ΔΩ·(1 − K)
    /// with Is the source's intensity in image units — what the camera records of it where it
    /// is a real surface the camera sees (its shadows, colour and own bounce light included,
    /// which the model below would have to guess), else (A(sj)/A_r)·I_D·max(0, n(sj)·LD), eq 10's
    /// source lit by the dominant light. Zero unless a source blocks the sample, and with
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
        let label = self.label(&occ);
        if virtual_only && label == REAL {
            return Vec3::ZERO;
        }
        let n_s = self.world_from_view[occ.view].transform_vector3(*view.normals.get(u, v));
        let Some(n_s) = n_s.try_normalize() else {
            return Vec3::ZERO;
        };
        let Some(weight) = source_weight(
            (x, n),
            (occ.s, n_s),
            blocked,
            self.solid_angle,
            self.reference_albedo,
        ) else {
            return Vec3::ZERO;
        };
        let intensity = if label == REAL && occ.view == 0 {
            Vec3::from(self.color.get(u, v).map(srgb_to_linear))
        } else {
            let lit = n_s.dot(self.toward_light);
            if lit <= 0.0 {
                return Vec3::ZERO;
            }
            let albedo = if label != REAL {
                self.albedo[label as usize]
            } else {
                Vec3::splat(self.reference_albedo)
            };
            albedo / self.reference_albedo * (self.intensity * lit)
        };
        intensity * weight
    }

    /// Whether `occ` is a virtual surface.
    pub fn is_virtual(&self, occ: &Occluder) -> bool {
        self.label(occ) != REAL
    }

    #[inline]
    fn label(&self, occ: &Occluder) -> u16 {
        self.labels
            .map_or(REAL, |l| *l[occ.view].get(occ.pixel.0, occ.pixel.1))
    }
}

/// A real pixel's albedo relative to A_r, Ic/Rd per channel, in [0, 1]; 1 (the reference)
/// where Rd is not positive and finite.
///
/// Above 1 the image alone cannot tell a brighter surface from light that Rd = T·l does not
/// hold — the real surfaces' bounce light between each other, which no term of Rd carries
/// under the true light and the fit's ambient terms carry only on average. Taken as albedo,
/// that light would be scaled with the direct light a virtual object blocks: the umbra of a
/// virtual sphere on a table lit by a side lamp came out at a third of the path tracer's
/// (0.02 against 0.065 linear). So a pixel brighter than the model keeps the reference albedo
/// and the excess is light the object does not take away.
#[inline]
pub fn relative_albedo(ic_linear: Vec3, rd: f32) -> Vec3 {
    if rd.is_finite() && rd > 1e-4 {
        (ic_linear / rd).clamp(Vec3::ZERO, Vec3::ONE)
    } else {
        Vec3::ONE
    }
}
