//! What the fusion node publishes for each fused frame:
//!
//! | topic | type | what |
//! |---|---|---|
//! | `/tf` | tf2_msgs/TFMessage | world → camera optical frame, the tracked pose |
//! | `fusion/pose` | geometry_msgs/PoseStamped | the same pose, in the world frame |
//! | `fusion/status` | arlight_msgs/TrackingStatus | the tracking state and its alignment |
//! | `fusion/aux_gbuffers` | arlight_msgs/GBufferArray | the auxiliary buffers (latched), when made |
//! | `fusion/gbuffer` | arlight_msgs/GBuffer | Gv, the volume seen from the camera |
//!
//! Every message carries the stamp of the depth frame it came from, bit for bit. The G-buffers
//! go to nodes hosted in the same process in memory ([`crate::local`]).
use crate::convert::time_from_stamp;
use crate::local::{Local, Outlet};
use crate::runner::StageNode;
use crate::{convert, qos};
use arlight_core::Stamp;
use arlight_core::{frames, GBuffer};
use arlight_fusion::FusionOutput;
use r2r::{arlight_msgs, geometry_msgs, tf2_msgs, Publisher};
use serde::{de::DeserializeOwned, Serialize};
use std::sync::Arc;

/// The node's output publishers.
pub struct FusionOutputs {
    tf: Publisher<tf2_msgs::msg::TFMessage>,
    pose: Publisher<geometry_msgs::msg::PoseStamped>,
    status: Publisher<arlight_msgs::msg::TrackingStatus>,
    gv: Outlet<GBuffer, arlight_msgs::msg::GBuffer>,
    aux: Outlet<Vec<GBuffer>, arlight_msgs::msg::GBufferArray>,
}

impl FusionOutputs {
    /// Creates every output topic on `n`: per-frame stage outputs, and the auxiliary buffers
    /// latched (made only every few frames: a subscriber that joins later gets the last ones).
    pub fn new<C: Serialize + DeserializeOwned, S>(
        sn: &mut StageNode<C, S>,
    ) -> Result<Self, r2r::Error> {
        let q = qos::stage_output;
        let n = &mut sn.node;
        let (tf, pose, status) = (
            n.create_publisher("/tf", q())?,
            n.create_publisher("fusion/pose", q())?,
            n.create_publisher("fusion/status", q())?,
        );
        Ok(Self {
            tf,
            pose,
            status,
            gv: sn.outlet("fusion/gbuffer", q(), false)?,
            aux: sn.outlet("fusion/aux_gbuffers", qos::latched(), true)?,
        })
    }

    /// Publishes `out`, the fusion of the depth frame at `stamp` from camera `frame_id`; its
    /// auxiliary buffers move into the message (left empty in `out`).
    pub fn publish(
        &self,
        out: &mut FusionOutput,
        stamp: Stamp,
        frame_id: &str,
    ) -> Result<(), r2r::Error> {
        self.tf.publish(&convert::tf_message(
            &out.t_world_camera,
            stamp,
            frames::WORLD,
            frame_id,
        ))?;
        self.pose.publish(&convert::pose_stamped_msg(
            &out.t_world_camera,
            stamp,
            frames::WORLD,
        ))?;
        self.status.publish(&convert::tracking_status_msg(
            out.status,
            out.icp.as_ref(),
            !out.aux.is_empty(),
            time_from_stamp(stamp),
            frames::WORLD,
        ))?;
        // The auxiliary buffers before Gv: they must reach the illumination node before the Gr
        // that the depth filter makes from this Gv.
        if !out.aux.is_empty() {
            let aux = Local {
                stamp,
                frame_id: frames::WORLD.into(),
                value: Arc::new(std::mem::take(&mut out.aux)),
            };
            self.aux.publish(aux, |a| {
                convert::gbuffer_array_msg(&a.value, a.stamp, frames::WORLD)
            })?;
        }
        let gv = Local {
            stamp,
            frame_id: frame_id.into(),
            value: Arc::clone(&out.gv),
        };
        self.gv
            .publish(gv, |g| convert::gbuffer_msg(&g.value, g.stamp, frame_id))?;
        Ok(())
    }
}
