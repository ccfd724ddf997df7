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
//! Every message carries the stamp of the depth frame it came from, bit for bit.
use crate::convert;
use crate::qos;
use crate::sync::{time_from_ns, StampNs};
use arlight_core::frames;
use arlight_fusion::FusionOutput;
use r2r::{arlight_msgs, geometry_msgs, tf2_msgs, Publisher};

/// The node's output publishers.
pub struct FusionOutputs {
    tf: Publisher<tf2_msgs::msg::TFMessage>,
    pose: Publisher<geometry_msgs::msg::PoseStamped>,
    status: Publisher<arlight_msgs::msg::TrackingStatus>,
    gv: Publisher<arlight_msgs::msg::GBuffer>,
    aux: Publisher<arlight_msgs::msg::GBufferArray>,
}

impl FusionOutputs {
    /// Creates every output topic on `n`: per-frame stage outputs, and the auxiliary buffers
    /// latched (made only every few frames: a subscriber that joins later gets the last ones).
    pub fn new(n: &mut r2r::Node) -> Result<Self, r2r::Error> {
        let q = qos::stage_output;
        Ok(Self {
            tf: n.create_publisher("/tf", q())?,
            pose: n.create_publisher("fusion/pose", q())?,
            status: n.create_publisher("fusion/status", q())?,
            gv: n.create_publisher("fusion/gbuffer", q())?,
            aux: n.create_publisher("fusion/aux_gbuffers", qos::latched())?,
        })
    }

    /// Publishes `out`, the fusion of the depth frame at `stamp` from camera `frame_id`.
    pub fn publish(
        &self,
        out: &FusionOutput,
        stamp: StampNs,
        frame_id: &str,
    ) -> Result<(), r2r::Error> {
        let time = time_from_ns(stamp);
        let secs = stamp as f64 * 1e-9;
        let mut tf = convert::tf_message(&out.t_world_camera, secs, frames::WORLD, frame_id);
        tf.transforms[0].header.stamp = time.clone();
        self.tf.publish(&tf)?;
        let mut pose = convert::pose_stamped_msg(&out.t_world_camera, secs, frames::WORLD);
        pose.header.stamp = time.clone();
        self.pose.publish(&pose)?;
        self.status.publish(&convert::tracking_status_msg(
            out.status,
            out.icp.as_ref(),
            !out.aux.is_empty(),
            time.clone(),
            frames::WORLD,
        ))?;
        // The auxiliary buffers before Gv: they must reach the illumination node before the Gr
        // that the depth filter makes from this Gv.
        if !out.aux.is_empty() {
            let mut aux = convert::gbuffer_array_msg(&out.aux, secs, frames::WORLD);
            aux.header.stamp = time.clone();
            for b in &mut aux.buffers {
                b.header.stamp = time.clone();
            }
            self.aux.publish(&aux)?;
        }
        let mut gv = convert::gbuffer_msg(&out.gv, secs, frame_id);
        gv.header.stamp = time;
        self.gv.publish(&gv)?;
        Ok(())
    }
}
