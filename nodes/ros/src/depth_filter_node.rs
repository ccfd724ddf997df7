//! The dynamic depth filtering node (Section 4, "DynGeo"): pairs the sensor's color, depth and
//! camera_info with fusion's Gv by exact stamp, runs D′ → D″ → D‴ and publishes Gr on
//! `filter/gbuffer`. While no fusion node publishes `fusion/gbuffer` (or it misses a frame), the
//! missing-Gv policy of the library applies: Dc through D″/D‴, every pixel marked dynamic, and
//! the camera frame as world (logged once).
use crate::camera_input::{self, ImageKind};
use crate::intake::Intake;
use crate::local::Local;
use crate::runner::{self, NodeError, NodeOptions};
use crate::sync::{time_from_ns, ExactSync};
use crate::{convert, qos};
use arlight_core::{ColorImage, DepthImage, GBuffer, Intrinsics, Se3, Stage};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use std::sync::Arc;

use r2r::{arlight_msgs, sensor_msgs};
use std::time::Duration;

/// One part of a frame set, by slot.
enum Part {
    /// Ic and the frame id of the camera it came from.
    Color(ColorImage, String),
    Depth(DepthImage),
    Info(Intrinsics),
    Gv(Arc<GBuffer>),
}
const COLOR: usize = 0;
const DEPTH: usize = 1;
const INFO: usize = 2;
const GV: usize = 3;
/// The camera inputs (raw, or image_transport's compressed twins: [`camera_input`]).
const COLOR_TOPIC: &str = "camera/color/image_raw";
const DEPTH_TOPIC: &str = "camera/depth/image";
/// A frame whose Gv has not arrived after this many newer frames is filtered without it.
const GV_PATIENCE: usize = 3;

/// Counts for the log and the tests.
#[derive(Debug, Default, Clone, Copy)]
pub struct FilterStats {
    pub published: usize,
    pub without_gv: usize,
    pub rejected: usize,
}

/// Runs the node until SIGINT.
pub fn run(options: &NodeOptions) -> Result<FilterStats, NodeError> {
    // Parameters set at run time are applied from now on, also while waiting for inputs: the
    // passes keep no state between frames, so a change rebuilds them.
    let (mut sn, mut filter) = runner::start::<DepthFilterConfig, _>(
        "depth_filter",
        options,
        DepthFilterConfig::validate,
    )?
    .accept_live_changes(|c| DepthFilter::new(*c))?;
    // Publisher first, so subscribers of Gr can match while we wait for the camera; then the
    // camera topics with the QoS the driver offers (reliable drivers lose nothing to us).
    let out = sn.outlet::<GBuffer, arlight_msgs::msg::GBuffer>(
        "filter/gbuffer",
        qos::stage_output(),
        false,
    )?;
    sn.advertised();
    let color_topics = [
        COLOR_TOPIC.into(),
        ImageKind::Color.compressed_topic(COLOR_TOPIC),
    ];
    let Some(camera_qos) = sn.wait_for_any_publisher_qos(&color_topics) else {
        return Ok(FilterStats::default());
    };
    let mut color =
        camera_input::subscribe(&mut sn, COLOR_TOPIC, ImageKind::Color, camera_qos.clone())?;
    let mut depth =
        camera_input::subscribe(&mut sn, DEPTH_TOPIC, ImageKind::Depth, camera_qos.clone())?;
    let mut info = sn
        .node
        .subscribe::<sensor_msgs::msg::CameraInfo>("camera/color/camera_info", camera_qos)?;
    let mut gv =
        sn.inlet::<arlight_msgs::msg::GBuffer, GBuffer>("fusion/gbuffer", qos::stage_output())?;
    let mut sync: ExactSync<Part, 4> = ExactSync::new([true, true, true, false], 30);
    let mut stats = FilterStats::default();
    let mut warned_no_pose = false;
    tracing::info!(node = %sn.name(), "depth filter node started");

    while !sn.shutting_down() {
        sn.spin(Duration::from_millis(50));
        if let Some(f) = sn.take_rebuilt() {
            filter = f;
        }
        // Gv is awaited only while some fusion node publishes it.
        let fusion_up = sn.has_publisher("fusion/gbuffer");
        sync.set_required(GV, fusion_up);
        camera_input::watch(&mut sn, COLOR_TOPIC, ImageKind::Color);
        let mut intake = Intake::new(&mut sync, &mut sn.diag);
        stats.rejected += intake.take(COLOR_TOPIC, &mut color, COLOR, |m| {
            let image = m.image()?;
            convert::color_from_msg(&image).map(|c| Part::Color(c, m.frame_id().to_owned()))
        });
        stats.rejected += intake.take(DEPTH_TOPIC, &mut depth, DEPTH, |m| {
            convert::depth_from_msg(&*m.image()?).map(Part::Depth)
        });
        stats.rejected += intake.take("camera/color/camera_info", &mut info, INFO, |m| {
            convert::camera_info_from_msg(m).map(Part::Info)
        });
        stats.rejected += intake.take("fusion/gbuffer", &mut gv, GV, |m| {
            m.value(|m| convert::gbuffer_from_msg(m).map(|(g, _)| g))
                .map(Part::Gv)
        });
        let mut ready = intake.finish();
        while let Some(set) = sync.take_stale(if fusion_up { GV_PATIENCE } else { 0 }) {
            ready.push(set);
        }
        for (stamp, [c, d, i, g]) in ready {
            // A managed node that is not active takes its inputs in and drops them.
            if !sn.active() {
                continue;
            }
            let (Some(Part::Color(c, frame_id)), Some(Part::Depth(d)), Some(Part::Info(k))) =
                (c, d, i)
            else {
                continue;
            };
            let volume = match g {
                Some(Part::Gv(g)) => Some(g),
                _ => None,
            };
            if volume.is_none() {
                stats.without_gv += 1;
                if !warned_no_pose {
                    tracing::warn!("no Gv for this frame: filtering Dc alone, Gr in the camera frame (start fusion for poses)");
                    warned_no_pose = true;
                }
            }
            let t_world_camera = volume
                .as_ref()
                .map(|g| g.t_world_view)
                .unwrap_or(Se3::IDENTITY);
            match filter.process(FilterInput {
                depth: d,
                color: c,
                intrinsics: k,
                t_world_camera,
                volume,
            }) {
                Ok(gr) => {
                    let gr = Local {
                        stamp,
                        frame_id: frame_id.clone(),
                        value: Arc::new(gr),
                    };
                    out.publish(gr, |g| {
                        let mut msg = convert::gbuffer_msg(&g.value, 0.0, &g.frame_id);
                        msg.header.stamp = time_from_ns(g.stamp);
                        msg
                    })?;
                    stats.published += 1;
                    sn.diag.output(stamp);
                    sn.diag.hardware_id(&frame_id);
                }
                Err(e) => {
                    stats.rejected += 1;
                    tracing::warn!("frame {stamp} ns not filtered: {e}");
                }
            }
        }
        sn.diag.tally(
            "filter",
            "rejected",
            &[
                ("published", stats.published as u64),
                ("rejected", stats.rejected as u64),
                ("without_gv", stats.without_gv as u64),
            ],
        );
    }
    tracing::info!(
        published = stats.published,
        without_gv = stats.without_gv,
        rejected = stats.rejected,
        dropped = sync.dropped(),
        "depth filter node stopped"
    );
    Ok(stats)
}
