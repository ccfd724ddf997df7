//! SE(3) ↔ geometry_msgs. `t_world_camera` becomes a Pose of the camera in the world and the /tf
//! transform world → camera optical frame (tf2's parent → child: it maps child points into the
//! parent, the same meaning as our `t_parent_child`).
use super::{header, ConvertError};
use arlight_core::Se3;
use arlight_core::Stamp;
use glam::{DQuat, DVec3};
use r2r::geometry_msgs::msg::{
    Point, Pose, PoseStamped, Quaternion, Transform, TransformStamped, Vector3,
};
use r2r::tf2_msgs::msg::TFMessage;

pub fn pose_msg(t: &Se3) -> Pose {
    let (p, q) = (t.translation, t.rotation);
    Pose {
        position: Point {
            x: p.x,
            y: p.y,
            z: p.z,
        },
        orientation: Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        },
    }
}

pub fn transform_msg(t: &Se3) -> Transform {
    let (p, q) = (t.translation, t.rotation);
    Transform {
        translation: Vector3 {
            x: p.x,
            y: p.y,
            z: p.z,
        },
        rotation: Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        },
    }
}

fn se3(topic_type: &'static str, p: [f64; 3], q: [f64; 4]) -> Result<Se3, ConvertError> {
    let quat = DQuat::from_xyzw(q[0], q[1], q[2], q[3]);
    if !(p.iter().chain(&q).all(|v| v.is_finite()) && quat.length() > 1e-6) {
        return Err(ConvertError::Value {
            topic_type,
            field: "orientation",
            value: format!("position {p:?}, quaternion {q:?}"),
            fix: "publish finite values and a non-zero quaternion",
        });
    }
    Ok(Se3::new(quat, DVec3::from_array(p)))
}

/// The transform of a Pose, refusing NaN and zero quaternions.
pub fn pose_from_msg(m: &Pose) -> Result<Se3, ConvertError> {
    let (p, q) = (&m.position, &m.orientation);
    se3("geometry_msgs/Pose", [p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
}

/// The transform of a Transform, refusing NaN and zero quaternions.
pub fn se3_from_transform(m: &Transform) -> Result<Se3, ConvertError> {
    let (p, q) = (&m.translation, &m.rotation);
    se3(
        "geometry_msgs/Transform",
        [p.x, p.y, p.z],
        [q.x, q.y, q.z, q.w],
    )
}

/// `t_world_camera` as a PoseStamped in the world frame (the `fusion/pose` topic).
pub fn pose_stamped_msg(t_world_camera: &Se3, stamp: Stamp, world_frame: &str) -> PoseStamped {
    PoseStamped {
        header: header(stamp, world_frame),
        pose: pose_msg(t_world_camera),
    }
}

/// The /tf message world → camera optical frame.
pub fn tf_message(t_parent_child: &Se3, stamp: Stamp, parent: &str, child: &str) -> TFMessage {
    TFMessage {
        transforms: vec![TransformStamped {
            header: header(stamp, parent),
            child_frame_id: child.to_owned(),
            transform: transform_msg(t_parent_child),
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_round_trip_and_bad_quaternions_are_refused() {
        let t = Se3::new(DQuat::from_rotation_y(0.7), DVec3::new(1.0, 2.0, 3.0));
        let back = pose_from_msg(&pose_msg(&t)).unwrap();
        assert!(back.translation.distance(t.translation) < 1e-12);
        assert!(back.rotation_angle_to(&t) < 1e-9);
        let back = se3_from_transform(&transform_msg(&t)).unwrap();
        assert!(back.rotation_angle_to(&t) < 1e-9);
        let mut bad = pose_msg(&t);
        bad.orientation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        assert!(pose_from_msg(&bad).is_err());
        bad.orientation.w = f64::NAN;
        assert!(pose_from_msg(&bad).is_err());
        let tf = tf_message(&t, Stamp::from_secs_f64(2.0), "world", "cam");
        assert_eq!(tf.transforms[0].child_frame_id, "cam");
        assert_eq!(tf.transforms[0].header.frame_id, "world");
    }
}
