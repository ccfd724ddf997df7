//! Per-sequence numbers: the angular error distribution (median / p90, the statistics Fig. 8's box
//! plots show), the time the estimate takes to settle after a lamp switch, ATE/RPE of the tracked
//! trajectory, how much the depth filter improves on raw depth (Gr/Dc) and, where the dataset has
//! the truth of inserting the virtual objects, the AR frames' errors per region.
use crate::ar::ArScores;
use crate::metrics::{self, ErrorStats, MetricError, MAX_STAMP_DIFFERENCE};
use crate::records::FrameRecord;
use arlight_core::pose::StampedPose;
use arlight_core::Stamp;
use serde::{Deserialize, Serialize};

/// A true dominant direction turning by more than this between consecutive frames is a lamp
/// switch (a lamp's direction from the scene centre is fixed while it is on).
pub const SWITCH_JUMP_DEG: f64 = 10.0;

/// The estimate counts as re-converged after a switch once its error stays at or below the
/// larger of this and the p90 error before the switch (it need not beat its own steady state).
pub const RECONVERGED_DEG: f64 = 20.0;

/// The statistics of one sequence; `None` where the sequence lacks the ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceSummary {
    pub frames: usize,
    pub angle_median_deg: Option<f64>,
    pub angle_p90_deg: Option<f64>,
    /// Stamp of the first frame lit by the new lamp.
    pub switch_stamp: Option<Stamp>,
    /// Seconds from the switch to the first frame after which the error stays re-converged;
    /// `None` without a switch or when it never re-converges (`reconverged: false`).
    pub reconvergence_s: Option<f64>,
    pub reconverged: Option<bool>,
    /// ATE after rigid alignment, metres.
    pub ate: Option<ErrorStats>,
    /// RPE over 1 frame, metres and degrees.
    pub rpe_translation: Option<ErrorStats>,
    pub rpe_rotation_deg: Option<ErrorStats>,
    /// Mean over frames of Gr's and Dc's mean absolute depth error on their common pixels.
    pub depth_gr_mean_abs_m: Option<f64>,
    pub depth_dc_mean_abs_m: Option<f64>,
    /// depth_gr / depth_dc: below 1 when the filter improves on the sensor.
    pub depth_ratio_gr_dc: Option<f64>,
    /// Frames fusion did not track (lost or degenerate).
    pub untracked_frames: usize,
    /// The AR frames' scores, where the dataset has the truth of inserting the virtual objects.
    #[serde(default)]
    pub ar: Option<ArSummary>,
    /// The same under the true light (the compositor's own share of the error).
    #[serde(default)]
    pub ar_true_light: Option<ArSummary>,
    /// The same through the paper's path with the estimate (the baseline).
    #[serde(default)]
    pub ar_paper: Option<ArSummary>,
    /// The same for the pasted-object baseline.
    #[serde(default)]
    pub ar_pasted: Option<ArSummary>,
}

/// A sequence's AR scores ([`ArScores`]): means over the frames that have them, and the
/// effect ratio of those means (so a frame with a small effect region weighs less).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArSummary {
    pub frames: usize,
    pub object: f64,
    /// Mean signed object error ([`ArScores::object_bias`]).
    #[serde(default)]
    pub object_bias: f64,
    pub effect: f64,
    pub no_shadow: f64,
    /// effect / no_shadow: below 1 the AR frames reproduce part of the objects' shadows and
    /// bounce light; 1 is no better than drawing none.
    pub effect_ratio: f64,
    pub outside_mean: f64,
    /// The largest change of any frame outside the objects and their effect.
    pub outside_max: f64,
}

impl ArSummary {
    /// The summary of the scores `pick` takes from the frames that have them.
    pub fn of_frames(
        frames: &[FrameRecord],
        pick: fn(&FrameRecord) -> Option<ArScores>,
    ) -> Option<Self> {
        Self::of(&frames.iter().filter_map(pick).collect::<Vec<_>>())
    }

