//! Dominant-light readouts from the fitted light. The paper reads the direction from the band-1
//! coefficients; measured on one view of a diffuse scene that is off by 60°+, because band-2/3
//! energy the view cannot separate aliases into band 1. So besides `band1` there are:
//! - `peak`: where the reconstructed radiance l(ω) is largest;
//! - `directional_ambient`: one directional light of strength a toward ω plus constant ambient b,
//!   fitted through the same transfer (visibility included): Ic(x) ≈ T(x)·(a·Y(ω) + b·√(4π)·e₀),
//!   the best ω by residual. Its least squares needs only the normal equations (TᵀT, TᵀIc), so
//!   each candidate direction costs O(16²), not O(M).
use crate::solve::NormalEquations;
use arlight_core::sh::{basis, evaluate, ShCoeffs, COEFFS};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Which dominant-direction readout the estimate reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Readout {
    /// The paper's: the direction of the band-1 coefficients.
    Band1,
    /// The direction where the reconstructed radiance peaks.
    Peak,
    /// The best directional + ambient model through the transfer.
    #[default]
    DirectionalAmbient,
}

/// A dominant light: unit direction toward it (world) and its strength a (the SH of the light
/// is a·Y(ω): radiance × solid angle, times albedo — module [`crate::solve`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dominant {
    pub direction: Vec3,
    pub intensity: f32,
    /// Constant ambient radiance b of the same fit.
    pub ambient: f32,
}

/// √(4π): SH coefficient l₀ of a constant radiance of 1.
const AMBIENT_L0: f64 = 3.544_907_701_811_032;

/// The paper's readout: (l₁,₁, l₁,₋₁, l₁,₀) = (x, y, z) up to a positive factor.
pub fn band1_direction(l: &ShCoeffs) -> Option<Vec3> {
    Vec3::new(l[3], l[1], l[2]).try_normalize()
}

/// The direction among `candidates` (refined locally) where l(ω) is largest.
pub fn peak_direction(l: &ShCoeffs, candidates: &[Vec3]) -> Option<Vec3> {
    search(candidates, |d| Some(evaluate(l, d) as f64))
}

/// Least-squares a ≥ 0, b ≥ 0 of Ic ≈ a·T·Y(ω) + b·T·(√(4π)e₀) on luminance (channel 0), and the
/// sum of squared residuals; `None` when no positive directional term fits.
pub fn fit_directional_ambient(eq: &NormalEquations, omega: Vec3) -> Option<(f64, f64, f64)> {
    let y = basis(omega).map(f64::from);
    let gy: [f64; COEFFS] = std::array::from_fn(|i| eq.gram[i].iter().zip(&y).map(|(g, y)| g * y).sum());
    let sdd: f64 = gy.iter().zip(&y).map(|(a, b)| a * b).sum();
    let sda = AMBIENT_L0 * gy[0];
    let saa = AMBIENT_L0 * AMBIENT_L0 * eq.gram[0][0];
    let sdi: f64 = eq.rhs[0].iter().zip(&y).map(|(a, b)| a * b).sum();
    let sai = AMBIENT_L0 * eq.rhs[0][0];
    let sse = |a: f64, b: f64| {
        (eq.sq[0] - 2.0 * (a * sdi + b * sai) + a * a * sdd + 2.0 * a * b * sda + b * b * saa)
            .max(0.0)
    };
    let det = sdd * saa - sda * sda;
    let joint = (det > 1e-12 * sdd * saa).then(|| {
        (
            (sdi * saa - sai * sda) / det,
            (sai * sdd - sdi * sda) / det,
        )
    });
    let (a, b) = match joint {
        Some((a, b)) if a >= 0.0 && b >= 0.0 => (a, b),
        // The unconstrained optimum has b < 0 (or is degenerate): the best with b = 0.
        _ => ((sdd > 0.0).then(|| sdi / sdd)?, 0.0),
    };
    (a > 0.0 && a.is_finite()).then(|| (a, b, sse(a, b)))
}

/// The best directional + ambient model over `candidates`, refined locally.
pub fn directional_ambient(eq: &NormalEquations, candidates: &[Vec3]) -> Option<Dominant> {
    let score = |d| fit_directional_ambient(eq, d).map(|(_, _, sse)| -sse);
    let direction = search(candidates, score)?;
    let (a, b, _) = fit_directional_ambient(eq, direction)?;
    Some(Dominant {
        direction,
        intensity: a as f32,
        ambient: b as f32,
    })
}

