//! What `results.json` holds: one [`FrameRecord`] per processed frame (the estimate, and where the
//! dataset has them the truths and the errors against them), grouped per sequence. Missing values
//! are `null` (never NaN: JSON has none), so a reader can tell "not measured" from a number.
use crate::ar::ArScores;
use crate::summary::SequenceSummary;
use arlight_core::pose::StampedPose;
use arlight_core::sh::COEFFS;
use arlight_core::{LightEstimate, Se3, Stamp};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// The version of the results.json layout; bumped when a field changes meaning.
pub const SCHEMA_VERSION: u32 = 1;

/// A camera pose T_world_camera: the optical centre and orientation in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseRecord {
    pub translation: [f64; 3],
    /// Unit quaternion, TUM's order (x, y, z, w).
    pub rotation_xyzw: [f64; 4],
}

impl From<Se3> for PoseRecord {
    fn from(t: Se3) -> Self {
        let (p, q) = (t.translation, t.rotation);
        Self {
            translation: p.to_array(),
            rotation_xyzw: [q.x, q.y, q.z, q.w],
        }
    }
}

impl PoseRecord {
    pub fn se3(&self) -> Se3 {
        let [x, y, z, w] = self.rotation_xyzw;
        Se3::new(
            DQuat::from_xyzw(x, y, z, w),
            DVec3::from_array(self.translation),
        )
    }
}

/// A light estimate (or the true light) as results.json stores it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LightRecord {
    /// Unit vector toward the dominant light, camera optical frame (x right, y down, z forward).
    pub direction_camera: [f32; 3],
    /// The same in the world frame (z up).
    pub direction_world: [f32; 3],
    /// Incident-radiance SH of bands 0..3, world frame (arlight-core `sh` order).
    pub sh_world: Vec<f32>,
    /// Radiance of the dominant light, linear image units.
    pub intensity: f32,
    /// 0 = do not use, 1 = fully trusted.
    pub confidence: f32,
}

impl From<&LightEstimate> for LightRecord {
    fn from(l: &LightEstimate) -> Self {
        Self {
            direction_camera: l.dominant_direction_camera.to_array(),
            direction_world: l.dominant_direction_world.to_array(),
            sh_world: l.sh_world.to_vec(),
            intensity: l.intensity,
            confidence: l.confidence,
        }
    }
}

impl LightRecord {
    /// The SH coefficients as the fixed-size array arlight-core's `sh` functions take (zero-padded
    /// when a file carries fewer).
    pub fn sh(&self) -> [f32; COEFFS] {
        std::array::from_fn(|i| self.sh_world.get(i).copied().unwrap_or(0.0))
    }
}

/// Mean absolute depth error against the noiseless depth of the frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthErrors {
    /// Gr over the pixels where Gr and the truth both have a depth.
    pub gr_mean_abs_m: Option<f64>,
    /// Raw Dc over the pixels where Dc and the truth both have a depth.
    pub dc_mean_abs_m: Option<f64>,
    /// Gr and Dc on the pixels where Gr, Dc and the truth all have a depth (like for like).
    pub gr_common_mean_abs_m: Option<f64>,
    pub dc_common_mean_abs_m: Option<f64>,
}

/// One processed frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    pub index: usize,
    /// The stamp of the depth frame (seconds in results.json).
    pub stamp: Stamp,
    /// The tracked pose.
    pub t_world_camera: PoseRecord,
    /// Fusion's tracking status (bootstrapped, tracking, degenerate, lost, relocalised).
    pub tracking: String,
    /// The light estimate; `None` when the stage made none for this frame (see `no_estimate`).
    pub estimate: Option<LightRecord>,
    /// Why there is no estimate (too few usable samples, …).
    pub no_estimate: Option<String>,
    pub true_pose: Option<PoseRecord>,
    pub true_light: Option<LightRecord>,
    /// Angle between the estimated and true dominant directions (world frame), degrees.
    pub angle_error_deg: Option<f64>,
    /// This frame's ATE: ‖p_true − T p_est‖ after the sequence's alignment, metres.
    pub position_error_m: Option<f64>,
    pub depth: Option<DepthErrors>,
    /// The AR frame against the truth of inserting the virtual objects (`arlight eval --ar`).
    #[serde(default)]
    pub ar: Option<ArScores>,
    /// The same with the light estimate replaced by the true light in image units
    /// (`LightsFile::image_light`): what the compositor alone gets wrong.
    #[serde(default)]
    pub ar_true_light: Option<ArScores>,
    /// The same frame through the paper's path (`shadows: sh`, `tone_map: reinhard`: eq 13
    /// exactly) with the estimate: the baseline the default compositor is compared with.
    #[serde(default)]
    pub ar_paper: Option<ArScores>,
    /// The pasted-object baseline: the virtual objects shaded by a constant light as bright as
    /// the camera frame's mean (what an AR app without light estimation draws) and pasted over
    /// the camera frame with no shadow or bounce; its effect error is the no-shadow baseline.
    #[serde(default)]
    pub ar_pasted: Option<ArScores>,
}

