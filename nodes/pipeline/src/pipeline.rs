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
//!
//! [`Pipeline::push`] overlaps consecutive frames as the graph's processes do: the light
//! estimate and the compositor of frame k run beside fusion and the depth filter of frame k + 1
//! (`rayon::join`). No input changes: fusion's light view of frame k + 1 follows the estimate
//! of frame k + 1 − `light_lag_frames`, already in when the lag is at least 2, and each stage
//! still sees its frames in order, so the results equal [`Pipeline::process`]'s frame for frame.
//! With a lag of 1 fusion needs frame k's estimate, and `push` runs the frames one after the
//! other.
use crate::config::PipelineConfig;
use crate::error::PipelineError;
use arlight_compositor::{Composite, Compositor, CompositorInput};
use arlight_core::{GBuffer, Intrinsics, LightEstimate, LightValidity, Se3, Stamp};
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

/// Fusion's and the depth filter's share of one frame: what the light estimate and the
/// compositor take from it.
struct Reconstructed {
    frame: RgbdFrame,
    fusion: FusionOutput,
    gr: GBuffer,
    /// Fusion's latest auxiliary buffers as of this frame.
    aux: Arc<Vec<GBuffer>>,
    times: StageTimes,
}

/// The stages that track, fuse and filter a frame, and the state they keep between frames.
struct Reconstruction {
    fusion: Fusion,
    filter: DepthFilter,
    /// The auxiliary buffers of fusion's latest update.
    aux: Arc<Vec<GBuffer>>,
    /// The estimates that place fusion's light view.
    feedback: LightFeedback,
}

impl Reconstruction {
    fn run(
        &mut self,
        frame: RgbdFrame,
        intrinsics: Intrinsics,
    ) -> Result<Reconstructed, PipelineError> {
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
        Ok(Reconstructed {
            frame,
            fusion,
            gr,
            aux: Arc::clone(&self.aux),
            times: StageTimes {
                fusion: t1 - t0,
                depth_filter: t2 - t1,
                ..StageTimes::default()
            },
        })
    }
}

/// The stages that light and composite a frame.
struct Shading {
    estimator: LightEstimator,
    compositor: Option<Compositor>,
}

impl Shading {
    fn run(&mut self, r: Reconstructed) -> FrameResult {
        let t2 = Instant::now();
        let t_world_camera: Se3 = r.gr.t_world_view;
        // Gr goes to the estimator shared and comes back whole (it keeps no reference, and the
        // pose it sets is Gr's own), then into the compositor's input and out again: no copy.
        let shared = Arc::new(r.gr);
        let light = self
            .estimator
            .estimate(IlluminationInput {
                gr: Arc::clone(&shared),
                aux: Arc::clone(&r.aux),
                t_world_camera,
                stamp: r.frame.stamp,
            })
            .map(|mut l| {
                let lost = r.fusion.status == TrackingStatus::Lost;
                l.validity = LightValidity::judge(l.confidence, lost);
                l
            })
            .map_err(|e| e.to_string());
        let gr = Arc::unwrap_or_clone(shared);
        let t3 = Instant::now();
        let (gr, composite) = match (&self.compositor, &light) {
            (Some(c), Ok(l)) => {
                let input = CompositorInput {
                    gr,
                    aux: Arc::clone(&r.aux),
                    light: l.clone(),
                };
                let composite = c.composite(&input).map_err(|e| e.to_string());
                (input.gr, Some(composite))
            }
            _ => (gr, None),
        };
        let t4 = Instant::now();
        FrameResult {
            frame: r.frame,
            fusion: r.fusion,
            gr,
            aux: r.aux,
            light,
            composite,
            times: StageTimes {
                illumination: t3 - t2,
                compositor: t4 - t3,
                ..r.times
            },
        }
    }
}

/// A frame fusion or the depth filter rejected (the next one is processed).
#[derive(Debug)]
pub struct Rejected {
    pub stamp: Stamp,
    pub error: PipelineError,
}

