//! The 6×6 Gauss–Newton system of the alignment and its solution remapped to the
//! well-constrained subspace (the module docs of [`crate::icp`]).
use glam::Vec3;
use nalgebra::{Matrix6, SymmetricEigen, Vector6};

/// Where row a of JᵀJ's upper triangle starts in [`NormalEquations::upper`].
const ROW_START: [usize; 6] = [0, 6, 11, 15, 18, 20];

/// The accumulated normal equations of one association pass.
#[derive(Debug, Clone, Copy)]
pub(super) struct NormalEquations {
    /// JᵀJ's upper triangle, row by row ((0,0)…(0,5), (1,1)…(1,5), …): each row a contiguous
    /// run, so a pair's update of a row is one vector operation, where a column-major 6×6
    /// matrix puts a row's entries 6 apart.
    upper: [f64; 21],
    pub(super) jtr: Vector6<f64>,
    pub(super) r2: f64,
    pub(super) pairs: usize,
}

impl NormalEquations {
    pub(super) fn zero() -> Self {
        Self {
            upper: [0.0; 21],
            jtr: Vector6::zeros(),
            r2: 0.0,
            pairs: 0,
        }
    }

    #[inline]
    pub(super) fn add_pair(&mut self, p: Vec3, q: Vec3, n: Vec3) {
        let (p, n) = (p.as_dvec3(), n.as_dvec3());
        let r = (p - q.as_dvec3()).dot(n);
        let c = p.cross(n);
        self.add_row(&[c.x, c.y, c.z, n.x, n.y, n.z], r, 1.0);
        self.r2 += r * r;
        self.pairs += 1;
    }

    /// Adds w·jjᵀ and w·j·r (neither the residual sum nor the pair count).
    #[inline]
    pub(super) fn add_row(&mut self, j: &[f64; 6], r: f64, w: f64) {
        // The upper triangle only: twice fewer products than the full outer product.
        for a in 0..6 {
            let wa = w * j[a];
            let row = &mut self.upper[ROW_START[a]..ROW_START[a] + 6 - a];
            for (entry, jb) in row.iter_mut().zip(&j[a..]) {
                *entry += wa * jb;
            }
            self.jtr[a] += wa * r;
        }
    }

    /// JᵀJ with its lower triangle filled from the upper one.
    fn symmetric(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|a, b| {
            let (a, b) = (a.min(b), a.max(b));
            self.upper[ROW_START[a] + b - a]
        })
    }

    pub(super) fn merge(mut self, other: Self) -> Self {
        for (entry, o) in self.upper.iter_mut().zip(other.upper) {
            *entry += o;
        }
        self.jtr += other.jtr;
        self.r2 += other.r2;
        self.pairs += other.pairs;
        self
    }

    /// The Gauss–Newton step remapped to the well-constrained subspace (module docs), the number
    /// of degenerate directions it left at zero and λmax/λmin of this (depth) system; `None` when
    /// JᵀJ has no positive eigenvalue.
    ///
    /// With `photometric` (a system built only when depth has a weak direction: a full pass over
    /// the level's reference points that a well-constrained frame does not need), depth
    /// directions weaker than λmax/`colour_condition` are solved from
    /// depth and colour together (the photometric system added in their span only; the step in
    /// the others is depth's alone), judged on the sum's own scale (its largest eigenvalue over
    /// `max_condition`): intensity residuals are in other units than depth's, and measured
    /// against depth's λmax a sphere's spin looked unconstrained by colour too and never moved.
    /// Colour joins depth in the weak directions only, and adds to depth there rather than
    /// replacing it: in every direction its noise degrades what depth constrains well, and alone
    /// in the weak ones it throws away what depth does know there (docs/architecture.md,
    /// Tracking).
    pub(super) fn remapped_step(
        &self,
        max_condition: f64,
        photometric: Option<(impl FnOnce() -> NormalEquations, f64)>,
    ) -> Option<(Vector6<f64>, usize, f64)> {
        let h = self.symmetric();
        let eig = SymmetricEigen::new(h);
        let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
        if !(hi.is_finite() && hi > 0.0) {
            return None;
        }
        let condition = if lo <= 0.0 { f64::INFINITY } else { hi / lo };
        let Some((photo, colour_condition)) = photometric else {
            let (xi, free) = solve_constrained(&eig, &(-self.jtr), hi / max_condition);
            return Some((xi, free, condition));
        };
        let weak_floor = hi / colour_condition.min(max_condition);
        let (xi, weak) = solve_constrained(&eig, &(-self.jtr), weak_floor);
        if weak == 0 {
            return Some((xi, 0, condition));
        }
        let photo = photo();
        let weak_space = projector(
            eig.eigenvalues
                .iter()
                .zip(eig.eigenvectors.column_iter())
                .filter_map(|(&l, v)| (!(l >= weak_floor && l > 0.0)).then_some(v.into_owned())),
        );
        let combined = weak_space * (h + photo.symmetric()) * weak_space;
        let ce = SymmetricEigen::new(combined);
        let floor = (ce.eigenvalues.max() / max_condition).max(hi / max_condition.powi(2));
        let (xi_weak, unsolved) =
            solve_constrained(&ce, &(-(weak_space * (self.jtr + photo.jtr))), floor);
        let free = weak.saturating_sub(6 - unsolved);
        Some((xi + xi_weak, free, condition))
    }

    /// λmax/λmin of JᵀJ (∞ when singular).
    #[cfg(test)]
    pub(super) fn condition(&self) -> f64 {
        let eig = SymmetricEigen::new(self.symmetric()).eigenvalues;
        let (lo, hi) = (eig.min(), eig.max());
        if lo <= 0.0 {
            f64::INFINITY
        } else {
            hi / lo
        }
    }
}

/// Σ v·vᵀ over `vectors` (unit, orthogonal): the projector onto their span.
fn projector(vectors: impl Iterator<Item = Vector6<f64>>) -> Matrix6<f64> {
    vectors.fold(Matrix6::zeros(), |p, v| p + v * v.transpose())
}

/// Σ vᵢ (vᵢᵀ g) / λᵢ over the eigenpairs with λᵢ ≥ `floor`, and how many were below it.
fn solve_constrained(
    eig: &SymmetricEigen<f64, nalgebra::U6>,
    g: &Vector6<f64>,
    floor: f64,
) -> (Vector6<f64>, usize) {
    let mut xi = Vector6::zeros();
    let mut free = 0;
    for (i, &l) in eig.eigenvalues.iter().enumerate() {
        if l >= floor && l > 0.0 {
            let v = eig.eigenvectors.column(i);
            xi += v * (v.dot(g) / l);
        } else {
            free += 1;
        }
    }
    (xi, free)
}
