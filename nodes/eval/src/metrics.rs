//! The error measures of the evaluation: the angle between light directions (Fig. 8), and the
//! trajectory measures of the TUM RGB-D benchmark as the `evo` package computes them — timestamp
//! association, Umeyama/Horn rigid alignment, absolute trajectory error (ATE) and relative pose
//! error (RPE) — so our numbers can be compared with published ones and checked against evo.
use arlight_core::pose::StampedPose;
use arlight_core::{Se3, Stamp};
use glam::{DMat3, DQuat, DVec3, Vec3};
use nalgebra::{Matrix3, Vector3};

/// The largest stamp difference (seconds) at which two poses are taken to be the same instant:
/// TUM's associate.py default (evo's own default is 0.01 s; the evo test passes 0.02).
pub const MAX_STAMP_DIFFERENCE: f64 = 0.02;

/// Angle between two directions in degrees (0..180); NaN when either has no length.
pub fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    let (la, lb) = (a.length(), b.length());
    if la < 1e-12 || lb < 1e-12 || !la.is_finite() || !lb.is_finite() {
        return f64::NAN;
    }
    // atan2 of |a×b| and a·b stays accurate for tiny and near-opposite angles, unlike acos.
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Pairs of poses at the same instant: for every pose of the shorter trajectory the nearest stamp
/// of the longer one, kept when within `max_difference` (evo's `associate_trajectories`, so the
/// pairs are exactly evo's). Returns (estimate, reference) pairs in the shorter one's order.
pub fn associate(
    estimate: &[StampedPose],
    reference: &[StampedPose],
    max_difference: f64,
) -> Vec<(StampedPose, StampedPose)> {
    let est_longer = estimate.len() > reference.len();
    let (short, long) = if est_longer {
        (reference, estimate)
    } else {
        (estimate, reference)
    };
    let mut pairs = Vec::with_capacity(short.len());
    if long.is_empty() {
        return pairs;
    }
    for s in short {
        let nearest = long
            .iter()
            .min_by(|a, b| {
                a.stamp
                    .seconds_since(s.stamp)
                    .abs()
                    .total_cmp(&b.stamp.seconds_since(s.stamp).abs())
            })
            .copied();
        if let Some(l) = nearest.filter(|l| l.stamp.seconds_since(s.stamp).abs() <= max_difference)
        {
            pairs.push(if est_longer { (l, *s) } else { (*s, l) });
        }
    }
    pairs
}

/// The rigid transform T (rotation, translation; no scale) minimising Σ‖y_i − T x_i‖²
/// (Umeyama 1991, the closed form Horn's method of TUM's evaluate_ate.py also gives), or `None`
/// with fewer than 3 points or points on a line.
pub fn umeyama_alignment(x: &[DVec3], y: &[DVec3]) -> Option<Se3> {
    if x.len() != y.len() || x.len() < 3 {
        return None;
    }
    let n = x.len() as f64;
    let mx = x.iter().copied().sum::<DVec3>() / n;
    let my = y.iter().copied().sum::<DVec3>() / n;
    let v = |p: DVec3| Vector3::new(p.x, p.y, p.z);
    let mut sigma = Matrix3::<f64>::zeros();
    for (a, b) in x.iter().zip(y) {
        sigma += v(*b - my) * v(*a - mx).transpose();
    }
    sigma /= n;
    let svd = sigma.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    // Rank check: collinear points leave the rotation about their line undetermined.
    let mut s = svd.singular_values;
    s.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    if s[1] <= 1e-12 * s[0].max(1e-300) {
        return None;
    }
    let mut d = Matrix3::identity();
    if (u.determinant() * v_t.determinant()) < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = u * d * v_t;
    let m = DMat3::from_cols_array(&[
        r[(0, 0)],
        r[(1, 0)],
        r[(2, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(2, 1)],
        r[(0, 2)],
        r[(1, 2)],
        r[(2, 2)],
    ]);
    let rotation = DQuat::from_mat3(&m);
    Some(Se3::new(rotation, my - rotation.normalize() * mx))
}

/// Rotation angle of a unit quaternion in radians (0..π), via atan2 so small angles keep their
/// precision (acos of w near 1 loses half the digits).
pub fn rotation_angle(q: DQuat) -> f64 {
    2.0 * q.xyz().length().atan2(q.w.abs())
}

/// Summary statistics of a list of errors, the fields evo prints.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ErrorStats {
    pub rmse: f64,
    pub mean: f64,
    pub median: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    pub sse: f64,
    pub count: usize,
}

