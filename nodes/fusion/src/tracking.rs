//! Camera tracking with loss detection and relocalisation (KinectFusion tracks frame to model;
//! the paper relies on the volume for "camera tracking and re-localization", Section 3).
//!
//! Every frame is aligned by [`IcpTracker`] to V's raycast from the last good pose. The result is
//! believed only if the system was well conditioned, enough of the frame associated
//! (`min_inlier_ratio`), the residual is small (`max_rmse`), ICP settled (`max_final_step`) and the
//! step from the last good pose is one a hand-held camera makes in a frame (`max_step_*`). Otherwise:
//! - an ill-conditioned system is **degenerate**: the pose stays at the last good one, nothing is
//!   integrated, and the next frame tries again;
//! - anything else is **lost**: the pose stays, nothing is integrated (a wrong pose would write
//!   the frame into V at the wrong place), and every following frame tries to relocalise by
//!   aligning to V's raycast from the last good pose and from a few past keyframe poses.
use crate::config::TrackingConfig;
use crate::icp::{IcpOutcome, IcpResult, IcpTracker};
use crate::pyramid::DepthPyramid;
use arlight_core::{GBuffer, Se3};
use std::collections::VecDeque;
use tracing::{info, warn};

/// What tracking made of a frame (the node publishes it on its status topic).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackingStatus {
    /// First frame after start or reset: the pose came from the source or the config.
    Bootstrapped,
    /// Aligned and integrated.
    Tracking,
    /// The scene does not constrain all six degrees of freedom; the pose was kept.
    Degenerate,
    /// Alignment failed; the pose was kept and the frame not integrated.
    Lost,
    /// Aligned again after a loss (and integrated).
    Relocalised,
}

impl TrackingStatus {
    /// Whether the frame's pose is trusted enough to integrate it into V.
    pub fn integrates(self) -> bool {
        matches!(
            self,
            Self::Bootstrapped | Self::Tracking | Self::Relocalised
        )
    }
}

/// One frame's tracking result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingReport {
    pub status: TrackingStatus,
    pub t_world_camera: Se3,
    /// The alignment that decided the status (the accepted one when relocalised); `None` when
    /// bootstrapped.
    pub icp: Option<IcpResult>,
}

/// Tracking state across frames.
#[derive(Debug, Clone)]
pub struct Tracker {
    icp: IcpTracker,
    config: TrackingConfig,
    last_good: Option<Se3>,
    keyframes: VecDeque<Se3>,
    lost: bool,
}

impl Tracker {
    pub fn new(config: &TrackingConfig) -> Self {
        Self {
            icp: IcpTracker::new(config),
            config: *config,
            last_good: None,
            keyframes: VecDeque::new(),
            lost: false,
        }
    }

    /// The last pose tracking believed; `None` before the first frame.
    pub fn last_good(&self) -> Option<Se3> {
        self.last_good
    }

    /// Whether tracking is lost (relocalising).
    pub fn is_lost(&self) -> bool {
        self.lost
    }

    /// Starts (or restarts) tracking at `t_world_camera`, forgetting keyframes.
    pub fn bootstrap(&mut self, t_world_camera: Se3) -> TrackingReport {
        self.last_good = Some(t_world_camera);
        self.keyframes.clear();
        self.keyframes.push_front(t_world_camera);
        self.lost = false;
        TrackingReport {
            status: TrackingStatus::Bootstrapped,
            t_world_camera,
            icp: None,
        }
    }

    /// Tracks `frame` against `predicted`, V's raycast from [`Self::last_good`]; while lost,
    /// `raycast_at` supplies the raycasts from keyframe poses. Before any bootstrap the frame is
    /// bootstrapped at the identity.
    pub fn track(
        &mut self,
        frame: &DepthPyramid,
        predicted: &GBuffer,
        mut raycast_at: impl FnMut(&Se3) -> GBuffer,
    ) -> TrackingReport {
        let Some(last_good) = self.last_good else {
            return self.bootstrap(Se3::IDENTITY);
        };
        let result = self.icp.align(frame, predicted, last_good);
        if !self.lost {
            return match self.judge(&result, &last_good) {
                Verdict::Accept => self.accept(result, TrackingStatus::Tracking),
                Verdict::Degenerate => {
                    warn!(
                        condition = result.condition,
                        "fusion: degenerate scene, pose kept"
                    );
                    self.keep(result, TrackingStatus::Degenerate)
                }
                Verdict::Reject => {
                    warn!(
                        inlier_ratio = result.inlier_ratio,
                        rmse = result.rmse,
                        "fusion: tracking lost, relocalising from the last good pose"
                    );
                    self.lost = true;
                    self.keep(result, TrackingStatus::Lost)
                }
            };
        }
        if self.judge(&result, &last_good) == Verdict::Accept {
            return self.relocalised(result);
        }
        let candidates: Vec<Se3> = self
            .keyframes
            .iter()
            .copied()
            .filter(|k| *k != last_good)
            .collect();
        for pose in candidates {
            let model = raycast_at(&pose);
            let candidate = self.icp.align(frame, &model, pose);
            if self.judge(&candidate, &pose) == Verdict::Accept {
                return self.relocalised(candidate);
            }
        }
        self.keep(result, TrackingStatus::Lost)
    }

    fn judge(&self, r: &IcpResult, from: &Se3) -> Verdict {
        let c = &self.config;
        match r.outcome {
            IcpOutcome::Degenerate => return Verdict::Degenerate,
            IcpOutcome::TooFewPairs | IcpOutcome::NotConverged => return Verdict::Reject,
            IcpOutcome::Converged => {}
        }
        let step = r.t_world_camera.translation.distance(from.translation);
        let turn = r.t_world_camera.rotation_angle_to(from).to_degrees();
        if r.inlier_ratio >= c.min_inlier_ratio
            && r.rmse <= c.max_rmse
            && step <= c.max_step_translation as f64
            && turn <= c.max_step_rotation_deg as f64
        {
            Verdict::Accept
        } else {
            Verdict::Reject
        }
    }

    fn accept(&mut self, result: IcpResult, status: TrackingStatus) -> TrackingReport {
        let pose = result.t_world_camera;
        self.last_good = Some(pose);
        self.lost = false;
        let far = self.keyframes.front().is_none_or(|k| {
            k.translation.distance(pose.translation) >= self.config.keyframe_spacing as f64
        });
        if far {
            self.keyframes.push_front(pose);
            self.keyframes.truncate(self.config.keyframes as usize + 1);
        }
        TrackingReport {
            status,
            t_world_camera: pose,
            icp: Some(result),
        }
    }

    fn relocalised(&mut self, result: IcpResult) -> TrackingReport {
        info!(rmse = result.rmse, "fusion: relocalised");
        self.accept(result, TrackingStatus::Relocalised)
    }

    fn keep(&self, result: IcpResult, status: TrackingStatus) -> TrackingReport {
        TrackingReport {
            status,
            t_world_camera: self.last_good.unwrap_or(Se3::IDENTITY),
            icp: Some(result),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Accept,
    Degenerate,
    Reject,
}
