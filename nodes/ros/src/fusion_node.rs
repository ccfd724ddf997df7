//! The fusion-and-tracking node (Section 4, "Reconstruct"/"Surface"): integrates each depth frame
//! into the volume V at the ICP-tracked pose and publishes the pose (`/tf` world → camera optical
//! frame, `fusion/pose`), the tracking state (`fusion/status`), Gv (`fusion/gbuffer`) and the
//! auxiliary orthographic buffers (`fusion/aux_gbuffers`). The first pose comes from the source's
//! ground truth of that stamp when it publishes one (`ground_truth/pose`), else from
//! `initial_pose`; a message on `fusion/reset` clears the volume and starts over. The
//! estimate on `illumination/light` places the light-view buffer. With
//! `tracking.photometric_weight` > 0 the color of each frame (`camera/color/image_raw`, paired by
//! stamp; optional while no color publisher runs) adds the photometric term to tracking.
use crate::camera_input::{self, CameraInlet, ImageKind};
use crate::diagnostics::{Level, Monitor};
use crate::driver::{self, StageLoop, Subscription};
use crate::fusion_outputs::FusionOutputs;
use crate::intake::{Intake, Set};
use crate::runner::{self, NodeError, NodeOptions, StageNode};
use crate::sync::{ExactSync, Stamped};
use crate::{convert, qos};
use arlight_core::Stamp;
use arlight_core::{ColorImage, DepthImage, Intrinsics, Se3};
use arlight_fusion::{
    Fusion, FusionConfig, FusionInput, FusionOutput, LightFeedback, TrackingStatus,
};
use futures::{FutureExt, Stream, StreamExt};
use glam::DVec3;
use r2r::{arlight_msgs, geometry_msgs, sensor_msgs};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

enum Part {
    Depth(DepthImage, String),
    Info(Intrinsics),
    Pose(Se3),
    Color(ColorImage),
}
/// The camera inputs (raw, or image_transport's compressed twins: [`camera_input`]).
const DEPTH_TOPIC: &str = "camera/depth/image";
const COLOR_TOPIC: &str = "camera/color/image_raw";
const DEPTH: usize = 0;
const INFO: usize = 1;
const POSE: usize = 2;
const COLOR: usize = 3;

/// One complete input set.
struct Frame {
    stamp: Stamp,
    depth: DepthImage,
    /// The depth camera's frame id: the child frame of the published pose, the frame of Gv.
    frame_id: String,
    intrinsics: Intrinsics,
    /// The source's ground-truth pose of this stamp, awaited until the first frame bootstraps.
    first_pose: Option<Se3>,
    /// Ic, for the photometric term.
    color: Option<ColorImage>,
}

impl Frame {
    /// The frame of a set the synchroniser released; none without its depth and intrinsics.
    fn from_set((stamp, [d, i, p, c]): Set<Part, 4>) -> Option<Self> {
        let (Some(Part::Depth(depth, frame_id)), Some(Part::Info(intrinsics))) = (d, i) else {
            return None;
        };
        Some(Self {
            stamp,
            depth,
            frame_id,
            intrinsics,
            first_pose: match p {
                Some(Part::Pose(t)) => Some(t),
                _ => None,
            },
            color: match c {
                Some(Part::Color(c)) => Some(c),
                _ => None,
            },
        })
    }
}

/// The stage and what the node keeps beside it, all made from the parameters: a parameter
/// change rebuilds it, `fusion/reset` clears it.
struct FusionState {
    fusion: Fusion,
    /// The estimates of `illumination/light` that place the light-view buffer.
    feedback: LightFeedback,
    /// How long a due light view waits for its estimate.
    light_wait: Duration,
    /// A frame has been fused since the start or the last rebuild or reset; until then the next
    /// frame waits for the source's ground-truth pose of its stamp.
    bootstrapped: bool,
}

