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
//! **Degeneracy: solution remapping** (Zhang, Kaess and Singh, ICRA 2016, "On degeneracy of
//! optimization-based state estimation problems"). A scene that does not pin down all six degrees
//! of freedom leaves Σ JJᵀ (near-)singular: a single wall leaves two translations and one rotation
//! free, a sphere on a floor the rotation about the vertical axis through the sphere. Each step
//! eigen-decomposes Σ JJᵀ = Σᵢ λᵢ vᵢvᵢᵀ; a direction is **degenerate** when λᵢ < λmax /
//! `max_condition` (the existing conditioning bound read per direction: the system is degenerate
//! exactly when its condition number λmax/λmin exceeds `max_condition`). The step is solved in the
//! well-constrained subspace only, ξ = Σ_{λᵢ ≥ λmax/max_condition} vᵢ (vᵢᵀ(−Σ J r)) / λᵢ, and is
//! zero in the degenerate one — so there the pose stays at `initial`, the motion prior (the
//! tracker's constant-velocity prediction), instead of sliding along the free directions as a
//! plain solve of the singular 6×6 system would. Eigenvalues of the mixed rotation (rad) /
//! translation (m) system depend on the units: with scene points ~1 m from the camera both parts
//! have comparable scale, which is what the threshold assumes.
//!
//! **Photometric term** ([`IcpTracker::align_with`], [`crate::photometric`]): with colour, every
//! level's systems add the frame-to-frame intensity residuals of that level's intensity (coarse
//! to fine, weight `photometric_weight`) in the depth system's weak subspace only (λ below
//! λmax/`photometric_condition`) — colour helps where depth is weak or blind, and a scene depth
//! constrains well tracks as with depth alone; what both leave degenerate follows the prior.
use crate::config::TrackingConfig;
use crate::photometric::{IntensityFrame, IntensityPyramid, MAX_RESIDUAL};
use crate::pixel_rays::PixelRays;
use crate::pyramid::{DepthPyramid, PyramidLevel, LEVELS};
use crate::round::round;
use arlight_core::{GBuffer, Projection, Se3};
use glam::{DQuat, DVec3, Vec3};
use rayon::prelude::*;
use tracing::info_span;

mod equations;
use equations::NormalEquations;

/// Fewest associated pairs a step is computed from; fewer is a failed alignment, not a
/// degenerate one (the frame does not overlap the model).
pub const MIN_PAIRS: usize = 64;
/// A step smaller than this (|ω| in radians + |τ| in metres) ends a level's iterations: 10 µm
/// (10 µrad, 10 µm at a metre) is two orders below a depth sensor's noise and the residual of a
/// tracked frame. Below it the steps are noise: with Kinect noise they hover between 10⁻⁵ and
/// 10⁻⁶ for several more iterations, each a full pass over the level, and move the pose by
/// microns. (KinectFusion runs its fixed iterations to the end.)
const CONVERGED_STEP: f64 = 1e-5;

/// How an alignment ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IcpOutcome {
    /// All iterations ran (or converged) on well-conditioned systems.
    Converged,
    /// Converged in the well-constrained subspace, but a system had degenerate directions (any
    /// level with depth alone, a full-size one with the photometric term; see the module docs):
    /// there the pose is the initial one (the motion prior).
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
    /// The most degenerate directions of a system that decided the outcome (see
    /// [`IcpOutcome::Degenerate`]), left at the motion prior (0 when all were well conditioned).
    pub degenerate_directions: usize,
}

/// The photometric input of an alignment (see [`crate::photometric`]): the current frame's
/// intensity pyramid and the previous frame's, whose level-0 pixels are those of the model view
/// (the previous frame's Gv), and the term's weight.
#[derive(Debug, Clone, Copy)]
pub struct Photometric<'a> {
    pub current: &'a IntensityPyramid,
    pub reference: &'a IntensityPyramid,
    /// Metres of point-to-plane residual one unit of intensity counts as.
    pub weight: f32,
}

