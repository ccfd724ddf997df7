//! The sensor driver node (first node of Fig. 2b): any [`FrameSource`] onto the topic contract —
//! `camera/color/image_raw` (rgb8), `camera/depth/image_raw` (16UC1 mm), `camera/depth/image`
//! (32FC1 m), both `camera_info`s (depth is registered to color), and for sources with ground
//! truth `ground_truth/pose` and `ground_truth/light`. All names are relative, so a namespace
//! or remap works. Frames that fail to read are logged and skipped; the node keeps serving.
use crate::diagnostics::Monitor;
use crate::driver::{self, StageLoop, Subscription};
use crate::runner::{self, NodeError, NodeOptions, StageNode};
use crate::sensor_gates::{ListenerGate, PaceGate};
use crate::{convert, qos};
use arlight_core::{frames, Stamp};
use arlight_sensor::playback::{Playback, PlaybackStats, Step};
use arlight_sensor::{open_source, Pace, RgbdFrame, SensorConfig, StampSource};
use futures::{FutureExt, StreamExt};
use r2r::{geometry_msgs, sensor_msgs, std_msgs, Publisher};
use std::time::{Duration, Instant};

/// The node's publishers, created once.
struct Outputs {
    color: Publisher<sensor_msgs::msg::Image>,
    color_info: Publisher<sensor_msgs::msg::CameraInfo>,
    depth_raw: Publisher<sensor_msgs::msg::Image>,
    depth: Publisher<sensor_msgs::msg::Image>,
    depth_info: Publisher<sensor_msgs::msg::CameraInfo>,
    gt_pose: Publisher<geometry_msgs::msg::PoseStamped>,
    gt_light: Publisher<r2r::arlight_msgs::msg::LightEstimate>,
}

impl Outputs {
    /// Creates every output topic on `n`: the camera topics with `camera_qos`, the ground truth
    /// as stage outputs.
    fn new(n: &mut r2r::Node, camera_qos: r2r::QosProfile) -> Result<Self, r2r::Error> {
        Ok(Self {
            color: n.create_publisher("camera/color/image_raw", camera_qos.clone())?,
            color_info: n.create_publisher("camera/color/camera_info", camera_qos.clone())?,
            depth_raw: n.create_publisher("camera/depth/image_raw", camera_qos.clone())?,
            depth: n.create_publisher("camera/depth/image", camera_qos.clone())?,
            depth_info: n.create_publisher("camera/depth/camera_info", camera_qos)?,
            gt_pose: n.create_publisher("ground_truth/pose", qos::stage_output())?,
            gt_light: n.create_publisher("ground_truth/light", qos::stage_output())?,
        })
    }

    /// Subscriber counts of the camera topics, in a fixed order.
    fn subscriber_counts(&self) -> [usize; 5] {
        [
            self.color.get_inter_process_subscription_count(),
            self.color_info.get_inter_process_subscription_count(),
            self.depth_raw.get_inter_process_subscription_count(),
            self.depth.get_inter_process_subscription_count(),
            self.depth_info.get_inter_process_subscription_count(),
        ]
        .map(|c| c.unwrap_or(0))
    }
}

/// Runs the sensor node until SIGINT (at the end of a recording it keeps serving).
pub fn run(options: &NodeOptions) -> Result<PlaybackStats, NodeError> {
    let mut sn: StageNode<SensorConfig> = runner::start("sensor", options, SensorConfig::validate)?;
    let cfg = sn.config.clone();
    let source = open_source(&cfg).map_err(|e| NodeError::Invalid {
        node: "sensor".into(),
        reason: e.to_string(),
    })?;
    let frames = source.len_hint();
    let playback = Playback::new(source, cfg.pacing(), cfg.loop_playback);
    let out = Outputs::new(&mut sn.node, qos::camera(cfg.qos))?;
    // Single-step mode: each std_msgs/Empty on `sensor/step` releases one frame. Subscribed in
    // every mode so the node's wait set is never empty.
    let step = sn
        .node
        .subscribe::<std_msgs::msg::Empty>("sensor/step", r2r::QosProfile::default())?;
    sn.advertised();
    let gate = ListenerGate::new(cfg.wait_for_subscribers);
    let pace_gate = (!cfg.pace_on.is_empty()).then(|| {
        PaceGate::new(
            cfg.max_in_flight,
            Duration::from_secs_f64(cfg.pace_timeout_s),
        )
    });
    // The sensor's input is its source: frames read, from reading to publishing as latency.
    let input = format!("the {} source", cfg.source.name());
    sn.diag.hardware_id(&cfg.color_frame_id);
    tracing::info!(node = %sn.name(), source = cfg.source.name(), ?frames, "sensor node started");
    let node = Sensor {
        cfg,
        playback,
        out,
        step: Box::new(step),
        gate,
        pace_gate,
        pace_sub: None,
        input,
        published: 0,
    };
    driver::drive(sn, (), node)
}

