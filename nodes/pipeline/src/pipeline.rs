//! One frame through every stage, in memory. The inputs are paired as the nodes pair them:
//! - fusion bootstraps from the frame's ground-truth pose when the source has one (the fusion
//!   node waits for `ground_truth/pose` of the first stamp);
//! - the depth filter gets this frame's Gv, and the tracked pose;
//! - the illumination stage gets this frame's Gr and the latest auxiliary buffers fusion made
//!   at or before this frame (the node pairs `fusion/aux_gbuffers` by stamp the same way);
//! - fusion's light-view buffer follows the trusted estimate of `aux.light_lag_frames` frames
//!   earlier ([`LightFeedback`]), the rule the fusion node follows on the graph's one upstream
//!   edge;
//! - the compositor gets this frame's Gr, the same auxiliary buffers and this frame's estimate
//!   (the node pairs `filter/gbuffer` with `illumination/light` by exact stamp); a frame without
//!   an estimate gets no AR frame, as the node publishes none.
use crate::config::PipelineConfig;
use crate::error::PipelineError;
use arlight_compositor::{Composite, Compositor, CompositorInput};
use arlight_core::{GBuffer, Intrinsics, LightEstimate, LightValidity, Se3};
use arlight_depth_filter::{DepthFilter, FilterInput};
use arlight_fusion::{Fusion, FusionInput, FusionOutput, LightFeedback, TrackingStatus};
use arlight_illumination::{IlluminationInput, LightEstimator};
use arlight_sensor::RgbdFrame;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Wall time each stage took on one frame (the benchmark's per-stage numbers).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    pub fusion: Duration,
    pub depth_filter: Duration,
    pub illumination: Duration,
    pub compositor: Duration,
}

impl StageTimes {
    pub fn total(&self) -> Duration {
        self.fusion + self.depth_filter + self.illumination + self.compositor
    }
}

/// Everything the stages made of one frame.
#[derive(Debug, Clone)]
pub struct FrameResult {
    /// The frame as the source gave it (color, Dc, ground truth).
    pub frame: RgbdFrame,
    /// Fusion's pose, status, ICP report, Gv and (on update frames) the auxiliary buffers.
    pub fusion: FusionOutput,
    /// Gr from the depth filter.
    pub gr: GBuffer,
    /// The auxiliary buffers the light estimate and the compositor used (fusion's latest).
    pub aux: Arc<Vec<GBuffer>>,
    /// The light estimate; `Err` says why this frame has none (too few samples, …), as the
    /// illumination node logs it and publishes nothing.
    pub light: Result<LightEstimate, String>,
    /// The AR frame; `None` without an estimate or with the compositor off
    /// ([`Pipeline::without_compositor`]), `Some(Err)` says why the compositor refused the frame.
    pub composite: Option<Result<Composite, String>>,
    pub times: StageTimes,
}

/// The stages and the state the graph keeps between frames.
pub struct Pipeline {
    fusion: Fusion,
    filter: DepthFilter,
    estimator: LightEstimator,
    compositor: Option<Compositor>,
    /// The auxiliary buffers of fusion's latest update.
    aux: Arc<Vec<GBuffer>>,
    /// The estimates that place fusion's light view.
    feedback: LightFeedback,
    frames: usize,
}

impl Pipeline {
    /// Builds every stage from its section; an impossible parameter names its stage.
    pub fn new(config: &PipelineConfig) -> Result<Self, PipelineError> {
        let invalid = |stage| {
            move |e: &dyn std::fmt::Display| PipelineError::Invalid {
                stage,
                reason: e.to_string(),
            }
        };
        Ok(Self {
            fusion: Fusion::new(config.fusion).map_err(|e| invalid("fusion")(&e))?,
            filter: DepthFilter::new(config.depth_filter)
                .map_err(|e| invalid("depth_filter")(&e))?,
            estimator: LightEstimator::new(config.illumination)?,
            compositor: Some(Compositor::new(config.compositor.clone())?),
            aux: Arc::default(),
            feedback: LightFeedback::new(config.fusion.aux.light_lag_frames),
            frames: 0,
        })
    }

    /// The pipeline without its last stage, for runs that only need the light and the poses
    /// (the evaluation harness): compositing a full frame costs more than estimating the light.
    pub fn without_compositor(mut self) -> Self {
        self.compositor = None;
        self
    }

    /// Frames processed so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Runs one frame of camera `intrinsics` through fusion, the depth filter, the light
    /// estimate and the compositor. A fusion or filter error ends this frame only (the next one
    /// is processed).
    pub fn process(
        &mut self,
        frame: RgbdFrame,
        intrinsics: Intrinsics,
    ) -> Result<FrameResult, PipelineError> {
        // The benchmark's frame ([`crate::bench`]): what no stage span covers is hand-over.
        let _span = tracing::info_span!("frame", n = self.frames).entered();
        let t0 = Instant::now();
        let fusion = self.fusion.fuse(FusionInput {
            depth: frame.depth.clone(),
            intrinsics,
            first_pose: frame.ground_truth.as_ref().map(|g| g.t_world_camera),
            light_direction: self.feedback.next_frame(frame.stamp).map(|(_, d)| d),
            // The node pairs camera/color/image_raw with the depth by stamp for the photometric
            // term (fusion ignores it with `tracking.photometric_weight: 0`, as the node then
            // does not subscribe to it).
            color: Some(frame.color.clone()),
        })?;
        let t1 = Instant::now();
        let gr = self.filter.filter(FilterInput {
            depth: frame.depth.clone(),
            color: frame.color.clone(),
            intrinsics,
            t_world_camera: fusion.t_world_camera,
            volume: Some(Arc::clone(&fusion.gv)),
        })?;
        let t2 = Instant::now();
        if !fusion.aux.is_empty() {
            self.aux = Arc::new(fusion.aux.clone());
        }
        let t_world_camera: Se3 = gr.t_world_view;
        let light = self
            .estimator
            .estimate(IlluminationInput {
                gr: gr.clone(),
                aux: Arc::clone(&self.aux),
                t_world_camera,
                stamp: frame.stamp,
            })
            .map(|mut l| {
                let lost = fusion.status == TrackingStatus::Lost;
                l.validity = LightValidity::judge(l.confidence, lost);
                l
            })
            .map_err(|e| e.to_string());
        let t3 = Instant::now();
        // The node receives nothing for a frame without an estimate: offer nothing either.
        if let Ok(l) = &light {
            self.feedback
                .offer(frame.stamp, l.trusted_direction_world());
        }
        let composite = match (&self.compositor, &light) {
            (Some(c), Ok(l)) => Some(
                c.composite(&CompositorInput {
                    gr: gr.clone(),
                    aux: Arc::clone(&self.aux),
                    light: l.clone(),
                })
                .map_err(|e| e.to_string()),
            ),
            _ => None,
        };
        let t4 = Instant::now();
        self.frames += 1;
        Ok(FrameResult {
            frame,
            fusion,
            gr,
            aux: Arc::clone(&self.aux),
            light,
            composite,
            times: StageTimes {
                fusion: t1 - t0,
                depth_filter: t2 - t1,
                illumination: t3 - t2,
                compositor: t4 - t3,
            },
        })
    }
}
