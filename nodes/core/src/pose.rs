//! Rigid transforms SE(3) and TUM trajectory files.
//!
//! Naming (nvblox's convention): `t_world_camera` maps points from the camera frame into the world
//! frame, so `t_world_camera * t_camera_point` reads right and a wrong order reads wrong. Stored in
//! f64: TUM timestamps and world translations lose millimetres in f32 after long trajectories;
//! kernels take [`Se3::to_affine`] in f32.
use crate::Stamp;
use glam::{Affine3A, DMat3, DQuat, DVec3, Mat3A, Vec3A};
use std::ops::Mul;
use std::path::Path;

/// A rigid transform: rotate, then translate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    pub rotation: DQuat,
    pub translation: DVec3,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Se3 {
    pub const IDENTITY: Self = Self {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// A transform from a rotation (normalised here, as file data rarely is exactly) and translation.
    pub fn new(rotation: DQuat, translation: DVec3) -> Self {
        Self {
            rotation: rotation.normalize(),
            translation,
        }
    }

    /// The camera pose that sits at `eye` and looks at `target` with the world's z axis up, in the
    /// optical convention (x right, y down, z forward). `None` when looking straight up or down.
    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3) -> Option<Self> {
        let z = (target - eye).try_normalize()?;
        let x = z.cross(up).try_normalize()?;
        let y = z.cross(x);
        let r = DMat3::from_cols(x, y, z);
        Some(Self::new(DQuat::from_mat3(&r), eye))
    }

    pub fn inverse(&self) -> Self {
        let r = self.rotation.conjugate();
        Self {
            rotation: r,
            translation: -(r * self.translation),
        }
    }

    #[inline]
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    #[inline]
    pub fn transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }

    /// The f32 affine transform the per-pixel kernels use.
    pub fn to_affine(&self) -> Affine3A {
        let m = DMat3::from_quat(self.rotation).as_mat3();
        Affine3A {
            matrix3: Mat3A::from(m),
            translation: Vec3A::from(self.translation.as_vec3()),
        }
    }

    /// Rotation angle of `self⁻¹ · other` in radians (for tracking and relocalisation gates).
    pub fn rotation_angle_to(&self, other: &Self) -> f64 {
        let d = self.rotation.conjugate() * other.rotation;
        2.0 * d.w.abs().min(1.0).acos()
    }
}

impl Mul for Se3 {
    type Output = Se3;
    /// `t_a_b * t_b_c = t_a_c`.
    fn mul(self, rhs: Se3) -> Se3 {
        Se3 {
            rotation: (self.rotation * rhs.rotation).normalize(),
            translation: self.rotation * rhs.translation + self.translation,
        }
    }
}

/// One line of a TUM trajectory: `t tx ty tz qx qy qz qw`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedPose {
    /// TUM files use Unix time in seconds with microseconds.
    pub stamp: Stamp,
    /// T_world_camera: the camera's optical centre and orientation in the world.
    pub t_world_camera: Se3,
}

/// Why a TUM trajectory could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TumError {
    #[error("cannot read TUM trajectory {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}:{line}: {reason}; a TUM trajectory line is `timestamp tx ty tz qx qy qz qw`")]
    Parse {
        path: String,
        line: usize,
        reason: String,
    },
}

/// Parses TUM trajectory text; `#` lines and blank lines are comments. `origin` names the source
/// in errors.
pub fn parse_tum_trajectory(text: &str, origin: &str) -> Result<Vec<StampedPose>, TumError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let err = |reason: String| TumError::Parse {
            path: origin.into(),
            line: i + 1,
            reason,
        };
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 8 {
            return Err(err(format!("expected 8 numbers, found {}", fields.len())));
        }
        let stamp = Stamp::parse_seconds(fields[0]).map_err(|e| err(e.to_string()))?;
        let mut v = [0f64; 8];
        for (slot, f) in v.iter_mut().zip(&fields).skip(1) {
            *slot = f
                .parse()
                .map_err(|_| err(format!("`{f}` is not a number")))?;
            if !slot.is_finite() {
                return Err(err(format!("`{f}` is not finite")));
            }
        }
        let q = DQuat::from_xyzw(v[4], v[5], v[6], v[7]);
        if q.length() < 1e-6 {
            return Err(err("quaternion has zero length".into()));
        }
        let t_world_camera = Se3::new(q, DVec3::new(v[1], v[2], v[3]));
        out.push(StampedPose {
            stamp,
            t_world_camera,
        });
    }
    Ok(out)
}

