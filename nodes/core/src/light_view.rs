//! The estimate as people and robots look at it: the arrow an RViz user sees from the camera
//! toward the light, its colour by confidence, and the orientation of the frame that faces the
//! light (`frames::LIGHT_DOMINANT`). ROS-free, so the rules are tested without a graph; the ROS
//! node only copies these values into messages.
use crate::{LightEstimate, Se3};
use glam::{DQuat, DVec3};

/// Length of the arrow toward the light, metres: long enough to read beside a desk-sized scene,
/// short enough not to cross it.
pub const ARROW_LENGTH_M: f64 = 0.5;

/// The axis of the light frame that points toward the light: +x, REP 103's forward axis for a
/// frame without the `_optical` suffix, and the axis sensor_msgs/Illuminance reads its value
/// along ("received with the sensor's +X axis pointing toward the light source").
pub const LIGHT_FRAME_AXIS: DVec3 = DVec3::X;

/// Start and end of the arrow toward the light, world frame: from the camera position of the
/// frame (the translation of `t_world_camera`, Gr's `t_world_view`) [`ARROW_LENGTH_M`] along
/// the estimate's world direction toward the light.
pub fn arrow_world(light: &LightEstimate, t_world_camera: &Se3) -> [DVec3; 2] {
    let start = t_world_camera.translation;
    let toward = light
        .dominant_direction_world
        .as_dvec3()
        .normalize_or_zero();
    [start, start + toward * ARROW_LENGTH_M]
}

/// The arrow's colour, RGBA in [0, 1]: a linear ramp from red at confidence 0 to green at 1
/// (r = 1 − c, g = c, b = 0), opaque, so a glance tells a trusted light from guesswork.
/// Confidence outside [0, 1] (or NaN) is clamped (NaN counts as 0).
pub fn confidence_rgba(confidence: f32) -> [f32; 4] {
    let c = if confidence.is_nan() {
        0.0
    } else {
        confidence.clamp(0.0, 1.0)
    };
    [1.0 - c, c, 0.0, 1.0]
}

/// The rotation of the light frame in the camera optical frame: the shortest arc that turns
/// [`LIGHT_FRAME_AXIS`] onto the estimate's camera-frame direction toward the light, so the
/// frame's +x points at the light and its y, z are the camera's turned with it (for a light
/// straight behind the camera glam picks a half turn about an axis orthogonal to +x). A zero
/// direction, which no estimator produces, gives the identity rather than NaN.
pub fn light_frame_rotation(light: &LightEstimate) -> DQuat {
    let toward = light
        .dominant_direction_camera
        .as_dvec3()
        .normalize_or_zero();
    if toward == DVec3::ZERO {
        return DQuat::IDENTITY;
    }
    DQuat::from_rotation_arc(LIGHT_FRAME_AXIS, toward)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn light(world: Vec3, camera: Vec3) -> LightEstimate {
        LightEstimate {
            dominant_direction_world: world,
            dominant_direction_camera: camera,
            confidence: 0.5,
            ..LightEstimate::default()
        }
    }

    #[test]
    fn the_arrow_starts_at_the_camera_and_points_half_a_metre_toward_the_light() {
        let t = Se3::look_at(
            DVec3::new(1.5, -1.0, 1.2),
            DVec3::new(0.0, 0.0, 0.7),
            DVec3::Z,
        )
        .unwrap();
        let d = Vec3::new(0.0, 0.6, 0.8);
        let [start, end] = arrow_world(&light(d, Vec3::X), &t);
        assert_eq!(start, DVec3::new(1.5, -1.0, 1.2));
        let want = DVec3::new(1.5, -1.0 + 0.3, 1.2 + 0.4);
        assert!(end.distance(want) < 1e-6, "{end} vs {want}");
    }

    #[test]
    fn colour_runs_from_red_through_olive_to_green() {
        assert_eq!(confidence_rgba(0.0), [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(confidence_rgba(0.5), [0.5, 0.5, 0.0, 1.0]);
        assert_eq!(confidence_rgba(1.0), [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(confidence_rgba(f32::NAN), [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(confidence_rgba(3.0), [0.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn the_light_frame_turns_its_x_axis_onto_the_camera_direction() {
        let dirs = [
            Vec3::new(0.3, -0.8, 0.52).normalize(),
            Vec3::X,
            Vec3::NEG_X,
            Vec3::NEG_Y,
            Vec3::new(-0.1, 0.2, -0.97).normalize(),
        ];
        for d in dirs {
            let q = light_frame_rotation(&light(Vec3::Z, d));
            assert!((q.length() - 1.0).abs() < 1e-12);
            let x = q * DVec3::X;
            assert!(x.distance(d.as_dvec3()) < 1e-6, "{d}: +x went to {x}");
            // Shortest arc: the axis orthogonal to both stays put (unless d is ±x).
            let axis = DVec3::X.cross(d.as_dvec3());
            if axis.length() > 1e-3 {
                assert!((q * axis).distance(axis) < 1e-6, "{d}");
            }
        }
        assert_eq!(
            light_frame_rotation(&light(Vec3::Z, Vec3::ZERO)),
            DQuat::IDENTITY
        );
    }
}
