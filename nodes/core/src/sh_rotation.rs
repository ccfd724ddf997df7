//! Rotating SH coefficients, so a light estimated in the world frame can be handed over in any
//! other frame (a camera's, a robot's) without re-fitting: the coefficients of the function
//! g(d) = f(Rᵀ d), i.e. f turned by R (a lobe toward a ends up toward R a).
//!
//! Each band l spans a rotation-invariant space, so the band's rotated coefficients solve, exactly,
//! Σ_m c′_lm Y_lm(d_i) = Σ_m c_lm Y_lm(Rᵀ d_i) at any directions d_i that make the system full rank;
//! a least-squares solve (nalgebra's SVD) over 32 well-spread directions keeps it well conditioned.
//! Simpler to trust than the recursive Wigner-D formulas, and 16 coefficients cost nothing.
use crate::sh::{basis, fibonacci_sphere, ShCoeffs, BANDS};
use glam::{Mat3, Vec3};
use nalgebra::{DMatrix, DVector};

/// Directions the per-band systems are written at.
const SAMPLES: usize = 32;

/// The coefficients of `c`'s function rotated by `r` (a proper rotation matrix).
pub fn rotate(c: &ShCoeffs, r: Mat3) -> ShCoeffs {
    let dirs = fibonacci_sphere(SAMPLES);
    let back: Vec<Vec3> = dirs.iter().map(|d| r.transpose() * *d).collect();
    let at = |ds: &[Vec3]| -> Vec<ShCoeffs> { ds.iter().map(|d| basis(*d)).collect() };
    let (here, there) = (at(&dirs), at(&back));
    let mut out = [0.0; crate::sh::COEFFS];
    for l in 0..BANDS {
        let (first, n) = (l * l, 2 * l + 1);
        let a = DMatrix::from_fn(SAMPLES, n, |i, j| here[i][first + j] as f64);
        // The rotated function's values at the sample directions.
        let b = DVector::from_fn(SAMPLES, |i, _| {
            (0..n)
                .map(|j| there[i][first + j] as f64 * c[first + j] as f64)
                .sum()
        });
        let solved = a
            .svd(true, true)
            .solve(&b, 1e-9)
            .expect("SVD with both factors computed");
        for j in 0..n {
            out[first + j] = solved[j] as f32;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::{evaluate, project};

    fn lobe(axis: Vec3) -> impl Fn(Vec3) -> f32 {
        move |d: Vec3| d.dot(axis).max(0.0).powi(2) + 0.1
    }

    fn close(a: &ShCoeffs, b: &ShCoeffs, tol: f32) {
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() < tol, "coefficient {i}: {x} vs {y}");
        }
    }

    #[test]
    fn rotating_coefficients_matches_rotating_the_function() {
        let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
        let r = Mat3::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 1.1);
        let c = project(lobe(axis), 20_000);
        // The same function, turned by R: a lobe around R·axis.
        let expected = project(lobe(r * axis), 20_000);
        close(&rotate(&c, r), &expected, 2e-3);
        // And pointwise: g(d) = f(Rᵀ d).
        let g = rotate(&c, r);
        for d in fibonacci_sphere(50) {
            let (x, y) = (evaluate(&g, d), evaluate(&c, r.transpose() * d));
            assert!((x - y).abs() < 1e-4, "{d}: {x} vs {y}");
        }
    }

    #[test]
    fn identity_composition_and_band_energy() {
        let c = project(lobe(Vec3::Z), 5_000);
        close(&rotate(&c, Mat3::IDENTITY), &c, 1e-5);
        let (r1, r2) = (
            Mat3::from_rotation_x(0.7),
            Mat3::from_axis_angle(Vec3::new(0.0, 1.0, 1.0).normalize(), -2.0),
        );
        close(&rotate(&rotate(&c, r1), r2), &rotate(&c, r2 * r1), 1e-4);
        let g = rotate(&c, r2 * r1);
        for l in 0..BANDS {
            let e = |x: &ShCoeffs| (l * l..(l + 1) * (l + 1)).map(|i| x[i] * x[i]).sum::<f32>();
            assert!((e(&c) - e(&g)).abs() < 1e-5, "band {l} energy");
        }
        // A half turn about z flips x and y: the band-1 x and y coefficients change sign.
        let h = rotate(
            &project(lobe(Vec3::new(1.0, 1.0, 1.0).normalize()), 5_000),
            Mat3::from_rotation_z(std::f32::consts::PI),
        );
        let h0 = project(lobe(Vec3::new(-1.0, -1.0, 1.0).normalize()), 5_000);
        close(&h, &h0, 2e-3);
    }
}