/// The node: its source played at its pace, and what holds frames back besides.
struct Sensor {
    cfg: SensorConfig,
    playback: Playback,
    out: Outputs,
    step: Subscription<std_msgs::msg::Empty>,
    gate: ListenerGate,
    pace_gate: Option<PaceGate>,
    /// The `pace_on` topic, once it exists.
    pace_sub: Option<Subscription<Vec<u8>>>,
    /// The name of the node's input in its diagnostics.
    input: String,
    published: u64,
}

/// A frame that is due.
struct Frame {
    frame: Box<RgbdFrame>,
    /// The source's stamp, before `stamps: now` replaces it: the frame's key for its latency.
    key: Stamp,
    /// It was due but held back (for subscribers or the graph).
    held: bool,
}

impl StageLoop for Sensor {
    type Config = SensorConfig;
    type Stage = ();
    type Frame = Frame;
    type Output = PlaybackStats;

    /// The node serves while it waits for each frame's time, in `next_frame`.
    const SPIN: Duration = Duration::ZERO;

    /// The next frame, once it is due. The driver asks again within the tick, so a tick plays
    /// frames until the node is stopped, or deactivated while managed, or the recording ends.
    fn next_frame(&mut self, sn: &mut StageNode<SensorConfig>) -> Result<Option<Frame>, NodeError> {
        let Some((frame, pace)) = self.next_read(sn) else {
            return Ok(None);
        };
        let key = frame.stamp;
        sn.diag.input(key);
        let held = self.wait_until_due(sn, pace)?;
        if sn.shutting_down() {
            return Ok(None);
        }
        Ok(Some(Frame { frame, key, held }))
    }

    fn process(
        &mut self,
        sn: &mut StageNode<SensorConfig>,
        _: &mut (),
        due: Frame,
    ) -> Result<(), NodeError> {
        let mut frame = due.frame;
        if self.cfg.stamps == StampSource::Now {
            frame.stamp = Stamp::now();
        }
        publish(
            &self.out,
            &self.playback.source().intrinsics(),
            &frame,
            &self.cfg,
        )?;
        sn.diag.output(due.key);
        self.published += 1;
        if let Some(g) = self.pace_gate.as_mut() {
            g.published(Instant::now());
        }
        self.record(&mut sn.diag);
        if due.held {
            // Held back for subscribers: the schedule restarts here instead of bursting.
            self.playback.restart_pacing();
        }
        Ok(())
    }

    fn stopped(self) -> PlaybackStats {
        if let Some(g) = &self.pace_gate {
            tracing::info!(
                "pace topic {}: {} frames given up on after {} s",
                self.cfg.pace_on,
                g.timed_out,
                self.cfg.pace_timeout_s
            );
        }
        tracing::info!("sensor node stopped: {}", self.playback.stats());
        self.playback.stats().clone()
    }
}

impl Sensor {
    /// The next frame the source reads, with its pace; frames that fail to read are logged and
    /// skipped. `None` once the node is stopped, while a managed sensor is not active (it holds
    /// its frames back), and at the end of the recording, after serving until stopped.
    fn next_read(&mut self, sn: &mut StageNode<SensorConfig>) -> Option<(Box<RgbdFrame>, Pace)> {
        while !sn.shutting_down() {
            if !sn.active() {
                sn.spin(Duration::from_millis(50));
                return None;
            }
            match self.playback.next(Instant::now()) {
                Step::Frame { frame, pace } => return Some((frame, pace)),
                Step::Skipped(e) => {
                    tracing::warn!("skipping a frame: {e}");
                    self.record(&mut sn.diag);
                }
                Step::End => {
                    sn.diag.expect(&self.input, false);
                    // Stay up: reliable subscribers may still be receiving the last frames, which
                    // a publisher that exits takes with it. A launcher or Ctrl-C stops the node.
                    tracing::info!(
                        "end of the recording ({}); serving until stopped",
                        self.playback.stats()
                    );
                    while !sn.shutting_down() {
                        sn.spin(Duration::from_millis(100));
                    }
                }
            }
        }
        None
    }

