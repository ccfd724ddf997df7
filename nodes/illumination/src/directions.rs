//! The sampling pattern of the radiance transfer (Section 5.1): N jittered directions ωj over the
//! sphere with their precomputed SH weights, the visibility threshold χ of eq 9 from their spherical
//! Delaunay triangulation Ψ, and the pseudo-random displacements along ωj, precomputed per 2×2
//! pixel block ("visibility sampling is improved by precomputing random offsets for an area of 2×2
//! pixels rather than a single one").
use crate::hull::{convex_hull, edges, HullError};
use crate::random::SplitMix64;
use arlight_core::sh::{basis, ShCoeffs};
use glam::Vec3;
use std::f32::consts::PI;

/// Pixels of one offset block per axis (the paper's 2×2).
pub const BLOCK: u32 = 2;
/// Shortest displacement, as a fraction of the sample radius: samples at x itself test nothing.
const MIN_FRACTION: f32 = 0.1;

/// Directions ωj (world frame), their SH weights, χ and the per-block displacements.
#[derive(Debug, Clone)]
pub struct SamplingPattern {
    omega: Vec<Vec3>,
    weights: Vec<ShCoeffs>,
    chi: f32,
    median_alpha: f32,
    triangles: usize,
    /// `BLOCK²` rows of N displacement fractions in (0, 1], row = (u mod 2) + 2·(v mod 2).
    offsets: Vec<Vec<f32>>,
}

impl SamplingPattern {
    /// `n` directions from `seed`: a spherical Fibonacci lattice whose points are jittered inside
    /// their cells (z within its stratum, azimuth by up to half a cell), so neighbouring directions
    /// stay apart while the pattern has no regular structure to alias with the scene.
    pub fn new(n: usize, seed: u64) -> Result<Self, HullError> {
        let mut rng = SplitMix64::new(seed);
        let golden = PI * (3.0 - 5f32.sqrt());
        let cell = (4.0 * PI / n.max(1) as f32).sqrt();
        let omega: Vec<Vec3> = (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f32 + rng.next_f32()) / n as f32;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let jitter = ((rng.next_f32() - 0.5) * cell / r.max(1e-3)).clamp(-PI, PI);
                let phi = golden * i as f32 + jitter;
                Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize()
            })
            .collect();
        let psi = convex_hull(&omega)?;
        let mut alpha: Vec<f32> = edges(&psi)
            .into_iter()
            .map(|(i, j)| omega[i].dot(omega[j]).clamp(-1.0, 1.0).acos())
            .collect();
        alpha.sort_unstable_by(f32::total_cmp);
        let median_alpha = median_of_sorted(&alpha);
        let solid_angle = 4.0 * PI / n as f32;
        let weights = omega
            .iter()
            .map(|&w| basis(w).map(|y| y * solid_angle))
            .collect();
        let offsets = (0..BLOCK * BLOCK)
            .map(|_| {
                (0..n)
                    .map(|_| MIN_FRACTION + (1.0 - MIN_FRACTION) * (1.0 - rng.next_f32()))
                    .collect()
            })
            .collect();
        Ok(Self {
            omega,
            weights,
            chi: chi_eq9(median_alpha),
            median_alpha,
            triangles: psi.len(),
            offsets,
        })
    }

    /// N.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// The unit directions ωj in the world frame.
    pub fn omega(&self) -> &[Vec3] {
        &self.omega
    }

    /// Y(ωj)·4π/N: the SH weights of each direction times the solid angle it stands for.
    pub fn weights(&self) -> &[ShCoeffs] {
        &self.weights
    }

    /// χ of eq 9.
    pub fn chi(&self) -> f32 {
        self.chi
    }

    /// median(αij ∈ Ψ) in radians.
    pub fn median_alpha(&self) -> f32 {
        self.median_alpha
    }

    /// Triangles of Ψ (2N − 4 when every direction is a hull vertex, as on a sphere).
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// The displacement fractions r_j / sample radius for a pixel at block position (u, v).
    pub fn offsets(&self, u: u32, v: u32) -> &[f32] {
        &self.offsets[((u % BLOCK) + BLOCK * (v % BLOCK)) as usize]
    }
}

/// Eq 9: χ = cos(median(αij ∈ Ψ)/2) — half the typical angle between neighbouring directions
/// (the Nyquist limit of the sampling).
pub fn chi_eq9(median_alpha: f32) -> f32 {
    (median_alpha / 2.0).cos()
}

fn median_of_sorted(v: &[f32]) -> f32 {
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Edge length of a regular triangular lattice with 4π/N steradians per vertex.
    fn lattice_edge(n: usize) -> f32 {
        (8.0 * PI / (3f32.sqrt() * n as f32)).sqrt()
    }

    #[test]
    fn chi_follows_the_triangulation_for_several_n() {
        for n in [16, 64, 128, 256] {
            let p = SamplingPattern::new(n, 1).unwrap();
            assert_eq!(p.triangle_count(), 2 * n - 4, "N = {n}");
            let ratio = p.median_alpha() / lattice_edge(n);
            assert!((0.8..1.2).contains(&ratio), "N = {n}: ratio {ratio}");
            let edge = lattice_edge(n);
            let chi = p.chi();
            assert!(
                chi > (0.6 * edge).cos() && chi < (0.4 * edge).cos(),
                "N = {n}: χ {chi}"
            );
        }
        // N = 64: neighbours ≈ 27° apart, χ = cos(≈13.6°) ≈ 0.972.
        let chi = SamplingPattern::new(64, 1).unwrap().chi();
        assert!((0.96..0.98).contains(&chi), "{chi}");
    }

    #[test]
    fn directions_are_unit_deterministic_and_cover_the_sphere() {
        let a = SamplingPattern::new(64, 9).unwrap();
        let b = SamplingPattern::new(64, 9).unwrap();
        assert_eq!(a.omega(), b.omega());
        assert!(a.omega().iter().all(|w| (w.length() - 1.0).abs() < 1e-5));
        let mean = a.omega().iter().sum::<Vec3>() / 64.0;
        assert!(mean.length() < 0.05, "{mean}");
        // The SH weights integrate the constant: Σ Y₀₀·4π/N = 4π·Y₀₀.
        let s: f32 = a.weights().iter().map(|w| w[0]).sum();
        assert!((s - 4.0 * PI * 0.282_094_8).abs() < 1e-4);
        assert_ne!(a.omega(), SamplingPattern::new(64, 10).unwrap().omega());
    }

    #[test]
    fn offsets_differ_inside_a_block_and_repeat_across_blocks() {
        let p = SamplingPattern::new(32, 3).unwrap();
        assert_ne!(p.offsets(0, 0), p.offsets(1, 0));
        assert_ne!(p.offsets(0, 0), p.offsets(0, 1));
        assert_eq!(p.offsets(0, 0), p.offsets(2, 4));
        assert!(p
            .offsets(1, 1)
            .iter()
            .all(|&f| (MIN_FRACTION..=1.0).contains(&f)));
    }
}
