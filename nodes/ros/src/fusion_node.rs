//! The fusion-and-tracking node (Section 4, "Reconstruct"/"Surface"): integrates each depth frame
//! into the volume V at the ICP-tracked pose and publishes the pose (`/tf` world → camera optical
//! frame, `fusion/pose`), the tracking state (`fusion/status`), Gv (`fusion/gbuffer`) and the
//! auxiliary orthographic buffers (`fusion/aux_gbuffers`). The first pose comes from the source's
//! ground truth of that stamp when it publishes one (`ground_truth/pose`), else from
//! `initial_pose`; a message on `fusion/reset` clears the volume and starts over. The
//! estimate on `illumination/light` places the light-view buffer. With
//! `tracking.photometric_weight` > 0 the color of each frame (`camera/color/image_raw`, paired by
//! stamp; optional while no color publisher runs) adds the photometric term to tracking.
use crate::diagnostics::Level;
use crate::intake::Intake;
use crate::runner::{self, NodeError};
use crate::sync::{stamp_ns, time_from_ns, ExactSync};
use crate::{convert, qos};
use arlight_core::{frames, ColorImage, DepthImage, Intrinsics, Se3};
use arlight_fusion::{Fusion, FusionConfig, FusionInput, LightFeedback, TrackingStatus};
use futures::{FutureExt, StreamExt};
use r2r::{arlight_msgs, geometry_msgs, sensor_msgs, tf2_msgs};
use std::path::Path;
use std::time::{Duration, Instant};