/// One pyramid level's photometric reference ([`IcpTracker::photometric_reference`]): the
/// level's depth and current intensity, and the model points q (model frame) with their reference
/// intensity, in pixel order.
struct PhotometricReference<'a> {
    level: &'a PyramidLevel,
    current: &'a IntensityFrame,
    points: Vec<(Vec3, f32)>,
    /// The term's weight on the normal equations (`photometric_weight`²).
    weight: f64,
}

/// Photometric points per parallel task.
const CHUNK: usize = 4096;

/// The sum of per-task normal equations in task order: the same for every thread schedule,
/// where rayon's `reduce` sums in the order its tasks happened to split.
fn ordered_sum(parts: impl IndexedParallelIterator<Item = NormalEquations>) -> NormalEquations {
    let parts: Vec<NormalEquations> = parts.collect();
    parts
        .into_iter()
        .fold(NormalEquations::zero(), NormalEquations::merge)
}

/// Point-to-plane ICP with the gates of a [`TrackingConfig`].
#[derive(Debug, Clone, Copy)]
pub struct IcpTracker {
    iterations: [u32; LEVELS],
    distance_gate: f32,
    /// The largest ‖p − q‖² whose square root passes `distance_gate` ([`largest_square_within`]).
    max_distance2: f32,
    cos_normal_gate: f32,
    max_condition: f64,
    photometric_condition: f64,
    max_final_step: f64,
}

impl IcpTracker {
    pub fn new(config: &TrackingConfig) -> Self {
        Self {
            iterations: config.iterations,
            distance_gate: config.distance_gate,
            max_distance2: largest_square_within(config.distance_gate),
            cos_normal_gate: config.normal_gate_deg.to_radians().cos(),
            max_condition: config.max_condition,
            photometric_condition: config.photometric_condition,
            max_final_step: config.max_final_step,
        }
    }

    /// Aligns `frame` to `model` (a raycast of V with depth, normals and `t_world_view`), starting
    /// from `initial` T_world_camera, the motion prior that the degenerate directions keep.
    pub fn align(&self, frame: &DepthPyramid, model: &GBuffer, initial: Se3) -> IcpResult {
        self.align_with(frame, model, initial, None)
    }

