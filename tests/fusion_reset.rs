//! `fusion/reset` through the graph: while the sensor plays the Mitsuba sequence, a std_msgs/Empty
//! on `fusion/reset` makes the fusion node clear its volume — the next frame is bootstrapped again
//! from the ground-truth pose (status 0), the ones after it are tracked (status 1), and no frame
//! is lost.
mod common;

use arlight_ros::{qos, r2r};
use common::{node, spin_until, start_sensor};
use futures::{FutureExt, StreamExt};
use std::time::Duration;

#[test]
fn reset_clears_the_volume_and_bootstraps_again() {
    let ns = format!("reset_test_{}", std::process::id());
    let topic = |t: &str| format!("/{ns}/{t}");
    let mut n = node("reset_observer");
    let mut status = n
        .subscribe::<r2r::arlight_msgs::msg::TrackingStatus>(
            &topic("fusion/status"),
            qos::lossless().transient_local(),
        )
        .unwrap();
    let reset = n
        .create_publisher::<r2r::std_msgs::msg::Empty>(&topic("fusion/reset"), qos::lossless())
        .unwrap();
    // The sensor holds its first frame until fusion listens; fusion subscribes to its reset
    // topic once the camera is up.
    let _sensor = start_sensor(&ns, common::MITSUBA, 5.0, 1);
    let _fusion = common::start_fusion(&ns);
    spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "fusion's reset subscription",
        || reset.get_inter_process_subscription_count().unwrap_or(0) > 0,
    );

    let mut statuses: Vec<u8> = Vec::new();
    let mut reset_after = None;
    spin_until(
        &mut [&mut n],
        Duration::from_secs(240),
        "30 tracking statuses",
        || {
            while let Some(Some(m)) = status.next().now_or_never() {
                statuses.push(m.status);
            }
            if reset_after.is_none() && statuses.len() >= 8 {
                reset.publish(&r2r::std_msgs::msg::Empty {}).unwrap();
                reset_after = Some(statuses.len());
            }
            statuses.len() >= 30
        },
    );
    let at = reset_after.unwrap();
    assert_eq!(statuses[0], 0, "{statuses:?}");
    assert!(statuses[1..at].iter().all(|&s| s == 1), "{statuses:?}");
    // Exactly one more bootstrap after the reset, then tracking against the new volume.
    let boots: Vec<usize> = (at..30).filter(|&i| statuses[i] == 0).collect();
    assert_eq!(boots.len(), 1, "{statuses:?}");
    assert!(
        statuses[boots[0] + 1..].iter().all(|&s| s == 1),
        "tracked after the new bootstrap: {statuses:?}"
    );
}