enum Part {
    Depth(DepthImage, String),
    Info(Intrinsics),
    Pose(Se3),
    Color(ColorImage),
}
const DEPTH: usize = 0;
const INFO: usize = 1;
const POSE: usize = 2;
const COLOR: usize = 3;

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
pub fn run(config_file: Option<&Path>) -> Result<(), NodeError> {
    let mut sn =
        runner::start::<FusionConfig, _>("fusion", "fusion", config_file, FusionConfig::validate)?;
    // Parameters set at run time are applied from now on, also while waiting for inputs.
    sn.accept_live_changes();
    let mut fusion = Fusion::new(sn.config).map_err(|e| NodeError::Invalid {
        node: "fusion".into(),
        reason: e.to_string(),
    })?;
    // Publishers first, so subscribers of our outputs can match while we wait for the camera.
    let n = &mut sn.node;
    let tf = n.create_publisher::<tf2_msgs::msg::TFMessage>("/tf", qos::stage_output())?;
    let pose_pub =
        n.create_publisher::<geometry_msgs::msg::PoseStamped>("fusion/pose", qos::stage_output())?;
    let status_pub = n.create_publisher::<arlight_msgs::msg::TrackingStatus>(
        "fusion/status",
        qos::stage_output(),
    )?;
    let gv_pub =
        n.create_publisher::<arlight_msgs::msg::GBuffer>("fusion/gbuffer", qos::stage_output())?;
    let aux_pub = n.create_publisher::<arlight_msgs::msg::GBufferArray>(
        "fusion/aux_gbuffers",
        qos::latched(),
    )?;
    let Some(camera_qos) = sn.wait_for_publisher_qos("camera/depth/image") else {
        return Ok(());
    };
    let n = &mut sn.node;
    let mut depth =
        n.subscribe::<sensor_msgs::msg::Image>("camera/depth/image", camera_qos.clone())?;
    let mut info = n.subscribe::<sensor_msgs::msg::CameraInfo>(
        "camera/depth/camera_info",
        camera_qos.clone(),
    )?;
    // Color only for the photometric term (set at start: a live change of the weight to or from
    // 0 applies after a restart).
    let mut color = if sn.config.tracking.photometric_weight > 0.0 {
        Some(
            sn.node
                .subscribe::<sensor_msgs::msg::Image>("camera/color/image_raw", camera_qos)?,
        )
    } else {
        None
    };
    let n = &mut sn.node;
    let mut gt_pose =
        n.subscribe::<geometry_msgs::msg::PoseStamped>("ground_truth/pose", qos::lossless())?;
    let mut light =
        n.subscribe::<arlight_msgs::msg::LightEstimate>("illumination/light", qos::stage_output())?;
    let mut sync: ExactSync<Part, 4> = ExactSync::new([true, true, false, false], 30);
    // `fusion/reset` (std_msgs/Empty) clears V and tracking: the next frame bootstraps again,
    // from its ground-truth pose when the source has one.
    let mut reset = n.subscribe::<r2r::std_msgs::msg::Empty>("fusion/reset", qos::lossless())?;
    let mut bootstrapped = false;
    let mut feedback = LightFeedback::new(sn.config.aux.light_lag_frames);
    let mut light_wait = Duration::from_secs_f32(sn.config.aux.light_wait_s);
    tracing::info!(node = %sn.name(), "fusion node started");

    while !sn.shutting_down() {
        sn.spin(Duration::from_millis(50));
        // `ros2 param set`: the volume and tracking are built from the parameters, so a change
        // starts them over (as `fusion/reset` does).
        if let Some(config) = sn.take_change() {
            match Fusion::new(*config) {
                Ok(f) => {
                    fusion = f;
                    feedback = LightFeedback::new(config.aux.light_lag_frames);
                    light_wait = Duration::from_secs_f32(config.aux.light_wait_s);
                    bootstrapped = false;
                    tracing::info!(
                        "fusion rebuilt with the new parameters; the next frame bootstraps"
                    );
                }
                Err(e) => tracing::error!("new parameters not applied: {e}"),
            }
        }
        if let Some(Some(_)) = reset.next().now_or_never() {
            while let Some(Some(_)) = reset.next().now_or_never() {}
            fusion.reset();
            feedback = LightFeedback::new(sn.config.aux.light_lag_frames);
            bootstrapped = false;
            tracing::info!("reset: volume and tracking cleared; the next frame bootstraps");
        }
        // Until the first frame is bootstrapped, wait for the source's ground-truth pose of the
        // same stamp when the source publishes one.
        sync.set_required(POSE, !bootstrapped && sn.has_publisher("ground_truth/pose"));
        sync.set_required(
            COLOR,
            color.is_some() && sn.has_publisher("camera/color/image_raw"),
        );
        let bad_light = take_light(&mut light, &mut feedback);
        sn.diag.malformed("illumination/light", bad_light);
        sn.watch_input("camera/depth/image");
        let mut intake = Intake::new(&mut sync, &mut sn.diag);
        intake.take("camera/depth/image", &mut depth, DEPTH, |m| {
            convert::depth_from_msg(m).map(|d| Part::Depth(d, m.header.frame_id.clone()))
        });
        intake.take("camera/depth/camera_info", &mut info, INFO, |m| {
            convert::camera_info_from_msg(m).map(Part::Info)
        });
        intake.take("ground_truth/pose", &mut gt_pose, POSE, |m| {
            convert::pose_from_msg(&m.pose).map(Part::Pose)
        });
        if let Some(color) = color.as_mut() {
            intake.take("camera/color/image_raw", color, COLOR, |m| {
                convert::color_from_msg(m).map(Part::Color)
            });
        }
        let mut ready = intake.finish();
        while let Some(set) = sync.take_stale(3) {
            ready.push(set);
        }
        for (stamp, [d, i, p, c]) in ready {
            let (Some(Part::Depth(depth, frame_id)), Some(Part::Info(intrinsics))) = (d, i) else {
                continue;
            };
            let first_pose = match p {
                Some(Part::Pose(t)) => Some(t),
                _ => None,
            };
            // A light view is due: wait (bounded) for the estimate it follows, so the view is
            // the same however late the illumination stage runs.
            if fusion.updates_aux_next() && sn.has_publisher("illumination/light") {
                let deadline = Instant::now() + light_wait;
                while !feedback.has_wanted() && Instant::now() < deadline && !sn.shutting_down() {
                    sn.spin(Duration::from_millis(5));
                    let bad_light = take_light(&mut light, &mut feedback);
                    sn.diag.malformed("illumination/light", bad_light);
                }
                if !feedback.has_wanted() {
                    tracing::warn!("light estimate not in after {light_wait:?}: frame {stamp} ns places its light view with an older one");
                }
            }
            let light = feedback.next_frame(stamp as f64 * 1e-9);
            if let (true, Some((from, _))) = (fusion.updates_aux_next(), light) {
                tracing::info!("light view of frame {stamp} ns follows the estimate of {from:.6}");
            }
            let out = match fusion.fuse(FusionInput {
                depth,
                intrinsics,
                first_pose,
                light_direction: light.map(|(_, d)| d),
                color: match c {
                    Some(Part::Color(c)) => Some(c),
                    _ => None,
                },
            }) {
                Ok(out) => out,
                Err(e) => {
                    tracing::warn!("frame {stamp} ns not fused: {e}");
                    continue;
                }
            };
            bootstrapped = true;
            let time = time_from_ns(stamp);
            let secs = stamp as f64 * 1e-9;
            let mut tf_msg =
                convert::tf_message(&out.t_world_camera, secs, frames::WORLD, &frame_id);
            tf_msg.transforms[0].header.stamp = time.clone();
            tf.publish(&tf_msg)?;
            let mut pose = convert::pose_stamped_msg(&out.t_world_camera, secs, frames::WORLD);
            pose.header.stamp = time.clone();
            pose_pub.publish(&pose)?;
            status_pub.publish(&convert::tracking_status_msg(
                out.status,
                out.icp.as_ref(),
                !out.aux.is_empty(),
                time.clone(),
                frames::WORLD,
            ))?;
            if !matches!(
                out.status,
                TrackingStatus::Tracking | TrackingStatus::Bootstrapped
            ) {
                tracing::warn!(status = ?out.status, "tracking at {secs:.6}");
            }
            // The auxiliary buffers before Gv: they must reach the illumination node before
            // the Gr that the depth filter makes from this Gv.
            if !out.aux.is_empty() {
                let mut aux = convert::gbuffer_array_msg(&out.aux, secs, frames::WORLD);
                aux.header.stamp = time.clone();
                for b in &mut aux.buffers {
                    b.header.stamp = time.clone();
                }
                aux_pub.publish(&aux)?;
            }
            let mut gv = convert::gbuffer_msg(&out.gv, secs, &frame_id);
            gv.header.stamp = time.clone();
            gv_pub.publish(&gv)?;
            sn.diag.output(stamp);
            sn.diag.hardware_id(&frame_id);
            let (level, state) = tracking_level(out.status);
            // No alignment on a bootstrapped frame.
            let (icp, na) = (out.icp.as_ref(), || "n/a".to_owned());
            sn.diag.state(
                "tracking",
                level,
                format!("{state} (frame {secs:.6})"),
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
    }
    tracing::info!("fusion node stopped");
    Ok(())
}

/// Hands the light estimates that came back to `feedback`; returns how many were malformed.
fn take_light(
    light: &mut (impl futures::Stream<Item = arlight_msgs::msg::LightEstimate> + Unpin),
    feedback: &mut LightFeedback,
) -> usize {
    let mut malformed = 0;
    while let Some(Some(m)) = light.next().now_or_never() {
        match convert::light_from_msg(&m) {
            Ok(l) => feedback.offer(
                stamp_ns(&m.header.stamp) as f64 * 1e-9,
                l.trusted_direction_world(),
            ),
            Err(e) => {
                malformed += 1;
                tracing::warn!("ignoring a malformed light estimate: {e}");
            }
        }
    }
    malformed
}
