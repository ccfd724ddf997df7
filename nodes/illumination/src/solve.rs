//! Light estimation (Section 5.2): T·l = Ic in the least-squares sense, T the stacked transfer
//! vectors of the selected pixels, Ic their linear intensities.
//!
//! The fit is kept as its normal equations — the Gram matrix TᵀT (16×16), TᵀIc and IcᵀIc per
//! channel, and the row count — because (a) they are all any readout needs, including the
//! directional + ambient model, (b) they add across frames, so temporal filtering is a forgetting
//! factor on them ([`crate::temporal`]) and the normals seen over several frames widen the fit's
//! coverage, and (c) they are 16×16 whatever the sample count.
//!
//! Solve: Tikhonov-regularised normal equations (TᵀT + λ·tr(TᵀT)/16 · W) l = TᵀIc, W =
//! diag((b(b+1))²/4) per band b (0, 1, 9, 36: a Laplacian smoothness prior, Sloan 2008), solved by
//! SVD with a relative cut-off. Why: a diffuse surface seen from one view constrains band 3 not at
//! all (the clamped cosine has no band-3 energy) and band 2 poorly, so an unregularised 16-column
//! fit is near-singular and its high bands alias into bands 0–2; the prior keeps the solution
//! small where the data say nothing and leaves band 0 untouched. Forming TᵀT in f64 squares the
//! condition number, which the ridge bounds; the SVD of the 16×16 system also survives an exactly
//! singular T (empty rows, one normal repeated). The arithmetic is O(16²) per row plus a fixed
//! 16×16 SVD, independent of M.
use arlight_core::sh::{band_of, ShCoeffs, COEFFS};
use nalgebra::{SMatrix, SVector, SymmetricEigen};

/// Right-hand sides fitted at once: luminance (the monochrome l), then linear r, g, b.
pub const CHANNELS: usize = 4;
/// Coefficients of bands 0–2 (the part a diffuse view can observe; ARCore's ambient SH).
pub const OBSERVABLE: usize = 9;

type Mat16 = SMatrix<f64, COEFFS, COEFFS>;

/// The sums of a K-column least-squares fit A·x = Ic for [`CHANNELS`] right-hand sides: AᵀA,
/// AᵀIc, IcᵀIc and the row count. They add across rows and frames, so the temporal filter is a
/// forgetting factor on them; the SH fit ([`NormalEquations`]) and the shadow-traced refit of
/// the dominant light (module [`crate::direct`]) are two sizes of it.
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquaresSums<const K: usize> {
    /// AᵀA, row-major.
    pub gram: [[f64; K]; K],
    /// AᵀIc per channel.
    pub rhs: [[f64; K]; CHANNELS],
    /// IcᵀIc per channel.
    pub sq: [f64; CHANNELS],
    /// Number of rows (weighted, after forgetting).
    pub rows: f64,
}

/// Normal equations of T·l = Ic: the 16 columns of the transfer vector T.
pub type NormalEquations = LeastSquaresSums<COEFFS>;

impl<const K: usize> Default for LeastSquaresSums<K> {
    fn default() -> Self {
        Self {
            gram: [[0.0; K]; K],
            rhs: [[0.0; K]; CHANNELS],
            sq: [0.0; CHANNELS],
            rows: 0.0,
        }
    }
}

impl<const K: usize> LeastSquaresSums<K> {
    /// Adds one row `columns` with intensities `ic` ([`CHANNELS`] order) and least-squares
    /// weight `w` (it counts as `w` rows).
    pub fn add_columns(&mut self, columns: &[f64; K], ic: [f32; CHANNELS], w: f32) {
        let w = w as f64;
        for (row, &ci) in self.gram.iter_mut().zip(columns) {
            for (g, &cj) in row.iter_mut().zip(columns) {
                *g += w * ci * cj;
            }
        }
        for ((rhs, sq), &i) in self.rhs.iter_mut().zip(&mut self.sq).zip(&ic) {
            for (r, &ci) in rhs.iter_mut().zip(columns) {
                *r += w * ci * i as f64;
            }
            *sq += w * i as f64 * i as f64;
        }
        self.rows += w;
    }

