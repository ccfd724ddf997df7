//! Ground-truth poses for frame stamps. TUM's motion capture runs at 100 Hz on its own clock, so
//! a frame rarely has a pose at exactly its stamp: we interpolate (lerp the translation, slerp the
//! rotation) between the two poses around the stamp when both are within the tolerance, take the
//! nearest one within the tolerance when only one is, and report none otherwise (a capture
//! dropout must not hand evaluation a pose from elsewhere).
use arlight_core::pose::StampedPose;
use arlight_core::{Se3, Stamp};

/// A ground-truth trajectory sorted by stamp.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    poses: Vec<StampedPose>,
}

impl Trajectory {
    pub fn new(mut poses: Vec<StampedPose>) -> Self {
        poses.sort_by_key(|p| p.stamp);
        Self { poses }
    }

    /// T_world_camera at `stamp`, per the module's rule.
    pub fn pose_at(&self, stamp: Stamp, tolerance: f64) -> Option<Se3> {
        let hi = self.poses.partition_point(|p| p.stamp < stamp);
        let after = self.poses.get(hi);
        if let Some(p) = after.filter(|p| p.stamp == stamp) {
            return Some(p.t_world_camera);
        }
        let before = hi.checked_sub(1).and_then(|i| self.poses.get(i));
        let near = |p: &&StampedPose| p.stamp.seconds_since(stamp).abs() <= tolerance;
        match (before.filter(near), after.filter(near)) {
            (Some(a), Some(b)) => {
                let s = stamp.seconds_since(a.stamp) / b.stamp.seconds_since(a.stamp);
                let (ta, tb) = (a.t_world_camera, b.t_world_camera);
                Some(Se3::new(
                    ta.rotation.slerp(tb.rotation, s),
                    ta.translation.lerp(tb.translation, s),
                ))
            }
            (Some(p), None) | (None, Some(p)) => Some(p.t_world_camera),
            (None, None) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    fn traj() -> Trajectory {
        let pose = |stamp, x, angle| StampedPose {
            stamp: Stamp::from_secs_f64(stamp),
            t_world_camera: Se3::new(DQuat::from_rotation_z(angle), DVec3::new(x, 0.0, 0.0)),
        };
        Trajectory::new(vec![
            pose(1.01, 1.0, 0.2),
            pose(1.0, 0.0, 0.0),
            pose(2.0, 5.0, 0.0),
        ])
    }

    #[test]
    fn exact_stamps_return_the_file_pose() {
        let t = traj().pose_at(Stamp::from_secs_f64(1.01), 0.02).unwrap();
        assert_eq!(t.translation, DVec3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn between_two_close_poses_it_interpolates() {
        let t = traj().pose_at(Stamp::from_secs_f64(1.0025), 0.02).unwrap();
        assert!((t.translation.x - 0.25).abs() < 1e-9);
        assert!((t.rotation_angle_to(&Se3::IDENTITY) - 0.05).abs() < 1e-9);
    }

    #[test]
    fn one_close_pose_is_taken_and_none_beyond_tolerance() {
        assert_eq!(
            traj()
                .pose_at(Stamp::from_secs_f64(1.025), 0.02)
                .unwrap()
                .translation
                .x,
            1.0
        );
        assert_eq!(
            traj()
                .pose_at(Stamp::from_secs_f64(1.99), 0.02)
                .unwrap()
                .translation
                .x,
            5.0
        );
        assert!(traj().pose_at(Stamp::from_secs_f64(1.5), 0.02).is_none());
        assert!(traj().pose_at(Stamp::from_secs_f64(0.5), 0.02).is_none());
        assert!(Trajectory::default()
            .pose_at(Stamp::from_secs_f64(1.0), 0.02)
            .is_none());
    }
}