/// Reads a TUM trajectory file.
pub fn read_tum_trajectory(path: &Path) -> Result<Vec<StampedPose>, TumError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| TumError::Io {
        path: shown.clone(),
        source,
    })?;
    parse_tum_trajectory(&text, &shown)
}

/// Formats poses as TUM trajectory text (with a header line), the inverse of
/// [`parse_tum_trajectory`] to 1e-9 in translation and quaternion.
pub fn format_tum_trajectory(poses: &[StampedPose]) -> String {
    let mut s = String::from("# timestamp tx ty tz qx qy qz qw\n");
    for p in poses {
        let (t, q) = (p.t_world_camera.translation, p.t_world_camera.rotation);
        s.push_str(&format!(
            "{:.6} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9}\n",
            p.stamp, t.x, t.y, t.z, q.x, q.y, q.z, q.w
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn sample() -> Se3 {
        Se3::new(
            DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.2, 1.1),
            DVec3::new(1.0, -2.0, 0.5),
        )
    }

    #[test]
    fn inverse_composes_to_identity() {
        let t = sample();
        let id = t * t.inverse();
        assert_abs_diff_eq!(id.translation.length(), 0.0, epsilon = 1e-12);
        assert!(id.rotation_angle_to(&Se3::IDENTITY) < 1e-7);
    }

    #[test]
    fn composition_order_matches_point_mapping() {
        let (a, b) = (sample(), Se3::new(DQuat::from_rotation_z(0.5), DVec3::X));
        let p = DVec3::new(0.2, 0.3, 0.4);
        let direct = a.transform_point(b.transform_point(p));
        assert_abs_diff_eq!(
            (a * b).transform_point(p).distance(direct),
            0.0,
            epsilon = 1e-12
        );
        let f = (a * b).to_affine().transform_point3(p.as_vec3());
        assert_abs_diff_eq!(f.as_dvec3().distance(direct), 0.0, epsilon = 1e-5);
    }

    #[test]
    fn look_at_points_the_optical_axis_at_the_target() {
        let eye = DVec3::new(1.0, -1.5, 1.2);
        let target = DVec3::new(0.0, 0.0, 0.45);
        let t = Se3::look_at(eye, target, DVec3::Z).unwrap();
        let forward = t.transform_vector(DVec3::Z);
        assert_abs_diff_eq!(
            forward.dot((target - eye).normalize()),
            1.0,
            epsilon = 1e-12
        );
        // Image "down" (optical +y) points downward in the world.
        assert!(t.transform_vector(DVec3::Y).z < 0.0);
        assert!(Se3::look_at(DVec3::ZERO, DVec3::Z, DVec3::Z).is_none());
    }

    #[test]
    fn tum_text_round_trips() {
        let poses = vec![
            StampedPose {
                stamp: Stamp::from_sec_nanosec(1_700_000_000, 0),
                t_world_camera: sample(),
            },
            StampedPose {
                stamp: Stamp::parse_seconds("1700000000.033333").unwrap(),
                t_world_camera: Se3::IDENTITY,
            },
        ];
        let back = parse_tum_trajectory(&format_tum_trajectory(&poses), "mem").unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in poses.iter().zip(&back) {
            assert_eq!(a.stamp, b.stamp);
            let d = a
                .t_world_camera
                .translation
                .distance(b.t_world_camera.translation);
            assert!(d < 1e-8);
            assert!(a.t_world_camera.rotation_angle_to(&b.t_world_camera) < 1e-6);
        }
    }

    #[test]
    fn tum_errors_name_the_line() {
        let err = parse_tum_trajectory("# header\n1 2 3 4 0 0 0 1\n1 2 3\n", "gt.txt").unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("gt.txt:3:"), "{msg}");
        assert!(msg.contains("expected 8 numbers"), "{msg}");
        let err = parse_tum_trajectory("1 2 x 4 0 0 0 1", "gt.txt").unwrap_err();
        assert!(err.to_string().contains("`x` is not a number"));
    }

    #[test]
    fn reads_the_mitsuba_ground_truth() {
        let path = crate::test_data::mitsuba_sequence().join("groundtruth.txt");
        let poses = read_tum_trajectory(&path).unwrap();
        assert_eq!(poses.len(), 30);
        let first = poses[0].t_world_camera;
        assert_abs_diff_eq!(first.translation.x, -0.583212959, epsilon = 1e-9);
        // The orbit camera looks at the reference point (0, 0, 0.45).
        let to_ref = (DVec3::new(0.0, 0.0, 0.45) - first.translation).normalize();
        assert!(first.transform_vector(DVec3::Z).dot(to_ref) > 0.99);
    }
}