impl ErrorStats {
    /// Statistics of `errors` (population std, median of the two middle values for an even
    /// count, like numpy); `None` when empty.
    pub fn of(errors: &[f64]) -> Option<Self> {
        if errors.is_empty() {
            return None;
        }
        let n = errors.len() as f64;
        let sse: f64 = errors.iter().map(|e| e * e).sum();
        let mean = errors.iter().sum::<f64>() / n;
        let var = errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n;
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        let m = sorted.len() / 2;
        let median = if sorted.len().is_multiple_of(2) {
            (sorted[m - 1] + sorted[m]) / 2.0
        } else {
            sorted[m]
        };
        Some(Self {
            rmse: (sse / n).sqrt(),
            mean,
            median,
            std: var.sqrt(),
            min: sorted[0],
            max: sorted[sorted.len() - 1],
            sse,
            count: errors.len(),
        })
    }
}

/// The absolute trajectory error after alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct Ate {
    /// T_reference_estimate: maps the estimate's world into the reference's.
    pub alignment: Se3,
    /// Per associated pair: (stamp of the estimate, ‖p_ref − T p_est‖ in metres).
    pub errors: Vec<(Stamp, f64)>,
    pub stats: ErrorStats,
}

/// Why a trajectory measure could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    #[error("only {pairs} poses of the estimate have a reference pose within {max_difference} s (at least {needed} needed); check that both files use the same clock")]
    TooFewPairs {
        pairs: usize,
        needed: usize,
        max_difference: f64,
    },
}

/// ATE of `estimate` against `reference`: associate by stamp, align the estimate's positions
/// rigidly onto the reference's (evo_ape `-a`, TUM's evaluate_ate.py), translation error per pose.
/// Positions on a point or a line (a camera that stays put) are aligned by their centroids only.
pub fn ate(
    estimate: &[StampedPose],
    reference: &[StampedPose],
    max_difference: f64,
) -> Result<Ate, MetricError> {
    let pairs = associate(estimate, reference, max_difference);
    if pairs.len() < 3 {
        return Err(MetricError::TooFewPairs {
            pairs: pairs.len(),
            needed: 3,
            max_difference,
        });
    }
    let x: Vec<DVec3> = pairs
        .iter()
        .map(|(e, _)| e.t_world_camera.translation)
        .collect();
    let y: Vec<DVec3> = pairs
        .iter()
        .map(|(_, r)| r.t_world_camera.translation)
        .collect();
    // A camera that stays in place (or moves along a line) leaves the rotation undetermined;
    // then only the centroids are aligned, which is what any rotation would give at the centroid.
    let alignment = umeyama_alignment(&x, &y).unwrap_or_else(|| {
        let n = x.len() as f64;
        let shift = (y.iter().copied().sum::<DVec3>() - x.iter().copied().sum::<DVec3>()) / n;
        Se3::new(DQuat::IDENTITY, shift)
    });
    let errors: Vec<(Stamp, f64)> = pairs
        .iter()
        .map(|(e, r)| {
            let p = alignment.transform_point(e.t_world_camera.translation);
            (e.stamp, p.distance(r.t_world_camera.translation))
        })
        .collect();
    let values: Vec<f64> = errors.iter().map(|e| e.1).collect();
    let stats = ErrorStats::of(&values).ok_or(MetricError::TooFewPairs {
        pairs: 0,
        needed: 3,
        max_difference,
    })?;
    Ok(Ate {
        alignment,
        errors,
        stats,
    })
}

/// The relative pose error over a fixed frame step.
#[derive(Debug, Clone, PartialEq)]
pub struct Rpe {
    /// The step in associated frames.
    pub delta: usize,
    /// Translation error of each pair, metres.
    pub translation: ErrorStats,
    /// Rotation angle error of each pair, degrees.
    pub rotation_deg: ErrorStats,
}