    pub fn of(scores: &[ArScores]) -> Option<Self> {
        let n = scores.len();
        let mean =
            |f: fn(&ArScores) -> f32| scores.iter().map(|s| f(s) as f64).sum::<f64>() / n as f64;
        (n > 0).then(|| {
            let (effect, no_shadow) = (mean(|s| s.effect), mean(|s| s.no_shadow));
            Self {
                frames: n,
                object: mean(|s| s.object),
                object_bias: mean(|s| s.object_bias),
                effect,
                no_shadow,
                effect_ratio: effect / no_shadow.max(1e-6),
                outside_mean: mean(|s| s.outside_mean),
                outside_max: scores
                    .iter()
                    .map(|s| s.outside_max as f64)
                    .fold(0.0, f64::max),
            }
        })
    }
}

/// The `q` quantile (0..1, nearest rank) of finite values; `None` when there are none.
pub fn percentile(values: &[f64], q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

/// Median of finite values (mean of the middle two for an even count); `None` when there are none.
pub fn median(values: &[f64]) -> Option<f64> {
    ErrorStats::of(
        &values
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect::<Vec<_>>(),
    )
    .map(|s| s.median)
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Index of the first frame whose true light direction jumped by more than [`SWITCH_JUMP_DEG`].
pub fn switch_index(frames: &[FrameRecord]) -> Option<usize> {
    let dir = |f: &FrameRecord| {
        f.true_light
            .as_ref()
            .map(|l| glam::Vec3::from(l.direction_world))
    };
    frames
        .windows(2)
        .position(|w| match (dir(&w[0]), dir(&w[1])) {
            (Some(a), Some(b)) => metrics::angle_deg(a, b) > SWITCH_JUMP_DEG,
            _ => false,
        })
        .map(|i| i + 1)
}

/// (seconds to re-converge, whether it did) after the switch at frame `switch`.
pub fn reconvergence(frames: &[FrameRecord], switch: usize) -> (Option<f64>, bool) {
    let errors: Vec<f64> = frames
        .iter()
        .map(|f| f.angle_error_deg.unwrap_or(f64::NAN))
        .collect();
    let before = percentile(&errors[..switch], 0.9).unwrap_or(0.0);
    let threshold = before.max(RECONVERGED_DEG);
    let bad = |e: f64| e.is_nan() || e > threshold; // no estimate counts as not converged
                                                    // The first frame after which no later frame is bad.
    let last_bad = (switch..frames.len()).rev().find(|&i| bad(errors[i]));
    let settled = match last_bad {
        None => switch,
        Some(i) => i + 1,
    };
    if settled >= frames.len() {
        return (None, false);
    }
    (
        Some(frames[settled].stamp.seconds_since(frames[switch].stamp)),
        true,
    )
}

/// The summary of one sequence's records; the records' `position_error_m` are filled from the
/// ATE alignment as a side effect, so each frame carries its own ATE.
pub fn summarise(frames: &mut [FrameRecord]) -> SequenceSummary {
    let angles: Vec<f64> = frames.iter().filter_map(|f| f.angle_error_deg).collect();
    let estimate: Vec<StampedPose> = frames
        .iter()
        .map(|f| StampedPose {
            stamp: f.stamp,
            t_world_camera: f.t_world_camera.se3(),
        })
        .collect();
    let truth: Vec<StampedPose> = frames
        .iter()
        .filter_map(|f| {
            f.true_pose.map(|p| StampedPose {
                stamp: f.stamp,
                t_world_camera: p.se3(),
            })
        })
        .collect();
    let ate = match metrics::ate(&estimate, &truth, MAX_STAMP_DIFFERENCE) {
        Ok(a) => {
            for f in frames.iter_mut() {
                // The estimate's stamps are the frames' own, so they match exactly.
                f.position_error_m = a.errors.iter().find(|e| e.0 == f.stamp).map(|e| e.1);
            }
            Some(a.stats)
        }
        Err(MetricError::TooFewPairs { .. }) => None,
    };
    let rpe = metrics::rpe(&estimate, &truth, MAX_STAMP_DIFFERENCE, 1).ok();
    let switch = switch_index(frames);
    let (reconvergence_s, reconverged) = match switch {
        Some(s) => {
            let (t, ok) = reconvergence(frames, s);
            (t, Some(ok))
        }
        None => (None, None),
    };
    let gr = mean(frames.iter().filter_map(|f| f.depth?.gr_common_mean_abs_m));
    let dc = mean(frames.iter().filter_map(|f| f.depth?.dc_common_mean_abs_m));
    SequenceSummary {
        frames: frames.len(),
        angle_median_deg: median(&angles),
        angle_p90_deg: percentile(&angles, 0.9),
        switch_stamp: switch.map(|s| frames[s].stamp),
        reconvergence_s,
        reconverged,
        ate,
        rpe_translation: rpe.as_ref().map(|r| r.translation),
        rpe_rotation_deg: rpe.as_ref().map(|r| r.rotation_deg),
        depth_gr_mean_abs_m: gr,
        depth_dc_mean_abs_m: dc,
        depth_ratio_gr_dc: gr.zip(dc).filter(|&(_, d)| d > 0.0).map(|(g, d)| g / d),
        untracked_frames: frames
            .iter()
            .filter(|f| matches!(f.tracking.as_str(), "lost" | "degenerate"))
            .count(),
        ar: ArSummary::of_frames(frames, |f| f.ar),
        ar_true_light: ArSummary::of_frames(frames, |f| f.ar_true_light),
        ar_paper: ArSummary::of_frames(frames, |f| f.ar_paper),
        ar_pasted: ArSummary::of_frames(frames, |f| f.ar_pasted),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::{LightRecord, PoseRecord};
    use arlight_core::Se3;
    use glam::{DVec3, Vec3};

    fn light(d: Vec3) -> LightRecord {
        LightRecord {
            direction_camera: d.to_array(),
            direction_world: d.to_array(),
            sh_world: vec![0.0; 16],
            intensity: 1.0,
            confidence: 1.0,
        }
    }

    /// Frames at 10 Hz whose true lamp moves from +x to +y at frame `switch`, with the given errors.
    fn frames(errors: &[f64], switch: usize) -> Vec<FrameRecord> {
        errors
            .iter()
            .enumerate()
            .map(|(i, &e)| {
                let p = Se3::new(
                    glam::DQuat::IDENTITY,
                    DVec3::new(i as f64, (i * i) as f64 * 0.1, 0.0),
                );
                FrameRecord {
                    index: i,
                    stamp: Stamp::from_secs_f64(i as f64 * 0.1),
                    t_world_camera: p.into(),
                    tracking: "tracking".into(),
                    estimate: Some(light(Vec3::X)),
                    no_estimate: None,
                    true_pose: Some(PoseRecord::from(p)),
                    true_light: Some(light(if i < switch { Vec3::X } else { Vec3::Y })),
                    angle_error_deg: Some(e),
                    position_error_m: None,
                    depth: None,
                    ar: None,
                    ar_true_light: None,
                    ar_paper: None,
                    ar_pasted: None,
                }
            })
            .collect()
    }

    #[test]
    fn quantiles_by_hand() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.9), Some(9.0));
        assert_eq!(median(&v), Some(5.5));
        assert_eq!(median(&[f64::NAN]), None);
    }

    #[test]
    fn switch_and_reconvergence_time() {
        // Before the switch (frames 0..4) errors 5°; after: 80, 60, 30, 10, 25 (a relapse), 8, 9.
        let errors = [5.0, 5.0, 5.0, 5.0, 80.0, 60.0, 30.0, 10.0, 25.0, 8.0, 9.0];
        let mut f = frames(&errors, 4);
        assert_eq!(switch_index(&f), Some(4));
        // The relapse at frame 8 (25° > 20°) means it settles at frame 9: 0.5 s after frame 4.
        let s = summarise(&mut f);
        assert_eq!(s.switch_stamp, Some(Stamp::from_secs_f64(0.4)));
        approx::assert_abs_diff_eq!(s.reconvergence_s.unwrap(), 0.5, epsilon = 1e-9);
        assert_eq!(s.reconverged, Some(true));
        assert_eq!(s.angle_median_deg, Some(9.0));
        // Identical trajectories: zero ATE and every frame has its own error.
        assert!(s.ate.unwrap().rmse < 1e-9);
        assert!(f.iter().all(|r| r.position_error_m.unwrap() < 1e-9));
        assert!(s.rpe_translation.unwrap().max < 1e-9);
    }

    #[test]
    fn never_reconverging_is_reported() {
        let mut f = frames(&[5.0, 5.0, 90.0, 90.0, 90.0], 2);
        let s = summarise(&mut f);
        assert_eq!((s.reconvergence_s, s.reconverged), (None, Some(false)));
        let mut steady = frames(&[5.0; 5], 99);
        let s = summarise(&mut steady);
        assert_eq!((s.switch_stamp, s.reconverged), (None, None));
    }
}