impl FusionState {
    fn new(config: FusionConfig) -> Result<Self, arlight_fusion::SetupError> {
        Ok(Self {
            fusion: Fusion::new(config)?,
            feedback: LightFeedback::new(config.aux.light_lag_frames),
            light_wait: Duration::from_secs_f32(config.aux.light_wait_s),
            bootstrapped: false,
        })
    }

    /// `fusion/reset`: clears V, tracking and the light estimates; the next frame bootstraps
    /// again, from its ground-truth pose when the source has one.
    fn reset(&mut self, light_lag_frames: u32) {
        self.fusion.reset();
        self.feedback = LightFeedback::new(light_lag_frames);
        self.bootstrapped = false;
        tracing::info!("reset: volume and tracking cleared; the next frame bootstraps");
    }
}

/// The `fusion: tracking` level: a lost frame is an ERROR (its pose was kept and it was not
/// integrated), a degenerate one a WARN (some degrees of freedom came from the motion prior).
fn tracking_level(s: TrackingStatus) -> (Level, &'static str) {
    match s {
        TrackingStatus::Bootstrapped => (Level::Ok, "bootstrapped"),
        TrackingStatus::Tracking => (Level::Ok, "tracking"),
        TrackingStatus::Relocalised => (Level::Ok, "relocalised"),
        TrackingStatus::Degenerate => (Level::Warn, "degenerate"),
        TrackingStatus::Lost => (Level::Error, "lost"),
    }
}

/// Runs the node until SIGINT.
pub fn run(options: &NodeOptions) -> Result<(), NodeError> {
    // Parameters set at run time are applied from now on, also while waiting for inputs: the
    // volume and tracking are built from them, so a change starts them over (as `fusion/reset`
    // does).
    let (mut sn, state) =
        runner::start::<FusionConfig, _>("fusion", options, FusionConfig::validate)?
            .accept_live_changes(|c| FusionState::new(*c))?;
    // Publishers first, so subscribers of our outputs can match while we wait for the camera.
    let outputs = FusionOutputs::new(&mut sn)?;
    sn.advertised();
    let depth_topics = [
        DEPTH_TOPIC.into(),
        ImageKind::Depth.compressed_topic(DEPTH_TOPIC),
    ];
    let Some(camera_qos) = sn.wait_for_any_publisher_qos(&depth_topics) else {
        return Ok(());
    };
    let inputs = Inputs::subscribe(&mut sn, camera_qos)?;
    tracing::info!(node = %sn.name(), "fusion node started");
    let node = Fusing {
        outputs,
        inputs,
        sync: ExactSync::new([true, true, false, false], 30),
        ready: VecDeque::new(),
    };
    driver::drive(sn, state, node)
}

/// The node's subscriptions.
struct Inputs {
    depth: CameraInlet,
    info: Subscription<sensor_msgs::msg::CameraInfo>,
    /// Only for the photometric term.
    color: Option<CameraInlet>,
    gt_pose: Subscription<geometry_msgs::msg::PoseStamped>,
    light: Subscription<arlight_msgs::msg::LightEstimate>,
    /// `fusion/reset` (std_msgs/Empty): see `FusionState::reset`.
    reset: Subscription<r2r::std_msgs::msg::Empty>,
}

impl Inputs {
    /// Subscribes to the camera with `camera_qos`, the one its driver offers.
    fn subscribe(
        sn: &mut StageNode<FusionConfig, FusionState>,
        camera_qos: r2r::QosProfile,
    ) -> Result<Self, r2r::Error> {
        let depth = camera_input::subscribe(sn, DEPTH_TOPIC, ImageKind::Depth, camera_qos.clone())?;
        let info = sn.node.subscribe::<sensor_msgs::msg::CameraInfo>(
            "camera/depth/camera_info",
            camera_qos.clone(),
        )?;
        // Color only for the photometric term (set at start: a live change of the weight to or
        // from 0 applies after a restart).
        let color = if sn.config.tracking.photometric_weight > 0.0 {
            Some(camera_input::subscribe(
                sn,
                COLOR_TOPIC,
                ImageKind::Color,
                camera_qos,
            )?)
        } else {
            None
        };
        let n = &mut sn.node;
        Ok(Self {
            depth,
            info: Box::new(info),
            color,
            gt_pose: Box::new(n.subscribe::<geometry_msgs::msg::PoseStamped>(
                "ground_truth/pose",
                qos::lossless(),
            )?),
            light: Box::new(n.subscribe::<arlight_msgs::msg::LightEstimate>(
                "illumination/light",
                qos::stage_output(),
            )?),
            reset: Box::new(
                n.subscribe::<r2r::std_msgs::msg::Empty>("fusion/reset", qos::lossless())?,
            ),
        })
    }
}

