//! The illumination estimation node (Section 5.1–5.2, "RadTransfer" and "LightEst"): radiance
//! transfer on Gr (with the auxiliary buffers of V as extra occluders) and the SH light fit.
//! Publishes `illumination/light` (arlight_msgs/LightEstimate), `illumination/dominant_direction`
//! (toward the light, world frame) and `illumination/environment` (the estimated light as an
//! equirectangular picture for a person). The pose is Gr's `t_world_view`, which the depth
//! filter takes from fusion's Gv; without fusion the world frame is the camera frame.
use crate::runner::{self, NodeError};
use crate::sync::{aux_for, drain_aux_sets, stamp_ns, time_from_ns};
use crate::{convert, qos};
use arlight_core::{frames, sh, GBuffer};
use arlight_illumination::{IlluminationConfig, IlluminationInput, LightEstimator};
use futures::{FutureExt, StreamExt};
use r2r::{arlight_msgs, geometry_msgs, sensor_msgs};
use std::collections::{BTreeMap, VecDeque};
use std::path::Path;
use std::time::{Duration, Instant};

/// How long a Gr waits for its frame's status and auxiliary set before it is estimated with the
/// newest earlier set (a fusion node that stopped, a lost message).
const AUX_PATIENCE: Duration = Duration::from_secs(5);

/// Size of the environment picture: 2:1 equirectangular, enough for a low-order SH.
const ENV_WIDTH: u32 = 128;
const ENV_HEIGHT: u32 = 64;

/// Runs the node until SIGINT.
pub fn run(config_file: Option<&Path>) -> Result<(), NodeError> {
    let mut sn = runner::start::<IlluminationConfig, _>(
        "illumination",
        "illumination",
        config_file,
        IlluminationConfig::validate,
    )?;
    // Parameters set at run time are applied from now on, also while waiting for inputs.
    sn.accept_live_changes();
    let mut estimator = LightEstimator::new(sn.config).map_err(|e| NodeError::Invalid {
        node: "illumination".into(),
        reason: e.to_string(),
    })?;
    let n = &mut sn.node;
    let mut gr_sub =
        n.subscribe::<arlight_msgs::msg::GBuffer>("filter/gbuffer", qos::lossless())?;
    let mut aux_sub =
        n.subscribe::<arlight_msgs::msg::GBufferArray>("fusion/aux_gbuffers", qos::latched())?;
    let light_pub = n.create_publisher::<arlight_msgs::msg::LightEstimate>(
        "illumination/light",
        qos::stage_output(),
    )?;
    let dir_pub = n.create_publisher::<geometry_msgs::msg::Vector3Stamped>(
        "illumination/dominant_direction",
        qos::stage_output(),
    )?;
    let env_pub = n.create_publisher::<sensor_msgs::msg::Image>(
        "illumination/environment",
        qos::stage_output(),
    )?;
    // Auxiliary sets by stamp: each Gr uses the newest set made at or before its own frame, as
    // the one-process pipeline does, however far fusion has run ahead of the depth filter.
    let mut aux_sets: BTreeMap<i64, Vec<GBuffer>> = BTreeMap::new();
    let mut aux_in_use = None;
    // fusion/status says per frame whether an auxiliary set of that stamp is coming: a Gr waits
    // for its frame's status (and that set) while a fusion node runs. Keep-all, so no status is
    // pushed out of a short reader history while this node is busy estimating.
    let mut status_sub = sn
        .node
        .subscribe::<arlight_msgs::msg::TrackingStatus>("fusion/status", qos::lossless())?;
    let mut aux_due: BTreeMap<i64, bool> = BTreeMap::new();
    let mut waiting: VecDeque<(Instant, arlight_msgs::msg::GBuffer)> = VecDeque::new();
    tracing::info!(node = %sn.name(), "illumination node started");

    while !sn.shutting_down() {
        sn.spin(Duration::from_millis(50));
        // `ros2 param set`: a new estimator; its temporal filter starts again.
        if let Some(config) = sn.take_change() {
            match LightEstimator::new(*config) {
                Ok(e) => {
                    estimator = e;
                    tracing::info!("light estimator rebuilt; temporal filter restarted");
                }
                Err(e) => tracing::error!("new parameters not applied: {e}"),
            }
        }
        // The auxiliary buffers change every few frames (fusion's `aux.every_n_frames`).
        drain_aux_sets(&mut aux_sub, &mut aux_sets);
        while let Some(Some(m)) = status_sub.next().now_or_never() {
            aux_due.insert(stamp_ns(&m.header.stamp), m.aux_updated);
        }
        while let Some(Some(m)) = gr_sub.next().now_or_never() {
            waiting.push_back((Instant::now(), m));
        }
        let fusion_up = sn.has_publisher("fusion/status");
        while let Some((since, m)) = waiting.front() {
            let s = stamp_ns(&m.header.stamp);
            let ready = match aux_due.get(&s) {
                _ if !fusion_up => true,
                Some(false) => true,
                Some(true) => aux_sets.contains_key(&s),
                None => false,
            };
            if !ready && since.elapsed() < AUX_PATIENCE {
                break;
            }
            if !ready {
                tracing::warn!("Gr of {s} ns: its frame's auxiliary buffers did not arrive within {AUX_PATIENCE:?}; using the newest earlier set");
            }
            let Some((_, m)) = waiting.pop_front() else {
                break;
            };
            aux_due = aux_due.split_off(&s);
            let (gr, stamp) = match convert::gbuffer_from_msg(&m) {
                Ok(g) => g,
                Err(e) => {
                    tracing::warn!("dropping a malformed Gr: {e}");
                    continue;
                }
            };
            let camera_frame = m.header.frame_id.clone();
            let t_world_camera = gr.t_world_view;
            let (aux_stamp, aux) = aux_for(&mut aux_sets, stamp_ns(&m.header.stamp));
            if aux_stamp != aux_in_use {
                tracing::info!("Gr of {stamp:.6} and later: auxiliary buffers of {aux_stamp:?} ns");
                aux_in_use = aux_stamp;
            }
            let input = IlluminationInput {
                gr,
                aux,
                t_world_camera,
                stamp,
            };
            let estimate = match estimator.estimate(input) {
                Ok(l) => l,
                Err(e) => {
                    tracing::warn!("no light estimate for {stamp:.6}: {e}");
                    continue;
                }
            };
            let time = time_from_ns(stamp_ns(&m.header.stamp));
            let mut light = convert::light_msg(&estimate, frames::WORLD, &camera_frame);
            light.header.stamp = time.clone();
            light_pub.publish(&light)?;
            let mut dir = convert::dominant_direction_msg(&estimate, frames::WORLD);
            dir.header.stamp = time.clone();
            dir_pub.publish(&dir)?;
            let mut env = convert::color_msg(
                &sh::equirect_picture(&estimate.sh_world, ENV_WIDTH, ENV_HEIGHT),
                stamp,
                frames::WORLD,
            );
            env.header.stamp = time;
            env_pub.publish(&env)?;
        }
    }
    tracing::info!("illumination node stopped");
    Ok(())
}
