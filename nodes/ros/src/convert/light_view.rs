//! The estimate for RViz and robot perception: the `illumination/marker` arrow, the /tf frame
//! `light_dominant` and the `illumination/illuminance` reading. The rules (arrow, colour, frame
//! orientation, irradiance) live in `arlight_core::light_view` and `LightEstimate`; these only
//! fill the messages.
use super::{header, pose_msg, tf_message};
use arlight_core::light_view::{arrow_world, confidence_rgba, light_frame_rotation};
use arlight_core::{frames, LightEstimate, Se3};
use glam::DVec3;
use r2r::geometry_msgs::msg::{Point, Vector3};
use r2r::sensor_msgs::msg::Illuminance;
use r2r::std_msgs::msg::ColorRGBA;
use r2r::tf2_msgs::msg::TFMessage;
use r2r::visualization_msgs::msg::Marker;

/// The marker's namespace and id: one arrow per node, replaced by every estimate.
pub const MARKER_NS: &str = "illumination";
pub const MARKER_ID: i32 = 0;

/// Arrow thickness, metres (Marker's two-point ARROW: scale.x shaft diameter, scale.y head
/// diameter, scale.z head length).
const ARROW_SCALE: Vector3 = Vector3 {
    x: 0.02,
    y: 0.05,
    z: 0.1,
};

