//! Frame-to-model point-to-plane ICP (KinectFusion Section 3.5; Chen and Medioni; Low's
//! linearisation): aligns a frame's depth pyramid to the raycast of V from the predicted pose,
//! coarse to fine, with projective data association.
//!
//! Each Gauss–Newton step works in the model view's frame m (the raycast's camera): a frame point
//! p_c maps to p = T_m_c·p_c, projects into the raycast, and pairs with the model point q and
//! normal n there when ‖p − q‖ and ∠(n_p, n) pass the gates. The residual r = (p − q)·n, linearised
//! for a left perturbation exp(ξ)·T_m_c with ξ = (ω, τ), has Jacobian J = [p × n, n]; the 6×6
//! normal equations Σ JJᵀ ξ = −Σ J r are solved with nalgebra.
//!
//! **Conditioning.** Before solving, the eigenvalues of Σ JJᵀ are checked: when λmax/λmin exceeds
//! `max_condition` the scene does not pin down all six degrees of freedom (a single wall leaves
//! two translations and one rotation free) and the step is refused as degenerate instead of
//! returning a pose that slid along the free directions — the "singular 6×6 system" that other
//! ICP implementations hit and step through anyway.
use crate::config::TrackingConfig;
use crate::pyramid::{DepthPyramid, PyramidLevel, LEVELS};
use arlight_core::{GBuffer, Se3};
use glam::{DQuat, DVec3, Vec3};
use nalgebra::{Matrix6, SymmetricEigen, Vector6};
use rayon::prelude::*;
use tracing::info_span;

/// Fewest associated pairs a step is computed from; fewer is a failed alignment, not a
/// degenerate one (the frame does not overlap the model).
pub const MIN_PAIRS: usize = 64;
/// A step smaller than this (radians and metres) ends a level's iterations.
const CONVERGED_STEP: f64 = 1e-6;

/// How an alignment ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IcpOutcome {
    /// All iterations ran (or converged) on well-conditioned systems.
    Converged,
    /// A system was too ill-conditioned to solve; the pose is the initial one.
    Degenerate,
    /// Fewer than [`MIN_PAIRS`] pairs passed the gates; the pose is the last one solved.
    TooFewPairs,
    /// The last full-size step was still larger than `max_final_step`: ICP was sliding (a jump
    /// it is slowly following, or an oscillation), not settled; the pose is the last one solved.
    NotConverged,
}

/// The result of aligning one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcpResult {
    pub outcome: IcpOutcome,
    /// The aligned T_world_camera.
    pub t_world_camera: Se3,
    /// Point-to-plane RMS residual of the final pairs at level 0 (metres).
    pub rmse: f32,
    /// Pairs at level 0 with the final pose.
    pub inliers: usize,
    /// `inliers` over the frame's pixels with a point and normal at level 0.
    pub inlier_ratio: f32,
    /// The largest λmax/λmin of the systems solved (∞ when one was singular).
    pub condition: f64,
}

/// The accumulated normal equations of one association pass.
#[derive(Debug, Clone, Copy)]
struct NormalEquations {
    jtj: Matrix6<f64>,
    jtr: Vector6<f64>,
    r2: f64,
    pairs: usize,
}

impl NormalEquations {
    fn zero() -> Self {
        Self {
            jtj: Matrix6::zeros(),
            jtr: Vector6::zeros(),
            r2: 0.0,
            pairs: 0,
        }
    }

    #[inline]
    fn add_pair(&mut self, p: Vec3, q: Vec3, n: Vec3) {
        let (p, n) = (p.as_dvec3(), n.as_dvec3());
        let r = (p - q.as_dvec3()).dot(n);
        let c = p.cross(n);
        let j = [c.x, c.y, c.z, n.x, n.y, n.z];
        // Plain loops over the upper triangle: twice fewer products than the full outer
        // product, and no generic matrix code in the per-pixel loop.
        for a in 0..6 {
            for b in a..6 {
                self.jtj[(a, b)] += j[a] * j[b];
            }
            self.jtr[a] += j[a] * r;
        }
        self.r2 += r * r;
        self.pairs += 1;
    }

    /// JᵀJ with its lower triangle filled from the upper one.
    fn symmetric(&self) -> Matrix6<f64> {
        let mut m = self.jtj;
        m.fill_lower_triangle_with_upper_triangle();
        m
    }

    fn merge(mut self, other: Self) -> Self {
        self.jtj += other.jtj;
        self.jtr += other.jtr;
        self.r2 += other.r2;
        self.pairs += other.pairs;
        self
    }

    /// λmax/λmin of JᵀJ (∞ when singular).
    fn condition(&self) -> f64 {
        let eig = SymmetricEigen::new(self.symmetric()).eigenvalues;
        let (lo, hi) = (eig.min(), eig.max());
        if lo <= 0.0 {
            f64::INFINITY
        } else {
            hi / lo
        }
    }
}

/// Point-to-plane ICP with the gates of a [`TrackingConfig`].
#[derive(Debug, Clone, Copy)]
pub struct IcpTracker {
    iterations: [u32; LEVELS],
    distance_gate: f32,
    cos_normal_gate: f32,
    max_condition: f64,
    max_final_step: f64,
}

