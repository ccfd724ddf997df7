//! The demo's observer node: subscribes to what the graph publishes (camera, Gr, ground truth,
//! the light estimate and the AR frame),
//! pairs messages by exact stamp and hands each complete frame to the report. It is an ordinary
//! subscriber, so what it sees is what any user's node would see.
use arlight_core::{ColorImage, DepthImage, GBuffer, LightEstimate, Se3};
use arlight_ros::convert::stamp_from_time;
use arlight_ros::sync::ExactSync;
use arlight_ros::{convert, qos, r2r};
use futures::{FutureExt, Stream, StreamExt};
use std::time::{Duration, Instant};

/// One frame as the graph delivered it.
pub struct Observed {
    pub stamp: arlight_core::Stamp,
    pub color: ColorImage,
    pub depth: DepthImage,
    pub gr: GBuffer,
    pub truth: Option<LightEstimate>,
    /// The illumination node's estimate for this frame.
    pub estimate: LightEstimate,
    /// The source's true camera pose of this frame.
    pub true_pose: Option<Se3>,
    /// The compositor's AR frame.
    pub composite: ColorImage,
    /// Time from the color image's arrival to Gr's arrival: sensor → fusion → depth filter.
    pub filter_latency: Duration,
    /// Time from the color image's arrival to the AR frame's: the whole graph.
    pub composite_latency: Duration,
}

enum Part {
    Color(ColorImage, Instant),
    Depth(DepthImage),
    Gr(GBuffer, Instant),
    Truth(LightEstimate),
    Estimate(LightEstimate),
    Pose(Se3),
    Composite(ColorImage, Instant),
}
const COLOR: usize = 0;
const DEPTH: usize = 1;
const GR: usize = 2;
const TRUTH: usize = 3;
const ESTIMATE: usize = 4;
const POSE: usize = 5;
const COMPOSITE: usize = 6;
const PARTS: usize = 7;

pub struct Collector {
    node: r2r::Node,
    color: Box<dyn Stream<Item = r2r::sensor_msgs::msg::Image> + Unpin>,
    depth: Box<dyn Stream<Item = r2r::sensor_msgs::msg::Image> + Unpin>,
    gr: Box<dyn Stream<Item = r2r::arlight_msgs::msg::GBuffer> + Unpin>,
    truth: Box<dyn Stream<Item = r2r::arlight_msgs::msg::LightEstimate> + Unpin>,
    estimate: Box<dyn Stream<Item = r2r::arlight_msgs::msg::LightEstimate> + Unpin>,
    pose: Box<dyn Stream<Item = r2r::geometry_msgs::msg::PoseStamped> + Unpin>,
    composite: Box<dyn Stream<Item = r2r::sensor_msgs::msg::Image> + Unpin>,
    /// Subscribed so the sensor counts this observer among the listeners of all its camera
    /// topics (it holds frames until every stage listens on color, depth and camera_info).
    _info: Box<dyn Stream<Item = r2r::sensor_msgs::msg::CameraInfo> + Unpin>,
    sync: ExactSync<Part, PARTS>,
    pub malformed: usize,
}

impl Collector {
    pub fn new() -> anyhow::Result<Self> {
        let ctx = r2r::Context::create()?;
        let mut node = r2r::Node::create(ctx, "demo_collector", "")?;
        // Keep-all reliable: the observer must see every frame the graph produced.
        let q = qos::lossless;
        Ok(Self {
            color: Box::new(node.subscribe("camera/color/image_raw", q())?),
            depth: Box::new(node.subscribe("camera/depth/image", q())?),
            gr: Box::new(node.subscribe("filter/gbuffer", q())?),
            truth: Box::new(node.subscribe("ground_truth/light", q())?),
            estimate: Box::new(node.subscribe("illumination/light", q())?),
            pose: Box::new(node.subscribe("ground_truth/pose", q())?),
            composite: Box::new(node.subscribe("compositor/image", q())?),
            _info: Box::new(node.subscribe("camera/color/camera_info", q())?),
            node,
            sync: ExactSync::new([true, true, true, false, true, false, true], 64),
            malformed: 0,
        })
    }

