//! Evaluation against a running graph: an ordinary ROS node that listens to what the stages
//! publish — `fusion/pose`, `fusion/status`, `illumination/light` — and to the sensor's
//! `ground_truth/pose` and `ground_truth/light`, pairs them by header stamp (every stage stamps its
//! output with the depth frame's stamp), and turns each frame with an estimate into a record. What
//! it measures is what the graph delivered, DDS included. The noiseless depth is not on the graph,
//! so depth errors are left out here.
use anyhow::{bail, Result};
use arlight_core::{LightEstimate, Se3, Stamp};
use arlight_eval::metrics::angle_deg;
use arlight_eval::{summarise, FrameRecord, LightRecord, SequenceResult};
use arlight_ros::convert::stamp_from_time;
use arlight_ros::{convert, qos, r2r};
use futures::{FutureExt, StreamExt};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// The names fusion/status's `status` codes stand for (arlight_msgs/TrackingStatus).
fn status_name(code: u8) -> String {
    match code {
        0 => "bootstrapped",
        1 => "tracking",
        2 => "degenerate",
        3 => "lost",
        4 => "relocalised",
        _ => "unknown",
    }
    .into()
}

#[derive(Default)]
struct Parts {
    pose: Option<Se3>,
    status: Option<String>,
    estimate: Option<LightEstimate>,
    true_pose: Option<Se3>,
    true_light: Option<LightEstimate>,
}

/// How long to listen.
pub struct Listen {
    /// Stop after this many frames with an estimate.
    pub frames: Option<usize>,
    /// Stop when nothing arrived for this long (after the first estimate), or when no estimate
    /// came at all within 10 times this.
    pub idle: Duration,
}

/// Listens to the graph in namespace `namespace` ("" = the node's own) and returns its frames as
/// a sequence named `name`.
pub fn observe(namespace: &str, name: &str, listen: &Listen) -> Result<SequenceResult> {
    let ctx = r2r::Context::create()?;
    let mut node = r2r::Node::create(ctx, &format!("arlight_eval_{}", std::process::id()), "")?;
    let t = |topic: &str| {
        if namespace.is_empty() {
            topic.to_string()
        } else {
            format!("/{}/{topic}", namespace.trim_matches('/'))
        }
    };
    // Reliable, keep-all, transient-local: every frame, and the history the stages keep for
    // subscribers that match late.
    let q = || qos::lossless().transient_local();
    type Sub<M> = std::pin::Pin<Box<dyn futures::Stream<Item = M>>>;
    let mut pose: Sub<r2r::geometry_msgs::msg::PoseStamped> =
        Box::pin(node.subscribe(&t("fusion/pose"), q())?);
    let mut status: Sub<r2r::arlight_msgs::msg::TrackingStatus> =
        Box::pin(node.subscribe(&t("fusion/status"), q())?);
    let mut light: Sub<r2r::arlight_msgs::msg::LightEstimate> =
        Box::pin(node.subscribe(&t("illumination/light"), q())?);
    let mut true_pose: Sub<r2r::geometry_msgs::msg::PoseStamped> =
        Box::pin(node.subscribe(&t("ground_truth/pose"), q())?);
    let mut true_light: Sub<r2r::arlight_msgs::msg::LightEstimate> =
        Box::pin(node.subscribe(&t("ground_truth/light"), q())?);

    // Subscribed so a sensor holding its first frame for `wait_for_subscribers` counts this
    // evaluator among the depth image's listeners (fusion, depth_filter, and this one); unused.
    let _depth: Sub<r2r::sensor_msgs::msg::Image> =
        Box::pin(node.subscribe(&t("camera/depth/image"), qos::lossless())?);

    let mut by_stamp: BTreeMap<Stamp, Parts> = BTreeMap::new();
    let started = Instant::now();
    let mut last = Instant::now();
    let mut estimates = 0usize;
    loop {
        node.spin_once(Duration::from_millis(20));
        let mut got = false;
        while let Some(Some(m)) = pose.next().now_or_never() {
            let p = by_stamp
                .entry(stamp_from_time(&m.header.stamp))
                .or_default();
            p.pose = convert::pose_from_msg(&m.pose).ok();
            got = true;
        }
        while let Some(Some(m)) = status.next().now_or_never() {
            by_stamp
                .entry(stamp_from_time(&m.header.stamp))
                .or_default()
                .status = Some(status_name(m.status));
            got = true;
        }
        while let Some(Some(m)) = true_pose.next().now_or_never() {
            let p = by_stamp
                .entry(stamp_from_time(&m.header.stamp))
                .or_default();
            p.true_pose = convert::pose_from_msg(&m.pose).ok();
            got = true;
        }
        while let Some(Some(m)) = true_light.next().now_or_never() {
            let p = by_stamp
                .entry(stamp_from_time(&m.header.stamp))
                .or_default();
            p.true_light = convert::light_from_msg(&m).ok();
            got = true;
        }
        while let Some(Some(m)) = light.next().now_or_never() {
            match convert::light_from_msg(&m) {
                Ok(l) => {
                    by_stamp
                        .entry(stamp_from_time(&m.header.stamp))
                        .or_default()
                        .estimate = Some(l);
                    estimates += 1;
                }
                Err(e) => say_err!("illumination/light: malformed message left out: {e}"),
            }
            got = true;
        }
        if got {
            last = Instant::now();
        }
        let complete = |p: &Parts| p.estimate.is_some() && p.pose.is_some() && p.status.is_some();
        let done = by_stamp.values().filter(|p| complete(p)).count();
        if listen.frames.is_some_and(|n| done >= n) {
            break;
        }
        if estimates > 0 && last.elapsed() > listen.idle {
            break;
        }
        if estimates == 0 && started.elapsed() > listen.idle * 10 {
            bail!(
                "no illumination/light arrived within {:.0} s on {}; is a graph running in that namespace (--namespace)?",
                (listen.idle * 10).as_secs_f64(),
                t("illumination/light")
            );
        }
    }
    let mut frames: Vec<FrameRecord> = Vec::new();
    for (stamp, p) in by_stamp {
        let (Some(estimate), Some(pose)) = (p.estimate.as_ref(), p.pose) else {
            continue;
        };
        if listen.frames.is_some_and(|n| frames.len() >= n) {
            break;
        }
        let angle = p
            .true_light
            .as_ref()
            .map(|t| {
                angle_deg(
                    estimate.dominant_direction_world,
                    t.dominant_direction_world,
                )
            })
            .filter(|a| a.is_finite());
        frames.push(FrameRecord {
            index: frames.len(),
            stamp,
            t_world_camera: pose.into(),
            tracking: p.status.unwrap_or_else(|| "unknown".into()),
            estimate: Some(LightRecord::from(estimate)),
            no_estimate: None,
            true_pose: p.true_pose.map(Into::into),
            true_light: p.true_light.as_ref().map(LightRecord::from),
            angle_error_deg: angle,
            position_error_m: None,
            depth: None,
            ar: None,
            ar_true_light: None,
            ar_paper: None,
            ar_pasted: None,
        });
    }
    let summary = summarise(&mut frames);
    Ok(SequenceResult {
        name: name.into(),
        path: format!("graph {}", t("")),
        scene: None,
        lamp: None,
        summary,
        frames,
        // A listener sees what the graph published, not what it dropped.
        not_processed: Default::default(),
    })
}
