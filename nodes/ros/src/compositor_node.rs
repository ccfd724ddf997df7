//! The AR compositing node (Section 5.3–5.4, differential rendering): pairs each Gr from the
//! depth filter with the light estimate of the same frame by exact stamp, waits for fusion's
//! auxiliary buffers of that frame (as the illumination node does), rasterises the
//! virtual objects into them and publishes the AR frame Ifinal = Id + Ii (eq 15) on
//! `compositor/image` (rgb8, the camera's frame and stamp) — and as image_transport's
//! `compressed` plugin would on `compositor/image/compressed` (JPEG), encoded only while someone
//! subscribes, for a viewer over Wi-Fi — and the visible virtual pixels on
//! `compositor/virtual_mask` (mono8, 255 = virtual).
use crate::aux_gate::{AuxGate, GrInputs, AUX_PATIENCE};
use crate::convert::time_from_stamp;
use crate::driver::{self, StageLoop, Subscription};
use crate::intake::Intake;
use crate::runner::{self, NodeError, NodeOptions, StageNode};
use crate::sync::ExactSync;
use crate::{convert, qos};
use arlight_compositor::{Composite, Compositor, CompositorConfig, CompositorInput};
use arlight_core::Stamp;
use arlight_core::{GBuffer, Image, LightEstimate, Stage};
use r2r::{arlight_msgs, sensor_msgs, Publisher};
use std::sync::Arc;

/// One part of a frame set, by slot.
enum Part {
    /// Gr and the frame id of the camera it was made in.
    Gr(Arc<GBuffer>, String),
    Light(Box<LightEstimate>),
}
const GR: usize = 0;
const LIGHT: usize = 1;
/// Frames waiting for their light estimate; the illumination node is the graph's slowest stage,
/// and a frame it made no estimate for is given up once this many newer ones wait.
const MAX_PENDING: usize = 30;

/// Counts for the log and the tests.
#[derive(Debug, Default, Clone, Copy)]
pub struct CompositorStats {
    pub published: usize,
    pub rejected: usize,
}

/// Runs the node until SIGINT.
pub fn run(options: &NodeOptions) -> Result<CompositorStats, NodeError> {
    // Parameters set at run time (another object, its pose, the tone mapper) apply from the next
    // frame on; a mesh that does not load refuses the change.
    let (mut sn, compositor) =
        runner::start::<CompositorConfig, _>("compositor", options, CompositorConfig::validate)?
            .accept_live_changes(|c| Compositor::new(c.clone()))?;
    let n = &mut sn.node;
    let outputs = Outputs {
        image: n.create_publisher("compositor/image", qos::stage_output())?,
        compressed: n.create_publisher("compositor/image/compressed", qos::stage_output())?,
        mask: n.create_publisher("compositor/virtual_mask", qos::stage_output())?,
    };
    let light = Box::new(
        n.subscribe::<arlight_msgs::msg::LightEstimate>("illumination/light", qos::lossless())?,
    );
    let inputs = GrInputs::subscribe(&mut sn)?;
    tracing::info!(node = %sn.name(), objects = compositor.objects().len(), "compositor node started");
    let node = Compositing {
        outputs,
        light,
        inputs,
        sync: ExactSync::new([true, true], MAX_PENDING),
        gate: AuxGate::new(AUX_PATIENCE),
        fusion_up: false,
        stats: CompositorStats::default(),
    };
    driver::drive(sn, compositor, node)
}

/// The node's publishers.
struct Outputs {
    image: Publisher<sensor_msgs::msg::Image>,
    compressed: Publisher<sensor_msgs::msg::CompressedImage>,
    mask: Publisher<sensor_msgs::msg::Image>,
}

/// The node beside its compositor.
struct Compositing {
    outputs: Outputs,
    light: Subscription<arlight_msgs::msg::LightEstimate>,
    inputs: GrInputs,
    sync: ExactSync<Part, 2>,
    gate: AuxGate<[Option<Part>; 2]>,
    /// Whether a fusion node ran when this tick's inputs were taken in.
    fusion_up: bool,
    stats: CompositorStats,
}

/// A Gr with the light estimate and auxiliary set of its frame.
struct Frame {
    stamp: Stamp,
    gr: Arc<GBuffer>,
    frame_id: String,
    light: Box<LightEstimate>,
    aux: Arc<Vec<GBuffer>>,
}