    /// `self = factor·self + other` (exponential forgetting).
    pub fn decay_and_add(&mut self, factor: f64, other: &Self) {
        for (a, b) in self
            .gram
            .iter_mut()
            .flatten()
            .zip(other.gram.iter().flatten())
        {
            *a = factor * *a + b;
        }
        for (a, b) in self
            .rhs
            .iter_mut()
            .flatten()
            .zip(other.rhs.iter().flatten())
        {
            *a = factor * *a + b;
        }
        for (a, b) in self.sq.iter_mut().zip(&other.sq) {
            *a = factor * *a + b;
        }
        self.rows = factor * self.rows + other.rows;
    }
}

/// The regularised least-squares light l and how well it fits.
#[derive(Debug, Clone, PartialEq)]
pub struct LightSolution {
    /// l per channel ([`CHANNELS`] order), world frame.
    pub l: [ShCoeffs; CHANNELS],
    /// RMS residual of T·l − Ic per channel.
    pub residual_rms: [f32; CHANNELS],
    /// RMS of Ic per channel (the scale the residual is relative to).
    pub intensity_rms: [f32; CHANNELS],
    /// λmin/λmax of TᵀT over bands 0–2: 0 = the view cannot separate them, 1 = perfectly.
    pub conditioning: f32,
}

impl NormalEquations {
    /// Adds one row: transfer vector `t` with intensities `ic` ([`CHANNELS`] order).
    pub fn add_row(&mut self, t: &ShCoeffs, ic: [f32; CHANNELS]) {
        self.add_weighted_row(t, ic, 1.0);
    }

    /// Adds one row with least-squares weight `w` (it counts as `w` rows).
    pub fn add_weighted_row(&mut self, t: &ShCoeffs, ic: [f32; CHANNELS], w: f32) {
        self.add_columns(&t.map(f64::from), ic, w);
    }

    /// Sum of squared residuals of channel `c` for coefficients `l`:
    /// IcᵀIc − 2 lᵀTᵀIc + lᵀTᵀT l.
    pub fn sse(&self, c: usize, l: &[f64; COEFFS]) -> f64 {
        let mut quad = 0.0;
        for (row, &li) in self.gram.iter().zip(l) {
            quad += li * row.iter().zip(l).map(|(g, lj)| g * lj).sum::<f64>();
        }
        let lin: f64 = self.rhs[c].iter().zip(l).map(|(b, li)| b * li).sum();
        (self.sq[c] - 2.0 * lin + quad).max(0.0)
    }

    /// The regularised solution (module docs), or `None` when there is no data (no rows, or T
    /// is all zeros) or the numbers are not finite.
    pub fn solve(&self, regularization: f64) -> Option<LightSolution> {
        let gram = Mat16::from_fn(|i, j| self.gram[i][j]);
        let trace = gram.trace();
        if self.rows < 1.0 || !(trace.is_finite() && trace > 0.0) {
            return None;
        }
        let ridge = regularization * trace / COEFFS as f64;
        let mut system = gram;
        for i in 0..COEFFS {
            let b = band_of(i) as f64;
            system[(i, i)] += ridge * (b * (b + 1.0)).powi(2) / 4.0;
        }
        let svd = system.svd(true, true);
        let cutoff = 1e-12 * svd.singular_values.max();
        let mut l = [[0f32; COEFFS]; CHANNELS];
        let mut residual_rms = [0f32; CHANNELS];
        let mut intensity_rms = [0f32; CHANNELS];
        for c in 0..CHANNELS {
            let b = SVector::<f64, COEFFS>::from_column_slice(&self.rhs[c]);
            let x = svd.solve(&b, cutoff).ok()?;
            let x: [f64; COEFFS] = std::array::from_fn(|i| x[i]);
            if x.iter().any(|v| !v.is_finite()) {
                return None;
            }
            l[c] = x.map(|v| v as f32);
            residual_rms[c] = (self.sse(c, &x) / self.rows).sqrt() as f32;
            intensity_rms[c] = (self.sq[c].max(0.0) / self.rows).sqrt() as f32;
        }
        Some(LightSolution {
            l,
            residual_rms,
            intensity_rms,
            conditioning: observable_conditioning(&gram),
        })
    }
}

