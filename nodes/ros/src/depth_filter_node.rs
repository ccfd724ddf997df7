//! The dynamic depth filtering node (Section 4, "DynGeo"): pairs the sensor's color, depth and
//! camera_info with fusion's Gv by exact stamp, runs D′ → D″ → D‴ and publishes Gr on
//! `filter/gbuffer`. While no fusion node publishes `fusion/gbuffer` (or it misses a frame), the
//! missing-Gv policy of the library applies: Dc through D″/D‴, every pixel marked dynamic, and
//! the camera frame as world (logged once).
use crate::camera_input::{self, CameraInlet, ImageKind};
use crate::driver::{self, StageLoop, Subscription};
use crate::intake::{Intake, Set};
use crate::local::{Inlet, Local, Outlet};
use crate::runner::{self, NodeError, NodeOptions, StageNode};
use crate::sync::ExactSync;
use crate::{convert, qos};
use arlight_core::Stamp;
use arlight_core::{ColorImage, DepthImage, GBuffer, Intrinsics, Se3, Stage};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use r2r::{arlight_msgs, sensor_msgs};
use std::collections::VecDeque;
use std::sync::Arc;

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
    let (mut sn, filter) = runner::start::<DepthFilterConfig, _>(
        "depth_filter",
        options,
        DepthFilterConfig::validate,
    )?
    .accept_live_changes(|c| DepthFilter::new(*c))?;
    // Publisher first, so subscribers of Gr can match while we wait for the camera; then the
    // camera topics with the QoS the driver offers (reliable drivers lose nothing to us).
    let out = sn.outlet("filter/gbuffer", qos::stage_output(), false)?;
    sn.advertised();
    let color_topics = [
        COLOR_TOPIC.into(),
        ImageKind::Color.compressed_topic(COLOR_TOPIC),
    ];
    let Some(camera_qos) = sn.wait_for_any_publisher_qos(&color_topics) else {
        return Ok(FilterStats::default());
    };
    let color =
        camera_input::subscribe(&mut sn, COLOR_TOPIC, ImageKind::Color, camera_qos.clone())?;
    let depth =
        camera_input::subscribe(&mut sn, DEPTH_TOPIC, ImageKind::Depth, camera_qos.clone())?;
    let info = sn
        .node
        .subscribe::<sensor_msgs::msg::CameraInfo>("camera/color/camera_info", camera_qos)?;
    let gv = sn.inlet("fusion/gbuffer", qos::stage_output())?;
    tracing::info!(node = %sn.name(), "depth filter node started");
    let node = Filtering {
        out,
        color,
        depth,
        info: Box::new(info),
        gv,
        sync: ExactSync::new([true, true, true, false], 30),
        ready: VecDeque::new(),
        stats: FilterStats::default(),
        warned_no_pose: false,
    };
    driver::drive(sn, filter, node)
}

/// The node beside its passes.
struct Filtering {
    out: Outlet<GBuffer, arlight_msgs::msg::GBuffer>,
    color: CameraInlet,
    depth: CameraInlet,
    info: Subscription<sensor_msgs::msg::CameraInfo>,
    gv: Inlet<arlight_msgs::msg::GBuffer, GBuffer>,
    sync: ExactSync<Part, 4>,
    /// The sets this tick completed, not yet filtered.
    ready: VecDeque<Set<Part, 4>>,
    stats: FilterStats,
    /// The missing-Gv policy was logged.
    warned_no_pose: bool,
}

/// One complete input set: Gv is missing while no fusion node runs or it missed the frame.
struct Frame {
    stamp: Stamp,
    color: ColorImage,
    frame_id: String,
    depth: DepthImage,
    intrinsics: Intrinsics,
    volume: Option<Arc<GBuffer>>,
}

impl StageLoop for Filtering {
    type Config = DepthFilterConfig;
    type Stage = DepthFilter;
    type Frame = Frame;
    type Output = FilterStats;