/// The node beside its stage.
struct Fusing {
    outputs: FusionOutputs,
    inputs: Inputs,
    sync: ExactSync<Part, 4>,
    /// The frames this tick completed, not yet fused.
    ready: VecDeque<Frame>,
}

impl StageLoop for Fusing {
    type Config = FusionConfig;
    type Stage = FusionState;
    type Frame = Frame;
    type Output = ();

    fn take_inputs(
        &mut self,
        sn: &mut StageNode<FusionConfig, FusionState>,
        state: &mut FusionState,
    ) -> Result<(), NodeError> {
        let inputs = &mut self.inputs;
        if let Some(Some(_)) = inputs.reset.next().now_or_never() {
            while let Some(Some(_)) = inputs.reset.next().now_or_never() {}
            state.reset(sn.config.aux.light_lag_frames);
        }
        // Until the first frame is bootstrapped, wait for the source's ground-truth pose of the
        // same stamp when the source publishes one.
        self.sync.set_required(
            POSE,
            !state.bootstrapped && sn.has_publisher("ground_truth/pose"),
        );
        self.sync.set_required(
            COLOR,
            inputs.color.is_some()
                && camera_input::published(sn, COLOR_TOPIC, ImageKind::Color).is_some(),
        );
        take_light(&mut sn.diag, &mut inputs.light, &mut state.feedback);
        camera_input::watch(sn, DEPTH_TOPIC, ImageKind::Depth);
        let mut intake = Intake::new(&mut self.sync, &mut sn.diag);
        intake.take(DEPTH_TOPIC, &mut inputs.depth, DEPTH, |m| {
            convert::depth_from_msg(&*m.image()?).map(|d| Part::Depth(d, m.frame_id().to_owned()))
        });
        intake.take("camera/depth/camera_info", &mut inputs.info, INFO, |m| {
            convert::camera_info_from_msg(m).map(Part::Info)
        });
        intake.take("ground_truth/pose", &mut inputs.gt_pose, POSE, |m| {
            convert::pose_from_msg(&m.pose).map(Part::Pose)
        });
        if let Some(color) = inputs.color.as_mut() {
            intake.take(COLOR_TOPIC, color, COLOR, |m| {
                convert::color_from_msg(&*m.image()?).map(Part::Color)
            });
        }
        let mut ready = intake.finish();
        while let Some(set) = self.sync.take_stale(3) {
            ready.push(set);
        }
        self.ready
            .extend(ready.into_iter().filter_map(Frame::from_set));
        Ok(())
    }

    fn next_frame(
        &mut self,
        _: &mut StageNode<FusionConfig, FusionState>,
    ) -> Result<Option<Frame>, NodeError> {
        Ok(self.ready.pop_front())
    }

    /// Fuses `frame` into V and publishes what came of it; a frame the stage cannot fuse is
    /// logged and skipped (its outputs are not published, the node runs on).
    fn process(
        &mut self,
        sn: &mut StageNode<FusionConfig, FusionState>,
        state: &mut FusionState,
        frame: Frame,
    ) -> Result<(), NodeError> {
        let stamp = frame.stamp;
        let light_direction = light_view_direction(sn, state, &mut self.inputs.light, stamp);
        let mut out = match state.fusion.fuse(FusionInput {
            depth: frame.depth,
            intrinsics: frame.intrinsics,
            first_pose: frame.first_pose,
            light_direction,
            color: frame.color,
        }) {
            Ok(out) => out,
            Err(e) => {
                tracing::warn!("frame {stamp} not fused: {e}");
                return Ok(());
            }
        };
        state.bootstrapped = true;
        self.outputs.publish(&mut out, stamp, &frame.frame_id)?;
        sn.diag.output(stamp);
        sn.diag.hardware_id(&frame.frame_id);
        record_tracking(&mut sn.diag, &out, stamp);
        Ok(())
    }