fn point(p: DVec3) -> Point {
    Point {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// The `illumination/marker` message, world frame: an ARROW from the camera position of the
/// frame toward the light (`arlight_core::light_view::arrow_world`), coloured by confidence.
/// At confidence 0 it is a DELETE of the same namespace and id instead: RViz then removes the
/// arrow, which is what its users expect of "no light known" (a Marker display keeps the last
/// ADD forever otherwise), while a zero-alpha arrow would still hand a direction that the
/// estimate disowns to any node that reads the topic. The next trusted estimate adds it again.
pub fn marker_msg(l: &LightEstimate, t_world_camera: &Se3, world_frame: &str) -> Marker {
    let base = Marker {
        header: header(l.stamp, world_frame),
        ns: MARKER_NS.to_owned(),
        id: MARKER_ID,
        type_: Marker::ARROW as i32,
        // The two points carry the arrow; the pose stays the identity (a zero quaternion is
        // an error to RViz).
        pose: pose_msg(&Se3::IDENTITY),
        ..Default::default()
    };
    if l.confidence <= 0.0 {
        return Marker {
            action: Marker::DELETE as i32,
            ..base
        };
    }
    let [r, g, b, a] = confidence_rgba(l.confidence);
    Marker {
        action: Marker::ADD as i32,
        scale: ARROW_SCALE,
        color: ColorRGBA { r, g, b, a },
        points: arrow_world(l, t_world_camera).map(point).to_vec(),
        ..base
    }
}

/// The /tf message camera optical frame → `light_dominant`: at the camera origin, turned so
/// that its +x points toward the light (`arlight_core::light_view::light_frame_rotation`).
/// `None` at confidence 0, where the estimate holds no light to point at.
pub fn light_frame_tf(l: &LightEstimate, camera_frame: &str) -> Option<TFMessage> {
    (l.confidence > 0.0).then(|| {
        let t_camera_light = Se3::new(light_frame_rotation(l), DVec3::ZERO);
        tf_message(
            &t_camera_light,
            l.stamp,
            camera_frame,
            frames::LIGHT_DOMINANT,
        )
    })
}

/// The `illumination/illuminance` message in the `light_dominant` frame (whose +x faces the
/// light, as sensor_msgs/Illuminance asks): `LightEstimate::irradiance_toward_light`, the
/// linear image intensity of a real surface facing the light — not lux, the fit has no
/// photometric calibration — with variance 0 ("unknown" in the message's own definition).
/// `None` at confidence 0, with the frame: a reading of 0 there would tell an exposure
/// controller the scene went dark when the fit merely found no light.
pub fn illuminance_msg(l: &LightEstimate) -> Option<Illuminance> {
    (l.confidence > 0.0).then(|| Illuminance {
        header: header(l.stamp, frames::LIGHT_DOMINANT),
        illuminance: l.irradiance_toward_light() as f64,
        variance: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::Stamp;
    use glam::{DQuat, Vec3};

    fn estimate(confidence: f32) -> LightEstimate {
        LightEstimate {
            stamp: Stamp::from_secs_f64(1700000000.5),
            dominant_direction_world: Vec3::new(0.0, 0.6, 0.8),
            dominant_direction_camera: Vec3::new(0.36, -0.48, 0.8),
            intensity: 1.5,
            ambient_sh_world: arlight_core::sh::project(|_| 0.1, 20_000),
            confidence,
            ..LightEstimate::default()
        }
    }

    fn pose() -> Se3 {
        Se3::new(DQuat::from_rotation_z(0.3), DVec3::new(1.0, -2.0, 0.5))
    }

    #[test]
    fn the_marker_is_an_arrow_from_the_camera_toward_the_light_coloured_by_confidence() {
        let m = marker_msg(&estimate(0.5), &pose(), "world");
        assert_eq!((m.type_, m.action), (0, 0), "ARROW, ADD");
        assert_eq!((m.ns.as_str(), m.id), (MARKER_NS, MARKER_ID));
        assert_eq!(m.header.frame_id, "world");
        assert_eq!(
            (m.header.stamp.sec, m.header.stamp.nanosec),
            (1700000000, 500_000_000)
        );
        let [s, e] = [&m.points[0], &m.points[1]];
        assert_eq!((s.x, s.y, s.z), (1.0, -2.0, 0.5));
        let d = DVec3::new(e.x - s.x, e.y - s.y, e.z - s.z);
        assert!(d.distance(DVec3::new(0.0, 0.3, 0.4)) < 1e-6, "{d}");
        let c = &m.color;
        assert_eq!((c.r, c.g, c.b, c.a), (0.5, 0.5, 0.0, 1.0));
        assert_eq!(m.pose.orientation.w, 1.0);
        assert!(m.scale.x > 0.0 && m.scale.y > m.scale.x && m.scale.z > 0.0);
        let green = marker_msg(&estimate(1.0), &pose(), "world").color;
        assert_eq!((green.r, green.g, green.a), (0.0, 1.0, 1.0));
    }

    #[test]
    fn no_confidence_deletes_the_arrow_and_publishes_no_frame_or_reading() {
        let l = estimate(0.0);
        let m = marker_msg(&l, &pose(), "world");
        assert_eq!(m.action, 2, "DELETE");
        assert_eq!((m.ns.as_str(), m.id), (MARKER_NS, MARKER_ID));
        assert!(m.points.is_empty());
        assert!(light_frame_tf(&l, "cam").is_none());
        assert!(illuminance_msg(&l).is_none());
    }

    #[test]
    fn the_light_frame_hangs_off_the_camera_with_x_toward_the_light() {
        let l = estimate(0.8);
        let tf = light_frame_tf(&l, "camera_color_optical_frame").unwrap();
        let t = &tf.transforms[0];
        assert_eq!(t.header.frame_id, "camera_color_optical_frame");
        assert_eq!(t.child_frame_id, "light_dominant");
        let p = &t.transform.translation;
        assert_eq!((p.x, p.y, p.z), (0.0, 0.0, 0.0));
        let q = &t.transform.rotation;
        let x = DQuat::from_xyzw(q.x, q.y, q.z, q.w) * DVec3::X;
        assert!(x.distance(DVec3::new(0.36, -0.48, 0.8)) < 1e-6, "{x}");
    }

    #[test]
    fn the_illuminance_is_the_irradiance_toward_the_light_in_the_light_frame() {
        let m = illuminance_msg(&estimate(0.8)).unwrap();
        assert_eq!(m.header.frame_id, "light_dominant");
        // 1.5 direct plus a constant ambient radiance 0.1 over the hemisphere: π·0.1.
        let want = 1.5 + std::f64::consts::PI * 0.1;
        assert!((m.illuminance - want).abs() < 1e-3, "{}", m.illuminance);
        assert_eq!(m.variance, 0.0);
    }
}