/// The stages and the state the graph keeps between frames.
pub struct Pipeline {
    reconstruction: Reconstruction,
    shading: Shading,
    /// A frame [`Pipeline::push`] reconstructed whose light and AR frame are still to come.
    pending: Option<Reconstructed>,
    /// Whether `push` may overlap frames (module docs: a light lag of at least 2).
    overlap: bool,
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
        let lag = config.fusion.aux.light_lag_frames;
        Ok(Self {
            reconstruction: Reconstruction {
                fusion: Fusion::new(config.fusion).map_err(|e| invalid("fusion")(&e))?,
                filter: DepthFilter::new(config.depth_filter)
                    .map_err(|e| invalid("depth_filter")(&e))?,
                aux: Arc::default(),
                feedback: LightFeedback::new(lag),
            },
            shading: Shading {
                estimator: LightEstimator::new(config.illumination)?,
                compositor: Some(Compositor::new(config.compositor.clone())?),
            },
            pending: None,
            overlap: lag >= 2,
            frames: 0,
        })
    }

    /// The pipeline without its last stage, for runs that only need the light and the poses
    /// (the evaluation harness): compositing a full frame costs more than estimating the light.
    pub fn without_compositor(mut self) -> Self {
        self.shading.compositor = None;
        self
    }

    /// The pipeline with [`Pipeline::push`] running one frame after the other, so that every
    /// stage's span lies inside its frame's (the benchmark's Table 1, [`crate::bench`]).
    pub fn one_frame_at_a_time(mut self) -> Self {
        self.overlap = false;
        self
    }

    /// Frames processed so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Runs one frame of camera `intrinsics` through fusion, the depth filter, the light
    /// estimate and the compositor. A fusion or filter error ends this frame only (the next one
    /// is processed). Call [`Pipeline::finish`] first if frames were pushed.
    pub fn process(
        &mut self,
        frame: RgbdFrame,
        intrinsics: Intrinsics,
    ) -> Result<FrameResult, PipelineError> {
        debug_assert!(
            self.pending.is_none(),
            "process after push: call finish first, or a frame is shaded out of order"
        );
        // The benchmark's frame ([`crate::bench`]): what no stage span covers is hand-over.
        let _span = tracing::info_span!("frame", n = self.frames).entered();
        let reconstructed = self.reconstruction.run(frame, intrinsics)?;
        Ok(self.shade(reconstructed))
    }

    /// Takes the next frame and returns the frames finished meanwhile, in order: the previous
    /// frame's result and, if fusion or the filter rejected it, this one's. The last frame's
    /// result comes from [`Pipeline::finish`].
    pub fn push(
        &mut self,
        frame: RgbdFrame,
        intrinsics: Intrinsics,
    ) -> Vec<Result<FrameResult, Rejected>> {
        let stamp = frame.stamp;
        let reject = |error| Rejected { stamp, error };
        if !self.overlap {
            return vec![self.process(frame, intrinsics).map_err(reject)];
        }
        let mut done = Vec::with_capacity(2);
        let next = match self.pending.take() {
            Some(previous) => {
                let (result, next) = rayon::join(
                    || self.shading.run(previous),
                    || self.reconstruction.run(frame, intrinsics),
                );
                done.push(Ok(self.finished(result)));
                next
            }
            None => self.reconstruction.run(frame, intrinsics),
        };
        match next {
            Ok(next) => self.pending = Some(next),
            Err(error) => done.push(Err(reject(error))),
        }
        done
    }

    /// The result of the frame [`Pipeline::push`] still holds.
    pub fn finish(&mut self) -> Option<FrameResult> {
        let pending = self.pending.take()?;
        Some(self.shade(pending))
    }

    fn shade(&mut self, reconstructed: Reconstructed) -> FrameResult {
        let result = self.shading.run(reconstructed);
        self.finished(result)
    }

    /// Hands a frame's estimate back to fusion's light view and counts the frame. The node
    /// receives nothing for a frame without an estimate: nothing is offered then either.
    fn finished(&mut self, result: FrameResult) -> FrameResult {
        if let Ok(l) = &result.light {
            self.reconstruction
                .feedback
                .offer(result.frame.stamp, l.trusted_direction_world());
        }
        self.frames += 1;
        result
    }
}
