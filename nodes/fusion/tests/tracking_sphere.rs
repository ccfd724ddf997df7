//! Tracking on the built-in synthetic `sphere` scene (a sphere on a floor, the camera orbiting
//! it, front_left lamp, 30 frames at 320×240), noiseless and with arlight-synth's Kinect noise.
//! The scene is rotationally symmetric about the vertical axis through the sphere, so depth alone
//! leaves that rotation free: with depth only, every frame is degenerate (the free direction
//! follows the motion prior, which cannot know the orbit's azimuth rate) but none is lost; with
//! colour (`FusionInput::color`), the photometric term pins it (the shading is fixed in the world).
//!
//! The photometric term acts only in the directions depth leaves free (module `icp`), so scenes
//! depth constrains track exactly as with depth alone.
//!
//! Measured: depth only 277 mm ATE RMSE (noiseless and Kinect: every frame degenerate, 3 lost
//! with noise); with colour 59.1 mm noiseless, 3.9 mm with Kinect noise (none lost; the
//! photometric term runs coarse to fine and in depth's weak directions as well as its free
//! ones). Floors: 1 cm with Kinect noise (the project's goal is 2 cm on the desk); noiseless the
//! 2 cm goal is **not met** (the azimuth is under-estimated by ≈ 0.35° a frame, cause not
//! found), so 7 cm only guards against regressions; colour must cut the depth-only error to a
//! third or less, and depth alone must lose no noiseless frame.
mod orbit;

use arlight_fusion::TrackingStatus;
use arlight_synth::DepthNoise;
use orbit::{orbit, tracked};

#[test]
fn sphere_orbit_ate_noiseless_and_with_kinect_noise() {
    let mut failed = Vec::new();
    for (noise, floor) in [(DepthNoise::None, 0.07), (DepthNoise::Kinect, 0.01)] {
        let (k, frames) = orbit("sphere", noise, 4);
        let mut depth_only = f64::NAN;
        for color in [false, true] {
            let (ate, statuses) = tracked(k, &frames, color);
            let count = |s| statuses.iter().filter(|&&x| x == s).count();
            eprintln!(
                "sphere orbit, noise {noise:?}, colour {color}: ATE RMSE {:.2} mm; tracking {}, degenerate {}, lost {}",
                ate * 1e3,
                count(TrackingStatus::Tracking),
                count(TrackingStatus::Degenerate),
                count(TrackingStatus::Lost)
            );
            if !color {
                depth_only = ate;
                if noise == DepthNoise::None && count(TrackingStatus::Lost) > 0 {
                    failed.push(format!("{noise:?}, depth only: frames lost: {statuses:?}"));
                }
                continue;
            }
            if ate > floor {
                failed.push(format!("{noise:?}: ATE RMSE {ate} m > {floor} m"));
            }
            if ate * 3.0 > depth_only {
                failed.push(format!(
                    "{noise:?}: colour {ate} m vs depth only {depth_only} m"
                ));
            }
        }
    }
    assert!(failed.is_empty(), "{failed:?}");
}
