//! Camera tracking with loss detection and relocalisation (KinectFusion tracks frame to model;
//! the paper relies on the volume for "camera tracking and re-localization", Section 3).
//!
//! Every frame is aligned by [`IcpTracker`] to V's raycast from the last good pose, starting from
//! the **motion prior**: the constant-velocity prediction T_k = T_{k−1}·(T_{k−2}⁻¹·T_{k−1}) from
//! the last two tracked poses (the last good pose alone after a bootstrap or a loss). The result
//! is believed only if enough of the frame associated (`min_inlier_ratio`), the residual is small
//! (`max_rmse`), ICP settled (`max_final_step`) and the step from the last good pose is one a
//! hand-held camera makes in a frame (`max_step_*`). Then the frame is
//! - **tracked** when every direction was constrained, or
//! - **degenerate** when the scene left some directions unconstrained (a wall, a sphere on a
//!   floor): ICP solved the constrained subspace and those directions follow the prior (solution
//!   remapping, see [`crate::icp`]). The pose is believed and the frame **is integrated**;
//!
//! otherwise it is **lost**: the pose stays, nothing is integrated (a wrong pose would write the
//! frame into V at the wrong place), and every following frame tries to relocalise by aligning to
//! V's raycast from the last good pose and from a few past keyframe poses.
//!
//! **Why a degenerate frame is integrated.** A direction is degenerate when moving the camera
//! along it does not change the residuals of the pairs: the observed surface is (to first order)
//! mapped onto itself — the sphere and the floor by a rotation about the sphere's vertical axis, a
//! wall by a slide within its plane. The pose error the prior leaves lies in exactly those
//! directions, so the frame's depth, placed with that pose, lands on the surface V already has:
//! integrating it refines the surface and cannot smear it, and it is what lets V grow as a camera
//! moves around a symmetric object (keeping the old pose and skipping the frame, as before, left a
//! moving camera behind and lost it). The gates still apply: integration happens only when the
//! constrained part converged with the inlier ratio and residual of a tracked frame, which is
//! what shows that the frame, at that pose, coincides with V; a degenerate alignment that fails
//! them is lost like any other. What the prior cannot know is where the camera really is along
//! the free directions: there the pose drifts with the prior (constant velocity — a camera that
//! slid along a textureless wall and stopped keeps sliding until something constrains it), and
//! geometry that is new to V in such a frame (not among the pairs) is written at that drifted
//! place — consistently with the pose, as any tracking drift is. The status stays `Degenerate`
//! so that consumers know the pose is only partly observed.
use crate::config::TrackingConfig;
use crate::icp::{IcpOutcome, IcpResult, IcpTracker, Photometric};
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
    /// The scene does not constrain all six degrees of freedom: aligned in the constrained ones,
    /// the motion prior in the others, and integrated (see the module docs).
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
            Self::Bootstrapped | Self::Tracking | Self::Degenerate | Self::Relocalised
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
    /// The tracked pose before `last_good` (the motion prior's velocity); `None` after a bootstrap
    /// or a loss.
    previous_good: Option<Se3>,
    keyframes: VecDeque<Se3>,
    lost: bool,
}

impl Tracker {
    pub fn new(config: &TrackingConfig) -> Self {
        Self {
            icp: IcpTracker::new(config),
            config: *config,
            last_good: None,
            previous_good: None,
            keyframes: VecDeque::new(),
            lost: false,
        }
    }

    /// The last pose tracking believed; `None` before the first frame.
    pub fn last_good(&self) -> Option<Se3> {
        self.last_good
    }

    /// The motion prior for the next frame: the constant-velocity prediction from the last two
    /// tracked poses, or the last good pose when there is only one; `None` before the first frame.
    pub fn prediction(&self) -> Option<Se3> {
        let last = self.last_good?;
        Some(match self.previous_good {
            Some(previous) => last * (previous.inverse() * last),
            None => last,
        })
    }

    /// Whether tracking is lost (relocalising).
    pub fn is_lost(&self) -> bool {
        self.lost
    }

    /// Starts (or restarts) tracking at `t_world_camera`, forgetting keyframes.
    pub fn bootstrap(&mut self, t_world_camera: Se3) -> TrackingReport {
        self.last_good = Some(t_world_camera);
        self.previous_good = None;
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
        raycast_at: impl FnMut(&Se3) -> GBuffer,
    ) -> TrackingReport {
        self.track_with(frame, predicted, None, raycast_at)
    }

    /// [`Self::track`] with the photometric term against the previous frame (whose pixels are
    /// `predicted`'s) in the alignment from the motion prior; relocalisation uses depth alone.
    pub fn track_with(
        &mut self,
        frame: &DepthPyramid,
        predicted: &GBuffer,
        photometric: Option<Photometric<'_>>,
        mut raycast_at: impl FnMut(&Se3) -> GBuffer,
    ) -> TrackingReport {
        let (Some(last_good), Some(prior)) = (self.last_good, self.prediction()) else {
            return self.bootstrap(Se3::IDENTITY);
        };
        let result = self.icp.align_with(frame, predicted, prior, photometric);
        if !self.lost {
            return match self.judge(&result, &last_good) {
                Verdict::Accept => self.accept(result, TrackingStatus::Tracking),
                Verdict::Degenerate => {
                    warn!(
                        condition = result.condition,
                        directions = result.degenerate_directions,
                        "fusion: degenerate scene, unconstrained directions follow the motion prior"
                    );
                    self.accept(result, TrackingStatus::Degenerate)
                }
                Verdict::Reject => {
                    warn!(
                        inlier_ratio = result.inlier_ratio,
                        rmse = result.rmse,
                        "fusion: tracking lost, relocalising from the last good pose"
                    );
                    self.lost = true;
                    self.previous_good = None;
                    self.keep(result, TrackingStatus::Lost)
                }
            };
        }
        if self.judge(&result, &last_good) != Verdict::Reject {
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
            if self.judge(&candidate, &pose) != Verdict::Reject {
                return self.relocalised(candidate);
            }
        }
        self.keep(result, TrackingStatus::Lost)
    }

    fn judge(&self, r: &IcpResult, from: &Se3) -> Verdict {
        let c = &self.config;
        let pass = match r.outcome {
            IcpOutcome::Degenerate => Verdict::Degenerate,
            IcpOutcome::TooFewPairs | IcpOutcome::NotConverged => return Verdict::Reject,
            IcpOutcome::Converged => Verdict::Accept,
        };
        let step = r.t_world_camera.translation.distance(from.translation);
        let turn = r.t_world_camera.rotation_angle_to(from).to_degrees();
        if r.inlier_ratio >= c.min_inlier_ratio
            && r.rmse <= c.max_rmse
            && step <= c.max_step_translation as f64
            && turn <= c.max_step_rotation_deg as f64
        {
            pass
        } else {
            Verdict::Reject
        }
    }

    fn accept(&mut self, result: IcpResult, status: TrackingStatus) -> TrackingReport {
        let pose = result.t_world_camera;
        // After a relocalisation the velocity across the gap is unknown.
        self.previous_good = if status == TrackingStatus::Relocalised {
            None
        } else {
            self.last_good
        };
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
    /// Accepted, with directions that followed the prior.
    Degenerate,
    Reject,
}
