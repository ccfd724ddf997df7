//! The sensor node's delivery policies from outside: the camera topics' QoS per `sensor.qos`
//! (reliable by default, like openni2_camera) and `pace_on` back-pressure. A test binary of its
//! own: run beside `graph_sensor_filter.rs`'s 30-frame graph they added load and DDS traffic while
//! that test's depth filter had to keep up (a CI rehearsal lost one Gr with them there).
mod common;

use arlight_ros::{qos, r2r};
use common::{node, start_node as start};
use futures::FutureExt;
use std::time::Duration;

/// The camera topics' offered QoS per `sensor.qos`: by default reliable keep-last-10 like
/// openni2_camera, so a subscriber with ROS's default QoS (reliable) receives frames; best effort
/// with `qos:=sensor_data`.
#[test]
fn camera_qos_is_reliable_by_default_like_openni2_camera() {
    // Discovery carries reliability and durability, not history (rmw reports it as Unknown).
    use r2r::qos::ReliabilityPolicy;
    for (param, reliability) in [
        (None, ReliabilityPolicy::Reliable),
        (Some("qos:=sensor_data"), ReliabilityPolicy::BestEffort),
    ] {
        let ns = format!("camera_qos_{}_{}", std::process::id(), param.is_some());
        let topic = format!("/{ns}/camera/color/image_raw");
        let mut n = node("qos_observer");
        // Reliable default-QoS subscriber, as `ros2 topic echo` or rviz would make it; it
        // matches only a reliable publisher, a best-effort one is still listed.
        let mut color = n
            .subscribe::<r2r::sensor_msgs::msg::Image>(&topic, r2r::QosProfile::default())
            .unwrap();
        let mut args = vec!["node".to_string(), "sensor".into(), "--ros-args".into()];
        let folder = format!("path:={}", common::MITSUBA);
        let fixed = [
            "rate:=fixed",
            "fixed_rate_hz:=10.0",
            "wait_for_subscribers:=1",
        ];
        for p in std::iter::once(folder.as_str()).chain(fixed).chain(param) {
            args.extend(["-p".to_string(), p.to_string()]);
        }
        let _sensor = start(&ns, &args.iter().map(String::as_str).collect::<Vec<_>>());
        let deadline = std::time::Instant::now() + Duration::from_secs(60);
        let offered = loop {
            let info = n.get_publishers_info_by_topic(&topic, false).unwrap();
            if let Some(p) = info.into_iter().next() {
                break p.qos_profile;
            }
            assert!(std::time::Instant::now() < deadline, "no camera publisher");
            n.spin_once(Duration::from_millis(20));
        };
        assert_eq!(offered.reliability, reliability, "{param:?}");
        if param.is_none() {
            let image = common::next_message(
                &mut [&mut n],
                &mut color,
                Duration::from_secs(60),
                "a color frame on a default-QoS subscription",
            );
            assert_eq!(
                (image.width, image.height, image.encoding.as_str()),
                (640, 480, "rgb8")
            );
        }
    }
}

/// `pace_on`: the sensor keeps at most `max_in_flight` frames out without an answer on the pace
/// topic, and the next frame follows each answer — back-pressure from the end of the graph.
#[test]
fn pace_on_holds_frames_until_the_graph_answers() {
    use futures::StreamExt;
    let ns = format!("pace_{}", std::process::id());
    let mut n = node("pace_observer");
    let answers = n
        .create_publisher::<r2r::std_msgs::msg::Empty>(
            &format!("/{ns}/pace_answers"),
            r2r::QosProfile::default(),
        )
        .unwrap();
    let mut color = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(
            &format!("/{ns}/camera/color/image_raw"),
            qos::lossless(),
        )
        .unwrap();
    let args = common::sensor_args(
        common::MITSUBA,
        1000.0,
        1,
        &[
            "rate:=as_fast_as_possible",
            "pace_on:=pace_answers",
            "max_in_flight:=2",
            "pace_timeout_s:=60.0",
        ],
    );
    let _sensor = start(&ns, &args.iter().map(String::as_str).collect::<Vec<_>>());
    let mut got = 0usize;
    let mut count = |n: &mut r2r::Node, limit: Duration| {
        let end = std::time::Instant::now() + limit;
        while std::time::Instant::now() < end {
            n.spin_once(Duration::from_millis(20));
            while let Some(Some(_)) = color.next().now_or_never() {
                got += 1;
            }
        }
        got
    };
    // Two frames go out, then the sensor waits for the graph.
    let mut seen = 0;
    let start_wait = std::time::Instant::now();
    while seen < 2 && start_wait.elapsed() < Duration::from_secs(60) {
        seen = count(&mut n, Duration::from_millis(200));
    }
    assert_eq!(seen, 2, "the first two frames");
    assert_eq!(
        count(&mut n, Duration::from_secs(2)),
        2,
        "held at 2 in flight"
    );
    for expected in [3, 4] {
        answers.publish(&r2r::std_msgs::msg::Empty {}).unwrap();
        let mut now = count(&mut n, Duration::from_millis(200));
        let t = std::time::Instant::now();
        while now < expected && t.elapsed() < Duration::from_secs(20) {
            now = count(&mut n, Duration::from_millis(200));
        }
        assert_eq!(now, expected, "one frame per answer");
        assert_eq!(
            count(&mut n, Duration::from_secs(1)),
            expected,
            "and no more"
        );
    }
}
