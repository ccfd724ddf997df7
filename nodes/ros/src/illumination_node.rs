//! The illumination estimation node (Section 5.1–5.2, "RadTransfer" and "LightEst"): radiance
//! transfer on Gr (with the auxiliary buffers of V as extra occluders) and the SH light fit.
//! Publishes the estimate, its direction, an environment picture, an RViz arrow, the
//! `light_dominant` tf frame and an illuminance reading ([`crate::light_outputs`]). The pose is
//! Gr's `t_world_view`, which the depth filter takes from fusion's Gv; without fusion the world
//! frame is the camera frame.
use crate::aux_gate::{AuxGate, GrInputs, AUX_PATIENCE};
use crate::convert;
use crate::convert::time_from_stamp;
use crate::diagnostics::{Level, Monitor};
use crate::driver::{self, StageLoop};
use crate::light_outputs::LightOutputs;
use crate::runner::{self, NodeError, NodeOptions, StageNode};
use crate::sync::Stamped;
use arlight_core::Stamp;
use arlight_core::{GBuffer, LightEstimate, LightValidity};
use arlight_illumination::{IlluminationConfig, IlluminationInput, LightEstimator};
use futures::{FutureExt, StreamExt};
use std::sync::Arc;

/// Under this confidence `illumination: light` is a WARN: the fit terms of the confidence
/// (relative residual, sample count, conditioning; `arlight_illumination::confidence`) then say
/// the estimate is mostly guesswork, and at 0 the compositor shades under an ambient light.
pub const LOW_CONFIDENCE: f32 = 0.25;

/// Runs the node until SIGINT.
pub fn run(options: &NodeOptions) -> Result<(), NodeError> {
    // Parameters set at run time are applied from now on, also while waiting for inputs.
    let (mut sn, estimator) = runner::start::<IlluminationConfig, _>(
        "illumination",
        options,
        IlluminationConfig::validate,
    )?
    .accept_live_changes(|c| LightEstimator::new(*c))?;
    let outputs = LightOutputs::new(&mut sn.node)?;
    // Each Gr waits for the auxiliary set of its frame.
    let inputs = GrInputs::subscribe(&mut sn)?;
    tracing::info!(node = %sn.name(), "illumination node started");
    let node = Illumination {
        outputs,
        inputs,
        gate: AuxGate::new(AUX_PATIENCE),
        fusion_up: false,
    };
    driver::drive(sn, estimator, node)
}

/// The node beside its estimator.
struct Illumination {
    outputs: LightOutputs,
    inputs: GrInputs,
    /// Gr with its camera frame, converted as it arrives.
    gate: AuxGate<(Arc<GBuffer>, String)>,
    /// Whether a fusion node ran when this tick's inputs were taken in.
    fusion_up: bool,
}

/// A Gr with its auxiliary set.
struct Frame {
    key: Stamp,
    gr: Arc<GBuffer>,
    camera_frame: String,
    aux: Arc<Vec<GBuffer>>,
    /// Fusion lost the camera on this frame.
    lost: bool,
}

impl StageLoop for Illumination {
    type Config = IlluminationConfig;
    type Stage = LightEstimator;
    type Frame = Frame;
    type Output = ();

    fn take_inputs(
        &mut self,
        sn: &mut StageNode<IlluminationConfig, LightEstimator>,
        _: &mut LightEstimator,
    ) -> Result<(), NodeError> {
        let bad_aux = self.gate.drain(&mut self.inputs);
        sn.diag.malformed("fusion/aux_gbuffers", bad_aux);
        sn.watch_input("filter/gbuffer");
        while let Some(Some(m)) = self.inputs.gr.next().now_or_never() {
            let stamp = m.stamp();
            sn.diag.input(stamp);
            match m.value(|m| convert::gbuffer_from_msg(m).map(|(g, _)| g)) {
                Ok(gr) => self.gate.push(stamp, (gr, m.frame_id().to_owned())),
                Err(e) => {
                    tracing::warn!("dropping a malformed Gr: {e}");
                    sn.diag.malformed("filter/gbuffer", 1);
                }
            }
        }
        self.fusion_up = sn.has_publisher("fusion/status");
        Ok(())
    }

    fn next_frame(
        &mut self,
        _: &mut StageNode<IlluminationConfig, LightEstimator>,
    ) -> Result<Option<Frame>, NodeError> {
        Ok(self
            .gate
            .next(self.fusion_up)
            .map(|(key, (gr, camera_frame), aux)| Frame {
                key,
                gr,
                camera_frame,
                aux,
                lost: self.gate.tracking_lost(key),
            }))
    }

    fn process(
        &mut self,
        sn: &mut StageNode<IlluminationConfig, LightEstimator>,
        estimator: &mut LightEstimator,
        frame: Frame,
    ) -> Result<(), NodeError> {
        let time = time_from_stamp(frame.key);
        let stamp = convert::stamp_from_time(&time);
        let t_world_camera = frame.gr.t_world_view;
        let input = IlluminationInput {
            gr: frame.gr,
            aux: frame.aux,
            t_world_camera,
            stamp,
        };
        let mut estimate = match estimator.estimate(input) {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!("no light estimate for {stamp:.6}: {e}");
                return Ok(());
            }
        };
        estimate.validity = LightValidity::judge(estimate.confidence, frame.lost);
        let camera_frame = &frame.camera_frame;
        self.outputs
            .publish(&estimate, &t_world_camera, camera_frame, &time)?;
        sn.diag.output(frame.key);
        sn.diag.hardware_id(camera_frame);
        record_light(&mut sn.diag, &estimate);
        Ok(())
    }

    /// `ros2 param set`: a new estimator; its temporal filter starts again.
    fn rebuilt(&mut self) {
        tracing::info!("light estimator rebuilt; temporal filter restarted");
    }

    fn stopped(self) {
        tracing::info!("illumination node stopped");
    }
}

/// The `illumination: light` status of `estimate`: a WARN when the light may be turned (fusion
/// lost the camera) or is barely constrained ([`LOW_CONFIDENCE`]).
fn record_light(diag: &mut Monitor, estimate: &LightEstimate) {
    let c = estimate.confidence;
    let (level, message) = if estimate.validity == LightValidity::LostTracking {
        (Level::Warn, format!("confidence {c:.2}, but fusion lost the camera on this frame: the world-frame light may be turned"))
    } else if c < LOW_CONFIDENCE {
        (Level::Warn, format!("confidence {c:.2}, under {LOW_CONFIDENCE}: the light is barely constrained by this frame"))
    } else {
        (Level::Ok, format!("confidence {c:.2}"))
    };
    diag.state(
        "light",
        level,
        message,
        &[
            ("validity", estimate.validity.name().to_owned()),
            ("confidence", format!("{c:.4}")),
            ("residual", format!("{:.5}", estimate.residual)),
            ("samples", estimate.sample_count.to_string()),
            ("intensity", format!("{:.4}", estimate.intensity)),
        ],
    );
}