/// The dominant light by `readout`; its strength from the directional + ambient fit along the
/// chosen direction (0 when none fits), so intensities compare across readouts.
pub fn dominant(
    readout: Readout,
    eq: &NormalEquations,
    l: &ShCoeffs,
    candidates: &[Vec3],
) -> Option<Dominant> {
    let direction = match readout {
        Readout::Band1 => band1_direction(l)?,
        Readout::Peak => peak_direction(l, candidates)?,
        Readout::DirectionalAmbient => return directional_ambient(eq, candidates),
    };
    let (a, b) = fit_directional_ambient(eq, direction).map_or((0.0, 0.0), |(a, b, _)| (a, b));
    Some(Dominant {
        direction,
        intensity: a as f32,
        ambient: b as f32,
    })
}

/// argmax of `score` over `candidates`, then a pattern search around it with halving steps from
/// the candidates' spacing down to 0.05°.
fn search(candidates: &[Vec3], score: impl Fn(Vec3) -> Option<f64>) -> Option<Vec3> {
    let (mut best, mut best_score) = candidates
        .iter()
        .filter_map(|&d| score(d).filter(|s| s.is_finite()).map(|s| (d, s)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let mut step = (4.0 * std::f32::consts::PI / candidates.len() as f32).sqrt();
    while step > 0.05f32.to_radians() {
        let (e1, e2) = best.any_orthonormal_pair();
        let moves = [e1, -e1, e2, -e2, e1 + e2, e1 - e2, -e1 + e2, -e1 - e2];
        let improved = moves
            .iter()
            .filter_map(|&m| {
                let d = (best + m * step).normalize();
                score(d).filter(|s| s.is_finite() && *s > best_score).map(|s| (d, s))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match improved {
            Some((d, s)) => (best, best_score) = (d, s),
            None => step *= 0.5,
        }
    }
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::sh::{fibonacci_sphere, irradiance_from_radiance};

    fn angle(a: Vec3, b: Vec3) -> f32 {
        a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// Unoccluded rows over all normals lit by a·Y(ω) + ambient.
    fn equations(light: Vec3, a: f32, ambient: f32) -> NormalEquations {
        let mut l = basis(light).map(|y| a * y);
        l[0] += ambient * AMBIENT_L0 as f32;
        let mut eq = NormalEquations::default();
        for n in fibonacci_sphere(400) {
            let t = irradiance_from_radiance(&basis(n));
            let ic: f32 = t.iter().zip(&l).map(|(a, b)| a * b).sum();
            eq.add_row(&t, [ic; 4]);
        }
        eq
    }

    #[test]
    fn all_readouts_find_a_directional_light_seen_from_all_sides() {
        let light = Vec3::new(-0.45, -0.45, 0.77).normalize();
        let eq = equations(light, 2.0, 0.1);
        let l = eq.solve(1e-6).unwrap().l[0];
        let candidates = fibonacci_sphere(1024);
        assert!(angle(band1_direction(&l).unwrap(), light) < 1.0);
        assert!(angle(peak_direction(&l, &candidates).unwrap(), light) < 1.0);
        let d = directional_ambient(&eq, &candidates).unwrap();
        assert!(angle(d.direction, light) < 0.2, "{}", angle(d.direction, light));
        assert!((d.intensity - 2.0).abs() < 0.01, "{}", d.intensity);
        assert!((d.ambient - 0.1).abs() < 0.01, "{}", d.ambient);
        let via = dominant(Readout::Peak, &eq, &l, &candidates).unwrap();
        assert!((via.intensity - 2.0).abs() < 0.05);
    }

    #[test]
    fn no_light_gives_no_direction() {
        let eq = equations(Vec3::Z, 0.0, 0.0);
        assert!(directional_ambient(&eq, &fibonacci_sphere(64)).is_none());
        assert!(band1_direction(&[0.0; COEFFS]).is_none());
        assert!(directional_ambient(&NormalEquations::default(), &fibonacci_sphere(64)).is_none());
    }
}
