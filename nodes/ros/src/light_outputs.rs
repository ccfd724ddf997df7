//! What the illumination node publishes for each estimate, for AR renderers, people and robots:
//!
//! | topic | type | what |
//! |---|---|---|
//! | `illumination/light` | arlight_msgs/LightEstimate | the full estimate |
//! | `illumination/dominant_direction` | geometry_msgs/Vector3Stamped | toward the light (world) |
//! | `illumination/environment` | sensor_msgs/Image | the SH light as an equirect picture |
//! | `illumination/marker` | visualization_msgs/Marker | RViz arrow, camera → light |
//! | `/tf` | tf2_msgs/TFMessage | camera optical frame → `light_dominant` (+x toward the light) |
//! | `illumination/illuminance` | sensor_msgs/Illuminance | irradiance toward the light |
//!
//! The frame and the illuminance go out only at confidence > 0, the marker as a DELETE at 0
//! (`convert::light_view`). Every message carries the stamp of the Gr it came from.
use crate::convert;
use crate::qos;
use arlight_core::{frames, sh, LightEstimate, Se3};
use r2r::builtin_interfaces::msg::Time;
use r2r::{arlight_msgs, geometry_msgs, sensor_msgs, tf2_msgs, visualization_msgs, Publisher};

/// Size of the environment picture: 2:1 equirectangular, enough for a low-order SH.
const ENV_WIDTH: u32 = 128;
const ENV_HEIGHT: u32 = 64;

/// The node's output publishers.
pub struct LightOutputs {
    light: Publisher<arlight_msgs::msg::LightEstimate>,
    direction: Publisher<geometry_msgs::msg::Vector3Stamped>,
    environment: Publisher<sensor_msgs::msg::Image>,
    marker: Publisher<visualization_msgs::msg::Marker>,
    tf: Publisher<tf2_msgs::msg::TFMessage>,
    illuminance: Publisher<sensor_msgs::msg::Illuminance>,
}

impl LightOutputs {
    /// Creates every output topic on `n` (per-frame stage outputs: `qos::stage_output`).
    pub fn new(n: &mut r2r::Node) -> Result<Self, r2r::Error> {
        let q = qos::stage_output;
        Ok(Self {
            light: n.create_publisher("illumination/light", q())?,
            direction: n.create_publisher("illumination/dominant_direction", q())?,
            environment: n.create_publisher("illumination/environment", q())?,
            marker: n.create_publisher("illumination/marker", q())?,
            tf: n.create_publisher("/tf", q())?,
            illuminance: n.create_publisher("illumination/illuminance", q())?,
        })
    }

    /// Publishes `estimate` of the frame seen from `t_world_camera` in `camera_frame`, every
    /// message stamped `time` (the Gr's own stamp, not the estimate's f64 seconds rounded back).
    pub fn publish(
        &self,
        estimate: &LightEstimate,
        t_world_camera: &Se3,
        camera_frame: &str,
        time: &Time,
    ) -> Result<(), r2r::Error> {
        let mut light = convert::light_msg(estimate, frames::WORLD, camera_frame);
        light.header.stamp = time.clone();
        self.light.publish(&light)?;
        let mut dir = convert::dominant_direction_msg(estimate, frames::WORLD);
        dir.header.stamp = time.clone();
        self.direction.publish(&dir)?;
        let picture = sh::equirect_picture(&estimate.sh_world, ENV_WIDTH, ENV_HEIGHT);
        let mut env = convert::color_msg(&picture, estimate.stamp, frames::WORLD);
        env.header.stamp = time.clone();
        self.environment.publish(&env)?;
        let mut marker = convert::marker_msg(estimate, t_world_camera, frames::WORLD);
        marker.header.stamp = time.clone();
        self.marker.publish(&marker)?;
        if let Some(mut tf) = convert::light_frame_tf(estimate, camera_frame) {
            tf.transforms[0].header.stamp = time.clone();
            self.tf.publish(&tf)?;
        }
        if let Some(mut lux) = convert::illuminance_msg(estimate) {
            lux.header.stamp = time.clone();
            self.illuminance.publish(&lux)?;
        }
        Ok(())
    }
}