impl StageLoop for Compositing {
    type Config = CompositorConfig;
    type Stage = Compositor;
    type Frame = Frame;
    type Output = CompositorStats;

    fn take_inputs(
        &mut self,
        sn: &mut StageNode<CompositorConfig, Compositor>,
        _: &mut Compositor,
    ) -> Result<(), NodeError> {
        let bad_aux = self.gate.drain(&mut self.inputs);
        sn.diag.malformed("fusion/aux_gbuffers", bad_aux);
        sn.watch_input("filter/gbuffer");
        let mut intake = Intake::new(&mut self.sync, &mut sn.diag);
        self.stats.rejected += intake.take("filter/gbuffer", &mut self.inputs.gr, GR, |m| {
            m.value(|m| convert::gbuffer_from_msg(m).map(|(g, _)| g))
                .map(|g| Part::Gr(g, m.frame_id().to_owned()))
        });
        self.stats.rejected += intake.take("illumination/light", &mut self.light, LIGHT, |m| {
            convert::light_from_msg(m).map(|l| Part::Light(Box::new(l)))
        });
        for (stamp, parts) in intake.finish() {
            self.gate.push(stamp, parts);
        }
        self.fusion_up = sn.has_publisher("fusion/status");
        Ok(())
    }

    fn next_frame(
        &mut self,
        _: &mut StageNode<CompositorConfig, Compositor>,
    ) -> Result<Option<Frame>, NodeError> {
        while let Some((stamp, [gr, light], aux)) = self.gate.next(self.fusion_up) {
            if let (Some(Part::Gr(gr, frame_id)), Some(Part::Light(light))) = (gr, light) {
                return Ok(Some(Frame {
                    stamp,
                    gr,
                    frame_id,
                    light,
                    aux,
                }));
            }
        }
        Ok(None)
    }

    fn process(
        &mut self,
        sn: &mut StageNode<CompositorConfig, Compositor>,
        compositor: &mut Compositor,
        frame: Frame,
    ) -> Result<(), NodeError> {
        let stamp = frame.stamp;
        let input = CompositorInput {
            gr: Arc::unwrap_or_clone(frame.gr),
            aux: frame.aux,
            light: *frame.light,
        };
        let composite = match compositor.process(input) {
            Ok(c) => c,
            Err(e) => {
                self.stats.rejected += 1;
                tracing::warn!("no AR frame for {stamp}: {e}");
                return Ok(());
            }
        };
        self.outputs.publish(&composite, stamp, &frame.frame_id)?;
        self.stats.published += 1;
        sn.diag.output(stamp);
        sn.diag.hardware_id(&frame.frame_id);
        Ok(())
    }

    fn tally(&mut self, sn: &mut StageNode<CompositorConfig, Compositor>) {
        sn.diag.tally(
            "composite",
            "rejected",
            &[
                ("published", self.stats.published as u64),
                ("rejected", self.stats.rejected as u64),
                ("unpaired", self.sync.dropped() as u64),
            ],
        );
    }

    fn rebuilt(&mut self) {
        tracing::info!("compositor rebuilt with the new parameters");
    }

    fn stopped(self) -> CompositorStats {
        tracing::info!(
            published = self.stats.published,
            rejected = self.stats.rejected,
            unpaired = self.sync.dropped(),
            "compositor node stopped"
        );
        self.stats
    }
}

impl Outputs {
    /// Publishes the AR frame of frame `stamp` from camera `frame_id`: the image, its JPEG while
    /// someone subscribes to that, and the virtual mask.
    fn publish(
        &self,
        composite: &Composite,
        stamp: Stamp,
        frame_id: &str,
    ) -> Result<(), r2r::Error> {
        self.image
            .publish(&convert::color_msg(&composite.image, stamp, frame_id))?;
        if self.compressed.get_inter_process_subscription_count()? > 0 {
            match convert::compressed_from_color(&composite.image, frame_id) {
                Ok(mut jpeg) => {
                    jpeg.header.stamp = time_from_stamp(stamp);
                    self.compressed.publish(&jpeg)?;
                }
                Err(e) => tracing::warn!("no compressed AR frame for {stamp}: {e}"),
            }
        }
        let mask: Image<u8> = composite.virtual_mask.map(|&v| v * 255);
        self.mask
            .publish(&convert::mono_msg(&mask, stamp, frame_id))?;
        Ok(())
    }
}
