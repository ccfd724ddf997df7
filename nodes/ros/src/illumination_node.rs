//! The illumination estimation node (Section 5.1–5.2, "RadTransfer" and "LightEst"): radiance
//! transfer on Gr (with the auxiliary buffers of V as extra occluders) and the SH light fit.
//! Publishes the estimate, its direction, an environment picture, an RViz arrow, the
//! `light_dominant` tf frame and an illuminance reading ([`crate::light_outputs`]). The pose is
//! Gr's `t_world_view`, which the depth filter takes from fusion's Gv; without fusion the world
//! frame is the camera frame.
use crate::aux_gate::{AuxGate, GrInputs, AUX_PATIENCE};
use crate::convert;
use crate::diagnostics::Level;
use crate::light_outputs::LightOutputs;
use crate::runner::{self, NodeError, NodeOptions};
use crate::sync::{time_from_ns, Stamped};
use arlight_core::{GBuffer, LightValidity};
use arlight_illumination::{IlluminationConfig, IlluminationInput, LightEstimator};
use futures::{FutureExt, StreamExt};
use std::sync::Arc;
use std::time::Duration;

/// Under this confidence `illumination: light` is a WARN: the fit terms of the confidence
/// (relative residual, sample count, conditioning; `arlight_illumination::confidence`) then say
/// the estimate is mostly guesswork, and at 0 the compositor shades under an ambient light.
pub const LOW_CONFIDENCE: f32 = 0.25;

/// Runs the node until SIGINT.
pub fn run(options: &NodeOptions) -> Result<(), NodeError> {
    // Parameters set at run time are applied from now on, also while waiting for inputs.
    let (mut sn, mut estimator) = runner::start::<IlluminationConfig, _>(
        "illumination",
        options,
        IlluminationConfig::validate,
    )?
    .accept_live_changes(|c| LightEstimator::new(*c))?;
    let n = &mut sn.node;
    let outputs = LightOutputs::new(n)?;
    // Each Gr waits for the auxiliary set of its frame.
    let mut inputs = GrInputs::subscribe(&mut sn)?;
    // Gr with its camera frame, converted as it arrives.
    let mut gate: AuxGate<(Arc<GBuffer>, String)> = AuxGate::new(AUX_PATIENCE);
    tracing::info!(node = %sn.name(), "illumination node started");

    while !sn.shutting_down() {
        sn.spin(Duration::from_millis(50));
        // `ros2 param set`: a new estimator; its temporal filter starts again.
        if let Some(e) = sn.take_rebuilt() {
            estimator = e;
            tracing::info!("light estimator rebuilt; temporal filter restarted");
        }
        let bad_aux = gate.drain(&mut inputs);
        sn.diag.malformed("fusion/aux_gbuffers", bad_aux);
        sn.watch_input("filter/gbuffer");
        while let Some(Some(m)) = inputs.gr.next().now_or_never() {
            let stamp = m.stamp();
            sn.diag.input(stamp);
            match m.value(|m| convert::gbuffer_from_msg(m).map(|(g, _)| g)) {
                Ok(gr) => gate.push(stamp, (gr, m.frame_id().to_owned())),
                Err(e) => {
                    tracing::warn!("dropping a malformed Gr: {e}");
                    sn.diag.malformed("filter/gbuffer", 1);
                }
            }
        }
        let fusion_up = sn.has_publisher("fusion/status");
        while let Some((key, (gr, camera_frame), aux)) = gate.next(fusion_up) {
            // A managed node that is not active takes its inputs in and drops them.
            if !sn.active() {
                continue;
            }
            let gr = Arc::unwrap_or_clone(gr);
            let time = time_from_ns(key);
            let stamp = convert::stamp_from_time(&time);
            let t_world_camera = gr.t_world_view;
            let input = IlluminationInput {
                gr,
                aux,
                t_world_camera,
                stamp,
            };
            let mut estimate = match estimator.estimate(input) {
                Ok(l) => l,
                Err(e) => {
                    tracing::warn!("no light estimate for {stamp:.6}: {e}");
                    continue;
                }
            };
            estimate.validity = LightValidity::judge(estimate.confidence, gate.tracking_lost(key));
            outputs.publish(&estimate, &t_world_camera, &camera_frame, &time)?;
            sn.diag.output(key);
            sn.diag.hardware_id(&camera_frame);
            let c = estimate.confidence;
            let (level, message) = if estimate.validity == LightValidity::LostTracking {
                (Level::Warn, format!("confidence {c:.2}, but fusion lost the camera on this frame: the world-frame light may be turned"))
            } else if c < LOW_CONFIDENCE {
                (Level::Warn, format!("confidence {c:.2}, under {LOW_CONFIDENCE}: the light is barely constrained by this frame"))
            } else {
                (Level::Ok, format!("confidence {c:.2}"))
            };
            sn.diag.state(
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
    }
    tracing::info!("illumination node stopped");
    Ok(())
}