    fn rebuilt(&mut self) {
        tracing::info!("fusion rebuilt with the new parameters; the next frame bootstraps");
    }

    fn stopped(self) {
        tracing::info!("fusion node stopped");
    }
}

/// The light direction that places the light view of frame `stamp`, when one is due. It follows
/// the estimate of an earlier frame (`aux.light_lag_frames`); while an illumination node runs,
/// the frame waits (at most `aux.light_wait_s`) for that estimate, so the view is the same
/// however late the illumination stage runs.
fn light_view_direction(
    sn: &mut StageNode<FusionConfig, FusionState>,
    state: &mut FusionState,
    light: &mut (impl Stream<Item = arlight_msgs::msg::LightEstimate> + Unpin),
    stamp: Stamp,
) -> Option<DVec3> {
    let due = state.fusion.updates_aux_next();
    if due && sn.has_publisher("illumination/light") {
        let wait = state.light_wait;
        let deadline = Instant::now() + wait;
        while !state.feedback.has_wanted() && Instant::now() < deadline && !sn.shutting_down() {
            sn.spin(Duration::from_millis(5));
            take_light(&mut sn.diag, light, &mut state.feedback);
        }
        if !state.feedback.has_wanted() {
            tracing::warn!("light estimate not in after {wait:?}: frame {stamp} places its light view with an older one");
        }
    }
    let light = state.feedback.next_frame(stamp);
    if let (true, Some((from, _))) = (due, light) {
        tracing::info!("light view of frame {stamp} follows the estimate of {from}");
    }
    light.map(|(_, d)| d)
}

/// The `fusion: tracking` status of the frame fused at `stamp`, and a warning in the log when it
/// was not tracked cleanly.
fn record_tracking(diag: &mut Monitor, out: &FusionOutput, stamp: Stamp) {
    if !matches!(
        out.status,
        TrackingStatus::Tracking | TrackingStatus::Bootstrapped
    ) {
        tracing::warn!(status = ?out.status, "tracking at {stamp}");
    }
    let (level, state) = tracking_level(out.status);
    // No alignment on a bootstrapped frame.
    let (icp, na) = (out.icp.as_ref(), || "n/a".to_owned());
    diag.state(
        "tracking",
        level,
        format!("{state} (frame {stamp})"),
        &[
            ("state", state.to_owned()),
            ("rmse_m", icp.map_or_else(na, |r| format!("{:.5}", r.rmse))),
            (
                "inlier_ratio",
                icp.map_or_else(na, |r| format!("{:.3}", r.inlier_ratio)),
            ),
            (
                "condition",
                icp.map_or_else(na, |r| format!("{:.3e}", r.condition)),
            ),
            ("integrated", out.status.integrates().to_string()),
        ],
    );
}

/// Hands the light estimates that came back to `feedback`; the malformed ones are logged,
/// dropped and counted on `illumination/light`.
fn take_light(
    diag: &mut Monitor,
    light: &mut (impl Stream<Item = arlight_msgs::msg::LightEstimate> + Unpin),
    feedback: &mut LightFeedback,
) {
    let mut malformed = 0;
    while let Some(Some(m)) = light.next().now_or_never() {
        match convert::light_from_msg(&m) {
            Ok(l) => feedback.offer(m.stamp(), l.trusted_direction_world()),
            Err(e) => {
                malformed += 1;
                tracing::warn!("ignoring a malformed light estimate: {e}");
            }
        }
    }
    diag.malformed("illumination/light", malformed);
}