/// One sequence: what was run and every frame's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceResult {
    /// A short name (the dataset folder's name).
    pub name: String,
    /// The dataset folder.
    pub path: String,
    /// Scene and lamp, where known (the suite's sequences; Fig. 8 groups by them).
    pub scene: Option<String>,
    pub lamp: Option<String>,
    pub summary: SequenceSummary,
    pub frames: Vec<FrameRecord>,
    /// Frames of the sequence that have no record, and why: a summary over fewer frames than
    /// the sequence holds says so instead of looking complete.
    #[serde(default)]
    pub not_processed: NotProcessed,
}

/// The frames of a sequence that yielded no record.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NotProcessed {
    /// Frames the source could not read, by reason (`corrupt_image`, `wrong_image_size`, …;
    /// each was logged with its file).
    pub unreadable: std::collections::BTreeMap<String, u64>,
    /// Frames a stage rejected: stamp and reason.
    pub rejected: Vec<(Stamp, String)>,
}

impl NotProcessed {
    pub fn count(&self) -> u64 {
        self.unreadable.values().sum::<u64>() + self.rejected.len() as u64
    }

    /// `3 frames: unreadable (corrupt_image 2), rejected 1 (first: 1.500000: …)`, or "" for none.
    pub fn describe(&self) -> String {
        if self.count() == 0 {
            return String::new();
        }
        let mut parts = Vec::new();
        if !self.unreadable.is_empty() {
            let why: Vec<String> = self
                .unreadable
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            parts.push(format!("unreadable ({})", why.join(", ")));
        }
        if let Some((stamp, why)) = self.rejected.first() {
            parts.push(format!(
                "rejected by a stage {} (first: {stamp:.6}: {why})",
                self.rejected.len()
            ));
        }
        format!("{} frames: {}", self.count(), parts.join(", "))
    }
}

impl SequenceResult {
    /// The tracked poses, in TUM's format for trajectory files.
    pub fn trajectory(&self) -> Vec<StampedPose> {
        self.frames
            .iter()
            .map(|f| StampedPose {
                stamp: f.stamp,
                t_world_camera: f.t_world_camera.se3(),
            })
            .collect()
    }

    /// The true poses the dataset has.
    pub fn true_trajectory(&self) -> Vec<StampedPose> {
        self.frames
            .iter()
            .filter_map(|f| {
                f.true_pose.map(|p| StampedPose {
                    stamp: f.stamp,
                    t_world_camera: p.se3(),
                })
            })
            .collect()
    }
}

/// The whole results.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultsFile {
    pub schema_version: u32,
    /// `fast` or `full` (docs/evaluation.md, The evaluation suite).
    pub mode: String,
    pub sequences: Vec<SequenceResult>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_record_round_trips() {
        let t = Se3::new(DQuat::from_rotation_y(0.4), DVec3::new(1.0, 2.0, 3.0));
        let back = PoseRecord::from(t).se3();
        assert!(back.translation.distance(t.translation) < 1e-12);
        assert!(back.rotation_angle_to(&t) < 1e-9);
    }

    #[test]
    fn missing_values_are_null_in_json() {
        let rec = FrameRecord {
            index: 0,
            stamp: Stamp::from_secs_f64(1.5),
            t_world_camera: Se3::IDENTITY.into(),
            tracking: "tracking".into(),
            estimate: Some(LightRecord::from(&LightEstimate::default())),
            no_estimate: None,
            true_pose: None,
            true_light: None,
            angle_error_deg: None,
            position_error_m: None,
            depth: None,
            ar: None,
            ar_true_light: None,
            ar_paper: None,
            ar_pasted: None,
        };
        let mut json = serde_json::to_value(&rec).unwrap();
        assert!(json["angle_error_deg"].is_null());
        assert_eq!(json["estimate"]["sh_world"].as_array().unwrap().len(), 16);
        assert_eq!(json["t_world_camera"]["rotation_xyzw"][3], 1.0);
        let back: FrameRecord = serde_json::from_value(json.clone()).unwrap();
        assert_eq!(back, rec);
        // A results.json without the paper's scores (an older run) still reads: a field added,
        // none changed meaning, so the schema version stays.
        json.as_object_mut().unwrap().remove("ar_paper");
        let back: FrameRecord = serde_json::from_value(json).unwrap();
        assert_eq!(back.ar_paper, None);
    }
}