    fn take_inputs(
        &mut self,
        sn: &mut StageNode<DepthFilterConfig, DepthFilter>,
        _: &mut DepthFilter,
    ) -> Result<(), NodeError> {
        // Gv is awaited only while some fusion node publishes it.
        let fusion_up = sn.has_publisher("fusion/gbuffer");
        self.sync.set_required(GV, fusion_up);
        camera_input::watch(sn, COLOR_TOPIC, ImageKind::Color);
        let mut intake = Intake::new(&mut self.sync, &mut sn.diag);
        let rejected = &mut self.stats.rejected;
        *rejected += intake.take(COLOR_TOPIC, &mut self.color, COLOR, |m| {
            let image = m.image()?;
            convert::color_from_msg(&image).map(|c| Part::Color(c, m.frame_id().to_owned()))
        });
        *rejected += intake.take(DEPTH_TOPIC, &mut self.depth, DEPTH, |m| {
            convert::depth_from_msg(&*m.image()?).map(Part::Depth)
        });
        *rejected += intake.take("camera/color/camera_info", &mut self.info, INFO, |m| {
            convert::camera_info_from_msg(m).map(Part::Info)
        });
        *rejected += intake.take("fusion/gbuffer", &mut self.gv, GV, |m| {
            m.value(|m| convert::gbuffer_from_msg(m).map(|(g, _)| g))
                .map(Part::Gv)
        });
        self.ready.extend(intake.finish());
        let patience = if fusion_up { GV_PATIENCE } else { 0 };
        while let Some(set) = self.sync.take_stale(patience) {
            self.ready.push_back(set);
        }
        Ok(())
    }

    fn next_frame(
        &mut self,
        _: &mut StageNode<DepthFilterConfig, DepthFilter>,
    ) -> Result<Option<Frame>, NodeError> {
        while let Some((stamp, [c, d, i, g])) = self.ready.pop_front() {
            let (Some(Part::Color(color, frame_id)), Some(Part::Depth(depth)), Some(Part::Info(k))) =
                (c, d, i)
            else {
                continue;
            };
            return Ok(Some(Frame {
                stamp,
                color,
                frame_id,
                depth,
                intrinsics: k,
                volume: match g {
                    Some(Part::Gv(g)) => Some(g),
                    _ => None,
                },
            }));
        }
        Ok(None)
    }

    fn process(
        &mut self,
        sn: &mut StageNode<DepthFilterConfig, DepthFilter>,
        filter: &mut DepthFilter,
        frame: Frame,
    ) -> Result<(), NodeError> {
        let Frame {
            stamp,
            frame_id,
            volume,
            ..
        } = frame;
        if volume.is_none() {
            self.stats.without_gv += 1;
            if !self.warned_no_pose {
                tracing::warn!("no Gv for this frame: filtering Dc alone, Gr in the camera frame (start fusion for poses)");
                self.warned_no_pose = true;
            }
        }
        let t_world_camera = volume
            .as_ref()
            .map(|g| g.t_world_view)
            .unwrap_or(Se3::IDENTITY);
        let gr = match filter.process(FilterInput {
            depth: frame.depth,
            color: frame.color,
            intrinsics: frame.intrinsics,
            t_world_camera,
            volume,
        }) {
            Ok(gr) => gr,
            Err(e) => {
                self.stats.rejected += 1;
                tracing::warn!("frame {stamp} not filtered: {e}");
                return Ok(());
            }
        };
        let gr = Local {
            stamp,
            frame_id: frame_id.clone(),
            value: Arc::new(gr),
        };
        self.out
            .publish(gr, |g| convert::gbuffer_msg(&g.value, g.stamp, &g.frame_id))?;
        self.stats.published += 1;
        sn.diag.output(stamp);
        sn.diag.hardware_id(&frame_id);
        Ok(())
    }

    fn tally(&mut self, sn: &mut StageNode<DepthFilterConfig, DepthFilter>) {
        let s = &self.stats;
        sn.diag.tally(
            "filter",
            "rejected",
            &[
                ("published", s.published as u64),
                ("rejected", s.rejected as u64),
                ("without_gv", s.without_gv as u64),
            ],
        );
    }

    fn stopped(self) -> FilterStats {
        let s = self.stats;
        tracing::info!(
            published = s.published,
            without_gv = s.without_gv,
            rejected = s.rejected,
            dropped = self.sync.dropped(),
            "depth filter node stopped"
        );
        s
    }
}
