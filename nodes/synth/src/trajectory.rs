//! Camera paths: the orbit-and-bob around the reference point (small steps, 30 Hz stamps, as the
//! issue asks; its defaults reproduce the Mitsuba reference path) and a static camera.
use crate::scene::{CameraPath, Scene};
use arlight_core::{Se3, Stamp};
use glam::{DQuat, DVec3};

/// Stamp of frame 0 (the Mitsuba reference's first stamp).
pub const FIRST_STAMP: Stamp = Stamp::from_sec_nanosec(1_700_000_000, 0);
/// Frame rate of the stamps (Kinect v1).
pub const FPS: f64 = 30.0;

/// The TUM stamp of frame `i`, rounded to the microsecond as the TUM files print it.
pub fn stamp(i: usize) -> Stamp {
    let micros = (i as f64 / FPS * 1e6).round() as i64;
    Stamp::from_nanos(FIRST_STAMP.nanos() + micros * 1000)
}

/// Seconds from frame 0 to frame `i` (the scene's clock for moving objects).
pub fn seconds(i: usize) -> f32 {
    stamp(i).seconds_since(FIRST_STAMP) as f32
}

/// T_world_camera of frame `i` (optical frame: x right, y down, z forward).
pub fn pose(scene: &Scene, i: usize) -> Se3 {
    let target = scene.reference().as_dvec3();
    match &scene.camera {
        CameraPath::Orbit(o) => {
            let k = i as f64;
            let az = (o.start_azimuth_deg + o.azimuth_step_deg * k).to_radians();
            let r = o.radius
                + o.radius_amplitude
                    * (o.radius_freq_deg.to_radians() * k + o.radius_phase_rad).sin();
            let h = o.height
                + o.height_amplitude
                    * (o.height_freq_deg.to_radians() * k + o.height_phase_rad).sin();
            let roll = o.roll_amplitude_deg.to_radians() * (o.roll_freq_deg.to_radians() * k).sin();
            let eye = DVec3::new(target.x + r * az.cos(), target.y + r * az.sin(), h);
            canonical(look_at(eye, target) * Se3::new(DQuat::from_rotation_z(roll), DVec3::ZERO))
        }
        CameraPath::Static { eye } => canonical(look_at(DVec3::from(eye.map(f64::from)), target)),
    }
}

/// look_at with z up; a camera straight above the target looks along +y image-up instead.
fn look_at(eye: DVec3, target: DVec3) -> Se3 {
    Se3::look_at(eye, target, DVec3::Z)
        .or_else(|| Se3::look_at(eye, target, DVec3::Y))
        .unwrap_or(Se3::new(DQuat::IDENTITY, eye))
}

/// The same rotation with qw ≥ 0, the sign the Mitsuba reference (and most TUM files) print.
fn canonical(t: Se3) -> Se3 {
    if t.rotation.w < 0.0 {
        Se3::new(-t.rotation, t.translation)
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::pose::read_tum_trajectory;

    #[test]
    fn default_orbit_reproduces_the_mitsuba_path() {
        let path = arlight_core::test_data::mitsuba_sequence().join("groundtruth.txt");
        let truth = read_tum_trajectory(&path).unwrap();
        let scene = Scene::load("desk").unwrap();
        for (i, t) in truth.iter().enumerate() {
            assert_eq!(stamp(i), t.stamp, "stamp {i}");
            let ours = pose(&scene, i);
            let dt = ours.translation.distance(t.t_world_camera.translation);
            let dr = ours.rotation_angle_to(&t.t_world_camera).to_degrees();
            assert!(dt < 1e-6 && dr < 1e-4, "frame {i}: {dt} m, {dr}°");
            // The same quaternion sign as the reference file, so the text diffs cleanly.
            assert!(
                ours.rotation.dot(t.t_world_camera.rotation) > 0.0,
                "frame {i}"
            );
        }
    }

    #[test]
    fn orbit_steps_are_small() {
        let scene = Scene::load("desk").unwrap();
        for i in 0..60 {
            let (a, b) = (pose(&scene, i), pose(&scene, i + 1));
            let dt = a.translation.distance(b.translation);
            let dr = a.rotation_angle_to(&b).to_degrees();
            assert!(dt < 0.07 && dr < 2.5, "step {i}: {dt} m, {dr}°");
        }
    }
}