/// RPE as `evo_rpe` computes it by default (delta 1 frame, pairs (0, δ), (δ, 2δ), …, no
/// alignment): E = (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j) with Q the reference and P the estimate;
/// translation ‖t(E)‖ and rotation angle of R(E).
pub fn rpe(
    estimate: &[StampedPose],
    reference: &[StampedPose],
    max_difference: f64,
    delta: usize,
) -> Result<Rpe, MetricError> {
    let delta = delta.max(1);
    let pairs = associate(estimate, reference, max_difference);
    let ids: Vec<usize> = (0..pairs.len()).step_by(delta).collect();
    let (mut trans, mut rot) = (Vec::new(), Vec::new());
    for w in ids.windows(2) {
        let (i, j) = (w[0], w[1]);
        let (pi, qi) = (pairs[i].0.t_world_camera, pairs[i].1.t_world_camera);
        let (pj, qj) = (pairs[j].0.t_world_camera, pairs[j].1.t_world_camera);
        let e = (qi.inverse() * qj).inverse() * (pi.inverse() * pj);
        trans.push(e.translation.length());
        rot.push(rotation_angle(e.rotation).to_degrees());
    }
    match (ErrorStats::of(&trans), ErrorStats::of(&rot)) {
        (Some(translation), Some(rotation_deg)) => Ok(Rpe {
            delta,
            translation,
            rotation_deg,
        }),
        _ => Err(MetricError::TooFewPairs {
            pairs: pairs.len(),
            needed: delta + 1,
            max_difference,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn pose(seconds: f64, t: Se3) -> StampedPose {
        StampedPose {
            stamp: Stamp::from_secs_f64(seconds),
            t_world_camera: t,
        }
    }

    /// A curved, rotating path (not planar, so the alignment is fully determined).
    fn path(n: usize) -> Vec<StampedPose> {
        (0..n)
            .map(|i| {
                let s = i as f64 * 0.1;
                pose(
                    100.0 + i as f64 / 30.0,
                    Se3::new(
                        DQuat::from_euler(glam::EulerRot::XYZ, 0.1 * s, 0.3 * s, s),
                        DVec3::new(s.cos(), s.sin(), 0.2 * s * s),
                    ),
                )
            })
            .collect()
    }

    #[test]
    fn known_rotation_gives_known_angle() {
        let a = Vec3::new(1.0, 0.0, 0.0);
        let b = glam::Quat::from_rotation_z(30f32.to_radians()) * a;
        assert_abs_diff_eq!(angle_deg(a, b), 30.0, epsilon = 1e-5);
        assert_abs_diff_eq!(angle_deg(a, -a), 180.0, epsilon = 1e-9);
        assert_abs_diff_eq!(angle_deg(a, 3.0 * a), 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(angle_deg(Vec3::X, Vec3::Y), 90.0, epsilon = 1e-9);
        assert!(angle_deg(Vec3::ZERO, Vec3::X).is_nan());
    }

    #[test]
    fn association_takes_the_nearest_within_the_limit() {
        let gt = path(5);
        // Estimate offset by 5 ms, one stamp far from any reference.
        let mut est: Vec<StampedPose> = gt
            .iter()
            .map(|p| pose(p.stamp.secs_f64() + 0.005, p.t_world_camera))
            .collect();
        est[2].stamp = est[2].stamp.plus_seconds(0.5);
        let pairs = associate(&est, &gt, MAX_STAMP_DIFFERENCE);
        assert_eq!(pairs.len(), 4);
        for (e, r) in &pairs {
            assert_abs_diff_eq!(e.stamp.seconds_since(r.stamp), 0.005, epsilon = 1e-9);
        }
        assert!(associate(&est, &gt, 0.001).is_empty());
    }

    #[test]
    fn rigidly_moved_trajectory_has_zero_ate() {
        let gt = path(40);
        let t = Se3::new(
            DQuat::from_euler(glam::EulerRot::ZYX, 1.2, -0.4, 0.3),
            DVec3::new(3.0, -1.0, 2.0),
        );
        let est: Vec<StampedPose> = gt
            .iter()
            .map(|p| pose(p.stamp.secs_f64(), t * p.t_world_camera))
            .collect();
        let a = ate(&est, &gt, MAX_STAMP_DIFFERENCE).unwrap();
        assert_eq!(a.stats.count, 40);
        assert!(a.stats.rmse < 1e-9, "rmse {}", a.stats.rmse);
        // The alignment found is the inverse of the transform applied.
        let back = a.alignment * t;
        assert!(back.translation.length() < 1e-9);
        assert!(back.rotation_angle_to(&Se3::IDENTITY) < 1e-7);
    }

    #[test]
    fn ate_of_a_known_offset_pattern() {
        // Reference on a square; the estimate moves alternate corners ±1 cm along z: the best
        // rigid fit cannot remove an alternating offset, every error is 1 cm.
        let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let gt: Vec<StampedPose> = corners
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| pose(i as f64, Se3::new(DQuat::IDENTITY, DVec3::new(x, y, 0.0))))
            .collect();
        let est: Vec<StampedPose> = gt
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let dz = if i % 2 == 0 { 0.01 } else { -0.01 };
                pose(
                    p.stamp.secs_f64(),
                    Se3::new(
                        DQuat::IDENTITY,
                        p.t_world_camera.translation + DVec3::Z * dz,
                    ),
                )
            })
            .collect();
        let a = ate(&est, &gt, MAX_STAMP_DIFFERENCE).unwrap();
        assert_abs_diff_eq!(a.stats.rmse, 0.01, epsilon = 1e-9);
        assert_abs_diff_eq!(a.stats.max, 0.01, epsilon = 1e-9);
    }

    #[test]
    fn rpe_measures_a_known_drift() {
        // The estimate drifts 1 mm per frame along its camera x and 0.1° per frame about z.
        let gt = path(21);
        let step = Se3::new(
            DQuat::from_rotation_z(0.1f64.to_radians()),
            DVec3::new(0.001, 0.0, 0.0),
        );
        let mut est = vec![gt[0]];
        for i in 1..gt.len() {
            let rel = gt[i - 1].t_world_camera.inverse() * gt[i].t_world_camera;
            let prev = est[i - 1].t_world_camera;
            est.push(pose(gt[i].stamp.secs_f64(), prev * rel * step));
        }
        let r = rpe(&est, &gt, MAX_STAMP_DIFFERENCE, 1).unwrap();
        assert_eq!(r.translation.count, 20);
        assert_abs_diff_eq!(r.translation.rmse, 0.001, epsilon = 1e-9);
        assert_abs_diff_eq!(r.rotation_deg.mean, 0.1, epsilon = 1e-6);
        // Over 2 frames: a straight, non-rotating path with a pure 1 mm drift along x per frame
        // gives E = 2 mm exactly, 0°; pairs (0,2), (2,4), … of 21 poses are 10.
        let straight: Vec<StampedPose> = (0..21)
            .map(|i| {
                pose(
                    i as f64 / 30.0,
                    Se3::new(DQuat::IDENTITY, DVec3::new(0.0, 0.01 * i as f64, 0.0)),
                )
            })
            .collect();
        let drifted: Vec<StampedPose> = straight
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = p.t_world_camera.translation + DVec3::X * 0.001 * i as f64;
                pose(p.stamp.secs_f64(), Se3::new(DQuat::IDENTITY, t))
            })
            .collect();
        let r2 = rpe(&drifted, &straight, MAX_STAMP_DIFFERENCE, 2).unwrap();
        assert_eq!(r2.translation.count, 10);
        assert_abs_diff_eq!(r2.translation.min, 0.002, epsilon = 1e-12);
        assert_abs_diff_eq!(r2.translation.max, 0.002, epsilon = 1e-12);
        assert_abs_diff_eq!(r2.rotation_deg.max, 0.0, epsilon = 1e-9);
    }

    #[test]
    fn stats_match_hand_values() {
        let s = ErrorStats::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_abs_diff_eq!(s.rmse, (30.0f64 / 4.0).sqrt(), epsilon = 1e-12);
        assert_eq!(
            (s.mean, s.median, s.min, s.max, s.sse),
            (2.5, 2.5, 1.0, 4.0, 30.0)
        );
        assert_abs_diff_eq!(s.std, 1.25f64.sqrt(), epsilon = 1e-12);
        assert!(ErrorStats::of(&[]).is_none());
    }

    #[test]
    fn a_camera_in_place_is_aligned_by_centroid() {
        // Five poses at one place; the estimate 3 cm off and jittering ±1 mm along x.
        let gt: Vec<StampedPose> = (0..5)
            .map(|i| {
                pose(
                    i as f64,
                    Se3::new(DQuat::from_rotation_z(0.1 * i as f64), DVec3::ONE),
                )
            })
            .collect();
        let est: Vec<StampedPose> = gt
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let jitter = if i % 2 == 0 { 0.001 } else { -0.001 };
                let t = p.t_world_camera.translation + DVec3::new(0.03 + jitter, 0.0, 0.0);
                pose(p.stamp.secs_f64(), Se3::new(p.t_world_camera.rotation, t))
            })
            .collect();
        let a = ate(&est, &gt, MAX_STAMP_DIFFERENCE).unwrap();
        // Centroid offset 0.03 + 0.0002; errors 0.8 mm (3 poses) and 1.2 mm (2 poses).
        assert_abs_diff_eq!(a.stats.max, 0.0012, epsilon = 1e-9);
        assert_abs_diff_eq!(a.stats.min, 0.0008, epsilon = 1e-9);
    }

    #[test]
    fn too_few_pairs_is_an_error() {
        let gt = path(5);
        let est: Vec<StampedPose> = gt
            .iter()
            .map(|p| pose(p.stamp.secs_f64() + 10.0, p.t_world_camera))
            .collect();
        let err = ate(&est, &gt, MAX_STAMP_DIFFERENCE).unwrap_err();
        assert!(err.to_string().contains("same clock"), "{err}");
    }
}
