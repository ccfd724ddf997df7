//! Differential rendering into the camera image (Section 5.4, eqs 13–15), in linear light: Ic is
//! decoded from sRGB, combined, and encoded back.
//!
//! - Real pixels: Id from Rd, R′d and Ic ([`crate::tonemap`]: eq 13's Ic·(1 + T(R′d) − T(Rd))
//!   or Ic + ρ·(R′d − Rd)), plus
//!   Ii = ρ(x)·R′i (eqs 14–15) with ρ(x) = Ic/Rd the pixel's albedo relative to A_r
//!   ([`crate::indirect::relative_albedo`]), since R′i is the intensity an A_r surface would get.
//! - Virtual pixels: (A_v/A_r)·(R′d + R′i) — the intensity of a surface of albedo A_v under the
//!   fitted A_r·l, in Ic's own linear units, so it is encoded like Ic (clipped to [0, 1], sRGB)
//!   and not tone mapped: l was fitted to this camera's exposure, and a tone map would make the
//!   object disagree with the real surfaces beside it.
//! - A pixel whose factor is exactly 1 and whose Ii is exactly 0 keeps its camera value bit for
//!   bit (with no virtual object the composite is the camera image).
use crate::indirect::relative_albedo;
use crate::raster::REAL;
use crate::tonemap::ToneMapper;
use arlight_core::image::{linear_to_srgb8, srgb_to_linear};
use arlight_core::{ColorImage, Image};
use glam::Vec3;
use rayon::prelude::*;

/// The per-pixel inputs of the combination, all of the camera's size.
pub struct Buffers<'a> {
    pub color: &'a ColorImage,
    /// Object label of each pixel of G′ ([`REAL`] = the real surface is visible).
    pub labels: &'a Image<u16>,
    pub rd: &'a Image<f32>,
    pub rd_prime: &'a Image<f32>,
    pub ri_prime: &'a Image<Vec3>,
    pub albedo: &'a [Vec3],
    pub reference_albedo: f32,
}

/// The final image Ifinal = Id + Ii and the differential buffer Id/Ic − 1 (of the channels' sum;
/// 0 on virtual pixels and where there is no surface).
pub fn combine(b: &Buffers, tone: &ToneMapper) -> (ColorImage, Image<f32>) {
    let (w, h) = (b.color.width(), b.color.height());
    let n = w as usize * h as usize;
    let mut image = vec![[0u8; 3]; n];
    let mut shadow = vec![0f32; n];
    image
        .par_iter_mut()
        .zip(shadow.par_iter_mut())
        .enumerate()
        .for_each(|(i, (out, delta))| {
            let ic = b.color.as_slice()[i];
            let rd_prime = b.rd_prime.as_slice()[i];
            let ri = b.ri_prime.as_slice()[i];
            let ri = if ri.is_finite() { ri } else { Vec3::ZERO };
            let label = b.labels.as_slice()[i];
            if label != REAL {
                let a = b.albedo[label as usize] / b.reference_albedo;
                let r = if rd_prime.is_finite() { rd_prime } else { 0.0 };
                *out = encode(a * (Vec3::splat(r) + ri));
                return;
            }
            let rd = b.rd.as_slice()[i];
            if !ToneMapper::changes(rd, rd_prime) && ri == Vec3::ZERO {
                *out = ic;
                return;
            }
            let linear = Vec3::from(ic.map(srgb_to_linear));
            let rho = relative_albedo(linear, rd);
            let id = tone.apply(linear, rho, rd, rd_prime);
            let sum = linear.element_sum();
            if sum > 0.0 {
                *delta = id.element_sum() / sum - 1.0;
            }
            *out = encode(id + rho * ri);
        });
    (
        Image::from_vec(w, h, image).expect("sized from the camera image"),
        Image::from_vec(w, h, shadow).expect("sized from the camera image"),
    )
}

#[inline]
fn encode(linear: Vec3) -> [u8; 3] {
    let l = if linear.is_finite() {
        linear
    } else {
        Vec3::ZERO
    };
    [
        linear_to_srgb8(l.x),
        linear_to_srgb8(l.y),
        linear_to_srgb8(l.z),
    ]
}
