//! The fit's rows grouped by world normal, so the directional + ambient model can use the exact
//! clamped cosine instead of its band-limited SH (module [`crate::readout`]).
//!
//! Why: the transfer T holds bands 0–3, so T(x)·Y(ω) for an open surface is the clamped cosine
//! truncated after band 2 (band 3 is zero): ¼ + c/2 + 5/32·(3c² − 1) at c = n·ω — 0.094 at
//! the terminator instead of 0, 1.0625 facing the light, −0.04 at 120°. A lamp to the side of
//! the view lights most visible surfaces near their terminator, where that error is a tenth of
//! the light's strength, and the best-fitting direction turns toward the camera to absorb it
//! (the side-lamp azimuth bias of the README's accuracy tables). The exact cosine is
//! T(x)·Y(ω) + C(n·ω) with the remainder C(c) = max(0, c) − (¼ + c/2 + 5/32·(3c² − 1)): exact for
//! an unoccluded surface, and for an occluded one the blocked part stays the transfer's.
//!
//! C depends on each row's normal, which the 16×16 normal equations have forgotten; these bins
//! keep per normal bin (equal-area, ≈ 6° wide) the sums the correction needs — Σw, Σw·n, Σw·T and
//! Σw·Ic — all linear in the rows, so they add across frames and decay with the temporal filter
//! like the normal equations do. A bin's rows share the C of its mean normal.
use arlight_core::sh::{ShCoeffs, COEFFS};
use glam::{DVec3, Vec3};

/// Bands of equal height in z (so of equal area) …
const Z_BANDS: usize = 24;
/// … times sectors in azimuth.
const SECTORS: usize = 48;

/// C(c) = max(0, c) − (¼ + c/2 + 5/32·(3c² − 1)): what the band-limited clamped cosine of T
/// misses at c = n·ω.
pub fn cosine_remainder(c: f64) -> f64 {
    c.max(0.0) - (0.25 + 0.5 * c + 5.0 / 32.0 * (3.0 * c * c - 1.0))
}

/// One bin's weighted sums.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Bin {
    w: f64,
    wn: DVec3,
    wt: [f64; COEFFS],
    wi: f64,
}

/// The per-normal sums of a set of rows (luminance channel only: the directional fit's).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NormalBins {
    /// Empty until the first row (most equations in tests never get one).
    bins: Vec<Bin>,
}

/// For a direction ω, the correction's contributions to the directional column of the fit:
/// u = Σ C·w·T (its inner products with the transfer side), Σ w·C² and Σ C·w·Ic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remainder {
    pub t: [f64; COEFFS],
    pub square: f64,
    pub intensity: f64,
}

impl NormalBins {
    /// Adds one row: world normal `n` (unit), transfer `t`, luminance `ic`, weight `w`.
    pub fn add(&mut self, n: Vec3, t: &ShCoeffs, ic: f32, w: f32) {
        if !(n.is_finite() && w > 0.0) {
            return;
        }
        if self.bins.is_empty() {
            self.bins = vec![Bin::default(); Z_BANDS * SECTORS];
        }
        let w = w as f64;
        let bin = &mut self.bins[index(n)];
        bin.w += w;
        bin.wn += n.as_dvec3() * w;
        for (a, &b) in bin.wt.iter_mut().zip(t) {
            *a += w * b as f64;
        }
        bin.wi += w * ic as f64;
    }

    /// `self = factor·self + other` (the temporal filter's forgetting).
    pub fn decay_and_add(&mut self, factor: f64, other: &Self) {
        if other.bins.is_empty() {
            for b in &mut self.bins {
                scale(b, factor);
            }
            return;
        }
        if self.bins.is_empty() {
            self.bins = vec![Bin::default(); Z_BANDS * SECTORS];
        }
        for (a, b) in self.bins.iter_mut().zip(&other.bins) {
            scale(a, factor);
            a.w += b.w;
            a.wn += b.wn;
            for (x, y) in a.wt.iter_mut().zip(&b.wt) {
                *x += y;
            }
            a.wi += b.wi;
        }
    }

    /// The exact-cosine correction toward `omega` (unit, world); zeros without rows.
    pub fn remainder(&self, omega: Vec3) -> Remainder {
        let omega = omega.as_dvec3();
        let mut r = Remainder {
            t: [0.0; COEFFS],
            square: 0.0,
            intensity: 0.0,
        };
        for b in self.bins.iter().filter(|b| b.w > 0.0) {
            let Some(m) = b.wn.try_normalize() else {
                continue;
            };
            let c = cosine_remainder(m.dot(omega));
            for (a, &t) in r.t.iter_mut().zip(&b.wt) {
                *a += c * t;
            }
            r.square += b.w * c * c;
            r.intensity += c * b.wi;
        }
        r
    }
}

fn scale(b: &mut Bin, factor: f64) {
    b.w *= factor;
    b.wn *= factor;
    for x in &mut b.wt {
        *x *= factor;
    }
    b.wi *= factor;
}

/// The equal-area bin of unit vector `n`.
fn index(n: Vec3) -> usize {
    let band = (((n.z + 1.0) * 0.5 * Z_BANDS as f32) as usize).min(Z_BANDS - 1);
    let phi = n.y.atan2(n.x) + std::f32::consts::PI;
    let sector = ((phi / std::f32::consts::TAU * SECTORS as f32) as usize).min(SECTORS - 1);
    band * SECTORS + sector
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::sh::{basis, fibonacci_sphere, irradiance_from_radiance};

    #[test]
    fn band_limited_cosine_plus_remainder_is_the_clamped_cosine() {
        let omega = Vec3::new(0.3, -0.4, 0.866).normalize();
        let y = basis(omega);
        for n in fibonacci_sphere(200) {
            let t = irradiance_from_radiance(&basis(n));
            let limited: f64 = t.iter().zip(&y).map(|(a, b)| (a * b) as f64).sum();
            let c = n.dot(omega) as f64;
            let exact = limited + cosine_remainder(c);
            assert!((exact - c.max(0.0)).abs() < 1e-5, "n·ω {c}: {exact}");
        }
        assert!((cosine_remainder(0.0) + 0.09375).abs() < 1e-12);
    }

    #[test]
    fn bins_sum_rows_and_decay_like_the_normal_equations() {
        let mut a = NormalBins::default();
        let t = [1.0; COEFFS];
        a.add(Vec3::Z, &t, 0.5, 2.0);
        a.add(Vec3::Z, &t, 0.7, 1.0);
        a.add(Vec3::NAN, &t, 0.7, 1.0);
        let r = a.remainder(Vec3::Z);
        let c = cosine_remainder(1.0);
        assert!((r.square - 3.0 * c * c).abs() < 1e-12);
        assert!((r.intensity - c * 1.7).abs() < 1e-6);
        assert!((r.t[5] - c * 3.0).abs() < 1e-12);
        let mut b = NormalBins::default();
        b.decay_and_add(0.5, &a);
        b.decay_and_add(0.5, &NormalBins::default());
        assert!((b.remainder(Vec3::Z).square - 1.5 * c * c).abs() < 1e-12);
        assert!(NormalBins::default().remainder(Vec3::X).square == 0.0);
    }

    #[test]
    fn opposite_normals_fall_in_different_bins() {
        for n in fibonacci_sphere(64) {
            assert_ne!(index(n), index(-n), "{n}");
            assert!(index(n) < Z_BANDS * SECTORS);
        }
    }
}