/// λmin/λmax of the bands-0–2 block of TᵀT.
fn observable_conditioning(gram: &Mat16) -> f32 {
    let block: SMatrix<f64, OBSERVABLE, OBSERVABLE> =
        gram.fixed_view::<OBSERVABLE, OBSERVABLE>(0, 0).into_owned();
    let eig = SymmetricEigen::new(block).eigenvalues;
    let (lo, hi) = (eig.min().max(0.0), eig.max());
    if hi > 0.0 && lo.is_finite() {
        (lo / hi) as f32
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::sh::{basis, fibonacci_sphere, irradiance_from_radiance};

    /// Unoccluded transfer of normal n: the clamped cosine's SH, Y(n) scaled per band.
    fn clamped_cosine(n: glam::Vec3) -> ShCoeffs {
        irradiance_from_radiance(&basis(n))
    }

    #[test]
    fn recovers_bands_0_to_2_from_all_normals() {
        let truth: ShCoeffs =
            std::array::from_fn(|i| if i < 9 { 0.3 - 0.05 * i as f32 } else { 0.0 });
        let mut eq = NormalEquations::default();
        for n in fibonacci_sphere(500) {
            let t = clamped_cosine(n);
            let ic: f32 = t.iter().zip(&truth).map(|(a, b)| a * b).sum();
            eq.add_row(&t, [ic, ic, 2.0 * ic, 0.0]);
        }
        let s = eq.solve(1e-6).unwrap();
        for (i, &want) in truth.iter().enumerate().take(OBSERVABLE) {
            assert!((s.l[0][i] - want).abs() < 2e-3, "{i}: {}", s.l[0][i]);
            assert!((s.l[2][i] - 2.0 * want).abs() < 4e-3);
        }
        assert!(s.residual_rms[0] < 1e-3);
        // Band 2 of a clamped cosine is (π/4)/π of band 0: λmin/λmax = 1/16.
        assert!(
            (s.conditioning - 1.0 / 16.0).abs() < 0.005,
            "{}",
            s.conditioning
        );
        // Band 3 is invisible to a clamped cosine: the prior keeps it at zero.
        assert!(s.l[0][9..].iter().all(|v| v.abs() < 1e-3));
    }

    #[test]
    fn empty_and_singular_systems_give_none_or_finite_numbers() {
        assert!(NormalEquations::default().solve(1e-3).is_none());
        let mut zeros = NormalEquations::default();
        zeros.add_row(&[0.0; COEFFS], [0.5; CHANNELS]);
        assert!(zeros.solve(1e-3).is_none());
        // One normal, repeated: rank 1.
        let mut eq = NormalEquations::default();
        let t = clamped_cosine(glam::Vec3::Z);
        for _ in 0..100 {
            eq.add_row(&t, [0.4; CHANNELS]);
        }
        let s = eq.solve(0.0).unwrap();
        assert!(s.l.iter().flatten().all(|v| v.is_finite()));
        assert!(s.conditioning < 1e-6);
        let fitted: f32 = t.iter().zip(&s.l[0]).map(|(a, b)| a * b).sum();
        assert!((fitted - 0.4).abs() < 1e-3, "{fitted}");
    }

    #[test]
    fn forgetting_scales_everything() {
        let mut a = NormalEquations::default();
        a.add_row(&clamped_cosine(glam::Vec3::X), [1.0; CHANNELS]);
        let mut b = a.clone();
        b.decay_and_add(0.5, &a);
        assert_eq!(b.rows, 1.5);
        assert_eq!(b.sq[0], 1.5);
        assert!((b.gram[3][3] - 1.5 * a.gram[3][3]).abs() < 1e-12);
    }
}
