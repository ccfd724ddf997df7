//! Tracking on the built-in synthetic desk orbit (the scene Mitsuba's reference was made of),
//! noiseless and with the Kinect-like depth noise of arlight-synth (axial σ growing with z²,
//! lateral edge jitter, projector shadows, dropouts at grazing angles), depth only and with the
//! photometric term as the nodes run it: the trajectory's ATE RMSE (TUM convention) must stay
//! within the floors, 2 cm noiseless and 4 cm with noise, and every frame be tracked.
mod orbit;

use arlight_fusion::TrackingStatus;
use arlight_synth::DepthNoise;
use orbit::{orbit, tracked, FRAMES};

#[test]
fn desk_orbit_ate_noiseless_and_with_kinect_noise() {
    for (noise, floor) in [(DepthNoise::None, 0.02), (DepthNoise::Kinect, 0.04)] {
        let (k, frames) = orbit("desk", noise, 2);
        for color in [false, true] {
            let (ate, statuses) = tracked(k, &frames, color);
            eprintln!(
                "synthetic desk orbit, {FRAMES} frames at {}x{}, noise {noise:?}, colour {color}: ATE RMSE {:.2} mm",
                k.width,
                k.height,
                ate * 1e3
            );
            assert!(
                ate <= floor,
                "{noise:?}, colour {color}: ATE RMSE {ate} m > {floor} m"
            );
            assert!(
                statuses[1..].iter().all(|&s| s == TrackingStatus::Tracking),
                "{noise:?}, colour {color}: {statuses:?}"
            );
        }
    }
}