    /// Serves ROS events for up to `timeout` and returns the frames completed meanwhile.
    pub fn poll(&mut self, timeout: Duration) -> Vec<Observed> {
        self.node.spin_once(timeout);
        let now = Instant::now();
        let mut done = Vec::new();
        let mut bad = 0;
        let mut add = |sync: &mut ExactSync<Part, PARTS>,
                       stamp,
                       slot,
                       part: Result<Part, convert::ConvertError>| match part {
            Ok(p) => done.extend(sync.add(stamp, slot, p)),
            Err(e) => {
                bad += 1;
                tracing::warn!("demo: malformed message: {e}");
            }
        };
        // Ground truth first: a frame completes with its estimate, and its truth is published before.
        while let Some(Some(m)) = self.truth.next().now_or_never() {
            add(
                &mut self.sync,
                stamp_from_time(&m.header.stamp),
                TRUTH,
                convert::light_from_msg(&m).map(Part::Truth),
            );
        }
        while let Some(Some(m)) = self.pose.next().now_or_never() {
            add(
                &mut self.sync,
                stamp_from_time(&m.header.stamp),
                POSE,
                convert::pose_from_msg(&m.pose).map(Part::Pose),
            );
        }
        while let Some(Some(m)) = self.color.next().now_or_never() {
            add(
                &mut self.sync,
                stamp_from_time(&m.header.stamp),
                COLOR,
                convert::color_from_msg(&m).map(|c| Part::Color(c, now)),
            );
        }
        while let Some(Some(m)) = self.depth.next().now_or_never() {
            add(
                &mut self.sync,
                stamp_from_time(&m.header.stamp),
                DEPTH,
                convert::depth_from_msg(&m).map(Part::Depth),
            );
        }
        while let Some(Some(m)) = self.gr.next().now_or_never() {
            add(
                &mut self.sync,
                stamp_from_time(&m.header.stamp),
                GR,
                convert::gbuffer_from_msg(&m).map(|(g, _)| Part::Gr(g, now)),
            );
        }
        while let Some(Some(m)) = self.estimate.next().now_or_never() {
            add(
                &mut self.sync,
                stamp_from_time(&m.header.stamp),
                ESTIMATE,
                convert::light_from_msg(&m).map(Part::Estimate),
            );
        }
        while let Some(Some(m)) = self.composite.next().now_or_never() {
            add(
                &mut self.sync,
                stamp_from_time(&m.header.stamp),
                COMPOSITE,
                convert::color_from_msg(&m).map(|c| Part::Composite(c, now)),
            );
        }
        self.malformed += bad;
        done.into_iter()
            .filter_map(|(stamp, [c, d, g, t, e, p, a])| match (c, d, g, e, a) {
                (
                    Some(Part::Color(color, t_color)),
                    Some(Part::Depth(depth)),
                    Some(Part::Gr(gr, t_gr)),
                    Some(Part::Estimate(estimate)),
                    Some(Part::Composite(composite, t_composite)),
                ) => Some(Observed {
                    stamp,
                    color,
                    depth,
                    gr,
                    truth: match t {
                        Some(Part::Truth(l)) => Some(l),
                        _ => None,
                    },
                    filter_latency: t_gr.saturating_duration_since(t_color),
                    composite_latency: t_composite.saturating_duration_since(t_color),
                    composite,
                    estimate,
                    true_pose: match p {
                        Some(Part::Pose(t)) => Some(t),
                        _ => None,
                    },
                }),
                _ => None,
            })
            .collect()
    }

    /// Frames the synchroniser gave up on (a part never arrived).
    pub fn dropped(&self) -> usize {
        self.sync.dropped()
    }
}