impl IcpTracker {
    pub fn new(config: &TrackingConfig) -> Self {
        Self {
            iterations: config.iterations,
            distance_gate: config.distance_gate,
            cos_normal_gate: config.normal_gate_deg.to_radians().cos(),
            max_condition: config.max_condition,
            max_final_step: config.max_final_step,
        }
    }

    /// Aligns `frame` to `model` (a raycast of V with depth, normals and `t_world_view`), starting
    /// from `initial` T_world_camera.
    pub fn align(&self, frame: &DepthPyramid, model: &GBuffer, initial: Se3) -> IcpResult {
        let _span = info_span!("icp").entered();
        let t_world_model = model.t_world_view;
        let mut t_model_camera = t_world_model.inverse() * initial;
        let mut worst_condition: f64 = 1.0;
        let mut outcome = IcpOutcome::Converged;
        let mut final_step = 0.0;
        'levels: for level in (0..LEVELS).rev() {
            for _ in 0..self.iterations[level] {
                let eq = self.associate(frame.level(level), model, &t_model_camera);
                if eq.pairs < MIN_PAIRS {
                    outcome = IcpOutcome::TooFewPairs;
                    break 'levels;
                }
                let condition = eq.condition();
                worst_condition = worst_condition.max(condition);
                if condition > self.max_condition {
                    outcome = IcpOutcome::Degenerate;
                    t_model_camera = t_world_model.inverse() * initial;
                    break 'levels;
                }
                let Some(xi) = eq.symmetric().cholesky().map(|c| c.solve(&(-eq.jtr))) else {
                    outcome = IcpOutcome::Degenerate;
                    t_model_camera = t_world_model.inverse() * initial;
                    break 'levels;
                };
                let omega = DVec3::new(xi[0], xi[1], xi[2]);
                let tau = DVec3::new(xi[3], xi[4], xi[5]);
                t_model_camera = Se3::new(DQuat::from_scaled_axis(omega), tau) * t_model_camera;
                final_step = omega.length() + tau.length();
                if final_step < CONVERGED_STEP {
                    break;
                }
            }
        }
        if outcome == IcpOutcome::Converged && final_step > self.max_final_step {
            outcome = IcpOutcome::NotConverged;
        }
        let last = self.associate(frame.level(0), model, &t_model_camera);
        let valid = frame.valid_pixels().max(1);
        IcpResult {
            outcome,
            t_world_camera: t_world_model * t_model_camera,
            rmse: (last.r2 / last.pairs.max(1) as f64).sqrt() as f32,
            inliers: last.pairs,
            inlier_ratio: last.pairs as f32 / valid as f32,
            condition: worst_condition,
        }
    }

    /// One projective association pass over `level`: the normal equations of the pairs that pass
    /// the distance and normal gates.
    fn associate(
        &self,
        level: &PyramidLevel,
        model: &GBuffer,
        t_model_camera: &Se3,
    ) -> NormalEquations {
        let a = t_model_camera.to_affine();
        let (mw, mh) = model.projection.size();
        let width = level.points.width() as usize;
        if width == 0 {
            return NormalEquations::zero();
        }
        level
            .points
            .as_slice()
            .par_chunks(width)
            .zip(level.normals.as_slice().par_chunks(width))
            .fold(NormalEquations::zero, |mut eq, (points, normals)| {
                for (&pc, &nc) in points.iter().zip(normals) {
                    if !nc.is_finite() {
                        continue;
                    }
                    let p = a.transform_point3(pc);
                    let Some((uv, _)) = model.projection.project(p) else {
                        continue;
                    };
                    let (u, v) = (uv.x.round(), uv.y.round());
                    if u < 0.0 || v < 0.0 || u >= mw as f32 || v >= mh as f32 {
                        continue;
                    }
                    let (u, v) = (u as u32, v as u32);
                    let (d, nm) = (*model.depth.get(u, v), *model.normals.get(u, v));
                    if !(d.is_finite() && nm.is_finite()) {
                        continue;
                    }
                    let q = model.projection.unproject(u as f32, v as f32, d);
                    if p.distance(q) > self.distance_gate
                        || (a.matrix3 * nc).dot(nm) < self.cos_normal_gate
                    {
                        continue;
                    }
                    eq.add_pair(p, q, nm);
                }
                eq
            })
            .reduce(NormalEquations::zero, NormalEquations::merge)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_orthogonal_planes_are_well_conditioned_and_one_is_not() {
        let mut corner = NormalEquations::zero();
        let mut wall = NormalEquations::zero();
        for i in 0..20 {
            for j in 0..20 {
                let (a, b) = (i as f32 * 0.05, j as f32 * 0.05);
                corner.add_pair(Vec3::new(a, b, 1.0), Vec3::new(a, b, 1.0), Vec3::Z);
                corner.add_pair(Vec3::new(1.0, a, b), Vec3::new(1.0, a, b), Vec3::X);
                corner.add_pair(Vec3::new(a, 1.0, b), Vec3::new(a, 1.0, b), Vec3::Y);
                wall.add_pair(Vec3::new(a, b, 1.0), Vec3::new(a, b, 1.0), Vec3::Z);
            }
        }
        assert!(corner.condition() < 1e3, "{}", corner.condition());
        assert!(wall.condition() > 1e12, "{}", wall.condition());
    }
}