    /// Serves ROS events until a frame of `pace` is due (or a step request came) and enough
    /// subscribers listen (`wait_for_subscribers`: no frame is published into the void), or the
    /// node is stopped. True when the frame was held back for subscribers or the graph.
    fn wait_until_due(
        &mut self,
        sn: &mut StageNode<SensorConfig>,
        pace: Pace,
    ) -> Result<bool, NodeError> {
        let (mut requested, mut held) = (false, false);
        while !sn.shutting_down() {
            let listening = self.gate.open(self.out.subscriber_counts());
            // Frames are due while the expected subscribers listen and the source plays at its
            // own pace (not frame by frame on request).
            sn.diag
                .expect(&self.input, listening && !matches!(pace, Pace::OnRequest));
            let keeping_up = self.keeping_up(sn)?;
            let listening = listening && keeping_up;
            let wait = match pace {
                Pace::At(t) => t.saturating_duration_since(Instant::now()),
                Pace::OnRequest if requested => Duration::ZERO,
                Pace::OnRequest => Duration::from_millis(100),
            };
            if wait.is_zero() && listening {
                break;
            }
            held |= wait.is_zero();
            sn.spin(wait.clamp(Duration::from_millis(1), Duration::from_millis(100)));
            while let Some(Some(_)) = self.step.next().now_or_never() {
                requested = true;
            }
        }
        Ok(held)
    }

    /// Whether the graph keeps up with the frames published (`pace_on`; always without it).
    /// Subscribes once the topic (and so its type) exists, and holds frames until then.
    fn keeping_up(&mut self, sn: &mut StageNode<SensorConfig>) -> Result<bool, NodeError> {
        if self.pace_sub.is_none() && !self.cfg.pace_on.is_empty() {
            self.pace_sub = subscribe_pace(sn, &self.cfg.pace_on)?;
        }
        if let Some(sub) = self.pace_sub.as_mut() {
            while let Some(Some(_)) = sub.next().now_or_never() {
                if let Some(g) = self.pace_gate.as_mut() {
                    g.answered(Instant::now());
                }
            }
        }
        Ok(match self.pace_gate.as_mut() {
            None => true,
            Some(g) => self.pace_sub.is_some() && g.open(Instant::now()),
        })
    }

    /// `sensor: playback`: frames published and skipped (a WARN while frames fail to read), and
    /// frames the pace gate gave up on.
    fn record(&self, diag: &mut Monitor) {
        let stats = self.playback.stats();
        diag.tally(
            "playback",
            "skipped",
            &[
                ("published", self.published),
                ("skipped", stats.skipped.values().sum()),
                (
                    "given_up",
                    self.pace_gate.as_ref().map_or(0, |g| g.timed_out),
                ),
                ("loops", stats.loops),
            ],
        );
    }
}

/// A raw subscription to `topic` once some node publishes it (its type from the graph), with the
/// QoS that matches its publishers and loses nothing it can avoid losing (keep-all, and
/// transient-local where they keep history, so no answer sent before the match is missed).
fn subscribe_pace(
    sn: &mut StageNode<SensorConfig>,
    topic: &str,
) -> Result<Option<Subscription<Vec<u8>>>, NodeError> {
    let name = sn.resolve(topic);
    let types = sn.node.get_topic_names_and_types()?;
    let Some(ty) = types.get(&name).and_then(|t| t.first()) else {
        return Ok(None);
    };
    let offered = sn.node.get_publishers_info_by_topic(&name, false)?;
    let profiles: Vec<&r2r::QosProfile> = offered.iter().map(|p| &p.qos_profile).collect();
    if profiles.is_empty() {
        return Ok(None);
    }
    tracing::info!("pacing on {name} ({ty})");
    let sub = sn.node.subscribe_raw(&name, ty, qos::matching(&profiles))?;
    Ok(Some(Box::new(sub)))
}

fn publish(
    out: &Outputs,
    k: &arlight_core::Intrinsics,
    f: &RgbdFrame,
    cfg: &SensorConfig,
) -> Result<(), r2r::Error> {
    let (cf, df) = (cfg.color_frame_id.as_str(), cfg.depth_frame_id.as_str());
    out.color_info
        .publish(&convert::camera_info_msg(k, f.stamp, cf))?;
    out.depth_info
        .publish(&convert::camera_info_msg(k, f.stamp, df))?;
    out.color
        .publish(&convert::color_msg(&f.color, f.stamp, cf))?;
    out.depth_raw
        .publish(&convert::depth_mm_msg(&f.depth, f.stamp, df))?;
    out.depth
        .publish(&convert::depth_m_msg(&f.depth, f.stamp, df))?;
    if let Some(gt) = &f.ground_truth {
        out.gt_pose.publish(&convert::pose_stamped_msg(
            &gt.t_world_camera,
            f.stamp,
            frames::WORLD,
        ))?;
        if let Some(light) = &gt.light {
            out.gt_light
                .publish(&convert::light_msg(light, frames::WORLD, cf))?;
        }
    }
    Ok(())
}