    /// [`Self::align`] with the photometric term added to every level's systems when
    /// `photometric` is given and `model` is perspective at the frame's size.
    pub fn align_with(
        &self,
        frame: &DepthPyramid,
        model: &GBuffer,
        initial: Se3,
        photometric: Option<Photometric<'_>>,
    ) -> IcpResult {
        let _span = info_span!("icp").entered();
        let t_world_model = model.t_world_view;
        let mut t_model_camera = t_world_model.inverse() * initial;
        let mut worst_condition: f64 = 1.0;
        let mut outcome = IcpOutcome::Converged;
        let mut final_step = 0.0;
        let mut degenerate_directions = 0;
        // The full-size pairs of the pose the last step started from, when that step was below
        // CONVERGED_STEP: it moved the pose by microns, so they are the final pose's pairs and
        // the closing association pass is not needed.
        let mut settled: Option<NormalEquations> = None;
        'levels: for level in (0..LEVELS).rev() {
            // With colour, the level's reference points, which do not move with the pose; the
            // term is there (and adds nothing) even where they cannot be had.
            let reference = photometric
                .as_ref()
                .map(|photo| Self::photometric_reference(level, frame.level(level), model, photo));
            for _ in 0..self.iterations[level] {
                let eq = self.associate(frame.level(level), model, &t_model_camera);
                if eq.pairs < MIN_PAIRS {
                    outcome = IcpOutcome::TooFewPairs;
                    break 'levels;
                }
                let photo = reference.as_ref().map(|reference| {
                    let system = || match reference {
                        Some(reference) => self.photometric(reference, &t_model_camera),
                        None => NormalEquations::zero(),
                    };
                    (system, self.photometric_condition)
                });
                let Some((xi, free, condition)) = eq.remapped_step(self.max_condition, photo)
                else {
                    outcome = IcpOutcome::TooFewPairs;
                    break 'levels;
                };
                worst_condition = worst_condition.max(condition);
                // Depth alone: a direction free at any level is free for the frame (finer levels
                // only add the voxel model's weak, spurious normals to it). With the photometric
                // term, the full-size systems decide: it is what pins the depth-free directions.
                if level == 0 || photometric.is_none() {
                    degenerate_directions = degenerate_directions.max(free);
                }
                let omega = DVec3::new(xi[0], xi[1], xi[2]);
                let tau = DVec3::new(xi[3], xi[4], xi[5]);
                t_model_camera = Se3::new(DQuat::from_scaled_axis(omega), tau) * t_model_camera;
                final_step = omega.length() + tau.length();
                if final_step < CONVERGED_STEP {
                    settled = (level == 0).then_some(eq);
                    break;
                }
            }
        }
        if outcome == IcpOutcome::Converged {
            if final_step > self.max_final_step {
                outcome = IcpOutcome::NotConverged;
            } else if degenerate_directions > 0 {
                outcome = IcpOutcome::Degenerate;
            }
        }
        let last = match settled.filter(|_| outcome != IcpOutcome::TooFewPairs) {
            Some(eq) => eq,
            None => self.associate(frame.level(0), model, &t_model_camera),
        };
        let valid = frame.valid_pixels().max(1);
        IcpResult {
            outcome,
            t_world_camera: t_world_model * t_model_camera,
            rmse: (last.r2 / last.pairs.max(1) as f64).sqrt() as f32,
            inliers: last.pairs,
            inlier_ratio: last.pairs as f32 / valid as f32,
            condition: worst_condition,
            degenerate_directions,
        }
    }

    /// The pose-independent half of pyramid level `index`'s photometric term: every
    /// 2^index-th model pixel with depth and a reference intensity (the level's, at that
    /// pixel's centre), as its model point and that intensity. `None` (the term adds nothing)
    /// when `model` is not perspective or the sizes do not match the level's.
    fn photometric_reference<'a>(
        index: usize,
        level: &'a PyramidLevel,
        model: &GBuffer,
        photo: &Photometric<'a>,
    ) -> Option<PhotometricReference<'a>> {
        let Projection::Perspective(k) = model.projection else {
            return None;
        };
        let reference = photo.reference.level(index)?;
        let current = photo.current.level(index)?;
        let full = photo.reference.level(0)?;
        let kl = level.intrinsics;
        let size = (kl.width, kl.height);
        if (full.intensity.width(), full.intensity.height()) != (k.width, k.height)
            || (reference.intensity.width(), reference.intensity.height()) != size
            || (current.intensity.width(), current.intensity.height()) != size
            || (level.depth.width(), level.depth.height()) != size
        {
            return None;
        }
        let stride = 1u32 << index;
        // The full-size model pixel nearest level pixel (i, j)'s centre, and where that model
        // pixel lies in the level's (Intrinsics::downsampled) pixel coordinates.
        let centre = stride / 2;
        let to_level = |x: u32| (x as f32 + 0.5) / stride as f32 - 0.5;
        let points = (0..kl.height)
            .into_par_iter()
            .flat_map_iter(|j| {
                let v = (j * stride + centre).min(k.height - 1);
                (0..kl.width).filter_map(move |i| {
                    let u = (i * stride + centre).min(k.width - 1);
                    let d = *model.depth.get(u, v);
                    let (i_ref, _) = reference.sample(to_level(u), to_level(v))?;
                    (d.is_finite() && i_ref.is_finite())
                        .then(|| (k.unproject(u as f32, v as f32, d), i_ref))
                })
            })
            .collect();
        Some(PhotometricReference {
            level,
            current,
            points,
            weight: (photo.weight as f64).powi(2),
        })
    }

    /// The photometric normal equations (weighted, no pairs counted) of `reference`'s level at
    /// `t_model_camera`: its points seen by the current camera, not occluded in the level's
    /// depth and within [`MAX_RESIDUAL`].
    fn photometric(
        &self,
        reference: &PhotometricReference<'_>,
        t_model_camera: &Se3,
    ) -> NormalEquations {
        let PhotometricReference {
            level,
            current,
            weight: w,
            ..
        } = *reference;
        let kl = level.intrinsics;
        let t_camera_model = t_model_camera.inverse().to_affine();
        let r_model_camera = t_model_camera.to_affine().matrix3;
        ordered_sum(reference.points.par_chunks(CHUNK).map(|points| {
            let mut eq = NormalEquations::zero();
            for &(q, i_ref) in points {
                let p = t_camera_model.transform_point3(q);
                let Some(xy) = kl.project(p) else {
                    continue;
                };
                let seen = level
                    .depth
                    .get_checked(round(xy.x) as i64, round(xy.y) as i64)
                    .copied()
                    .unwrap_or(f32::NAN);
                if seen.is_nan() || (seen - p.z).abs() > self.distance_gate {
                    continue;
                }
                let Some((i, g)) = current.sample(xy.x, xy.y) else {
                    continue;
                };
                let r = i - i_ref;
                if r.abs() > MAX_RESIDUAL {
                    continue;
                }
                let (gx, gy) = (g.x * kl.fx / p.z, g.y * kl.fy / p.z);
                let gc = Vec3::new(gx, gy, -(gx * p.x + gy * p.y) / p.z);
                let gm = (r_model_camera * gc).as_dvec3();
                let c = gm.cross(q.as_dvec3());
                eq.add_row(&[c.x, c.y, c.z, -gm.x, -gm.y, -gm.z], r as f64, w);
            }
            eq
        }))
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
        let rays = PixelRays::new(&model.projection);
        let width = level.points.width() as usize;
        if width == 0 {
            return NormalEquations::zero();
        }
        let rows = level
            .points
            .as_slice()
            .par_chunks(width)
            .zip(level.normals.as_slice().par_chunks(width));
        ordered_sum(rows.map(|(points, normals)| {
            let mut eq = NormalEquations::zero();
            for (&pc, &nc) in points.iter().zip(normals) {
                if !nc.is_finite() {
                    continue;
                }
                let p = a.transform_point3(pc);
                let Some((uv, _)) = model.projection.project(p) else {
                    continue;
                };
                let (u, v) = (round(uv.x), round(uv.y));
                if u < 0.0 || v < 0.0 || u >= mw as f32 || v >= mh as f32 {
                    continue;
                }
                let (u, v) = (u as u32, v as u32);
                let (d, nm) = (*model.depth.get(u, v), *model.normals.get(u, v));
                if !(d.is_finite() && nm.is_finite()) {
                    continue;
                }
                let q = rays.point(u as usize, v as usize, d);
                if p.distance_squared(q) > self.max_distance2
                    || (a.matrix3 * nc).dot(nm) < self.cos_normal_gate
                {
                    continue;
                }
                eq.add_pair(p, q, nm);
            }
            eq
        }))
    }
}

/// The largest x ≥ 0 with √x ≤ `gate` (`gate` ≥ 0): x > it exactly when √x > `gate`, as f32
/// arithmetic rounds (the square root is correctly rounded, so monotonic), which takes the square
/// root out of the per-pixel distance gate without changing a single decision.
fn largest_square_within(gate: f32) -> f32 {
    let step =
        |x: f32, up: bool| f32::from_bits(if up { x.to_bits() + 1 } else { x.to_bits() - 1 });
    let mut x = gate * gate;
    while x > 0.0 && x.sqrt() > gate {
        x = step(x, false);
    }
    while x < f32::INFINITY && step(x, true).sqrt() <= gate {
        x = step(x, true);
    }
    x
}

#[cfg(test)]
mod tests;
