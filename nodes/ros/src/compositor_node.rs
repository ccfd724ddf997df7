//! The AR compositing node (Section 5.3–5.4, differential rendering): pairs each Gr from the
//! depth filter with the light estimate of the same frame by exact stamp, waits for fusion's
//! auxiliary buffers of that frame (as the illumination node does), rasterises the
//! virtual objects into them and publishes the AR frame Ifinal = Id + Ii (eq 15) on
//! `compositor/image` (rgb8, the camera's frame and stamp) — and as image_transport's
//! `compressed` plugin would on `compositor/image/compressed` (JPEG), encoded only while someone
//! subscribes, for a viewer over Wi-Fi — and the visible virtual pixels on
//! `compositor/virtual_mask` (mono8, 255 = virtual).
use crate::aux_gate::{AuxGate, GrInputs, AUX_PATIENCE};
use crate::intake::Intake;
use crate::runner::{self, NodeError, NodeOptions};
use crate::sync::{time_from_ns, ExactSync};
use crate::{convert, qos};
use arlight_compositor::{Compositor, CompositorConfig, CompositorInput};
use arlight_core::{GBuffer, Image, LightEstimate, Stage};
use r2r::{arlight_msgs, sensor_msgs};
use std::sync::Arc;
use std::time::Duration;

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
    let (mut sn, mut compositor) =
        runner::start::<CompositorConfig, _>("compositor", options, CompositorConfig::validate)?
            .accept_live_changes(|c| Compositor::new(c.clone()))?;
    let n = &mut sn.node;
    let image_pub =
        n.create_publisher::<sensor_msgs::msg::Image>("compositor/image", qos::stage_output())?;
    let compressed_pub = n.create_publisher::<sensor_msgs::msg::CompressedImage>(
        "compositor/image/compressed",
        qos::stage_output(),
    )?;
    let mask_pub = n.create_publisher::<sensor_msgs::msg::Image>(
        "compositor/virtual_mask",
        qos::stage_output(),
    )?;
    let mut light_sub =
        n.subscribe::<arlight_msgs::msg::LightEstimate>("illumination/light", qos::lossless())?;
    let mut inputs = GrInputs::subscribe(&mut sn)?;
    let mut sync: ExactSync<Part, 2> = ExactSync::new([true, true], MAX_PENDING);
    let mut gate: AuxGate<[Option<Part>; 2]> = AuxGate::new(AUX_PATIENCE);
    let mut stats = CompositorStats::default();
    tracing::info!(node = %sn.name(), objects = compositor.objects().len(), "compositor node started");

    while !sn.shutting_down() {
        sn.spin(Duration::from_millis(50));
        if let Some(c) = sn.take_rebuilt() {
            compositor = c;
            tracing::info!("compositor rebuilt with the new parameters");
        }
        let bad_aux = gate.drain(&mut inputs);
        sn.diag.malformed("fusion/aux_gbuffers", bad_aux);
        sn.watch_input("filter/gbuffer");
        let mut intake = Intake::new(&mut sync, &mut sn.diag);
        stats.rejected += intake.take("filter/gbuffer", &mut inputs.gr, GR, |m| {
            m.value(|m| convert::gbuffer_from_msg(m).map(|(g, _)| g))
                .map(|g| Part::Gr(g, m.frame_id().to_owned()))
        });
        stats.rejected += intake.take("illumination/light", &mut light_sub, LIGHT, |m| {
            convert::light_from_msg(m).map(|l| Part::Light(Box::new(l)))
        });
        let ready = intake.finish();
        for (stamp, parts) in ready {
            gate.push(stamp, parts);
        }
        let fusion_up = sn.has_publisher("fusion/status");
        while let Some((stamp, [gr, light], aux)) = gate.next(fusion_up) {
            // A managed node that is not active takes its inputs in and drops them.
            if !sn.active() {
                continue;
            }
            let (Some(Part::Gr(gr, frame_id)), Some(Part::Light(light))) = (gr, light) else {
                continue;
            };
            let input = CompositorInput {
                gr: Arc::unwrap_or_clone(gr),
                aux,
                light: *light,
            };
            let composite = match compositor.process(input) {
                Ok(c) => c,
                Err(e) => {
                    stats.rejected += 1;
                    tracing::warn!("no AR frame for {stamp} ns: {e}");
                    continue;
                }
            };
            let time = time_from_ns(stamp);
            let mut image = convert::color_msg(&composite.image, 0.0, &frame_id);
            image.header.stamp = time.clone();
            image_pub.publish(&image)?;
            if compressed_pub.get_inter_process_subscription_count()? > 0 {
                let mut jpeg = convert::compressed_from_color(&composite.image, &frame_id);
                jpeg.header.stamp = time.clone();
                compressed_pub.publish(&jpeg)?;
            }
            let mask: Image<u8> = composite.virtual_mask.map(|&v| v * 255);
            let mut mask_msg = convert::mono_msg(&mask, 0.0, &frame_id);
            mask_msg.header.stamp = time;
            mask_pub.publish(&mask_msg)?;
            stats.published += 1;
            sn.diag.output(stamp);
            sn.diag.hardware_id(&frame_id);
        }
        sn.diag.tally(
            "composite",
            "rejected",
            &[
                ("published", stats.published as u64),
                ("rejected", stats.rejected as u64),
                ("unpaired", sync.dropped() as u64),
            ],
        );
    }
    tracing::info!(
        published = stats.published,
        rejected = stats.rejected,
        unpaired = sync.dropped(),
        "compositor node stopped"
    );
    Ok(stats)
}
