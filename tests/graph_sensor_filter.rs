//! The first two nodes as a graph of processes: `arlight node sensor` plays the Mitsuba reference
//! folder, `arlight node depth_filter` filters it, and a subscriber here checks the topic
//! contract — every frame on every topic with the source's stamps, REP 118 encodings, the
//! camera_info of the folder's calibration, ground truth, and Gr for every frame.
mod common;

use arlight_core::Stamp;
use arlight_ros::{convert, qos, r2r};
use common::{node, spin_until, start_node as start, start_sensor};
use futures::{FutureExt, StreamExt};
use std::collections::BTreeMap;
use std::time::Duration;

fn tum_stamps() -> Vec<Stamp> {
    let text = std::fs::read_to_string(format!("{}/rgb.txt", common::MITSUBA)).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| Stamp::parse_seconds(l.split_whitespace().next().unwrap()).unwrap())
        .collect()
}

#[test]
fn sensor_and_filter_nodes_deliver_every_frame_with_source_stamps() {
    let ns = format!("graph_test_{}", std::process::id());
    let mut n = node("graph_observer");
    let topic = |t: &str| format!("/{ns}/{t}");
    // Reliable keep-all, volatile: matches the sensor's lossless camera topics and the stages'
    // transient-local outputs alike.
    let q = qos::lossless();
    let mut color = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(&topic("camera/color/image_raw"), q.clone())
        .unwrap();
    let mut depth_raw = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(&topic("camera/depth/image_raw"), q.clone())
        .unwrap();
    let mut depth = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(&topic("camera/depth/image"), q.clone())
        .unwrap();
    let mut info = n
        .subscribe::<r2r::sensor_msgs::msg::CameraInfo>(
            &topic("camera/depth/camera_info"),
            q.clone(),
        )
        .unwrap();
    let mut pose = n
        .subscribe::<r2r::geometry_msgs::msg::PoseStamped>(&topic("ground_truth/pose"), q.clone())
        .unwrap();
    let mut gr = n
        .subscribe::<r2r::arlight_msgs::msg::GBuffer>(&topic("filter/gbuffer"), q)
        .unwrap();

    let _filter = start(&ns, &["node", "depth_filter", "--ros-args"]);
    // 3 Hz leaves the filter (release build, as `make test` runs it) time for every frame; two subscribers of the color
    // topic (the filter and this test) must listen before the first frame goes out.
    let _sensor = start_sensor(&ns, common::MITSUBA, 3.0, 2);

    let expected = tum_stamps();
    assert_eq!(expected.len(), 30);
    let mut seen: BTreeMap<&str, Vec<Stamp>> = BTreeMap::new();
    let mut checked_pixels = false;
    let mut last_counts = Vec::new();
    let done = |seen: &BTreeMap<&str, Vec<Stamp>>| {
        ["color", "raw", "depth", "info", "pose", "gr"]
            .iter()
            .all(|k| seen.get(k).is_some_and(|v| v.len() >= 30))
    };
    spin_until(
        &mut [&mut n],
        Duration::from_secs(240),
        "30 frames on every topic",
        || {
            let stamp =
                |t: &r2r::builtin_interfaces::msg::Time| arlight_ros::convert::stamp_from_time(t);
            while let Some(Some(m)) = color.next().now_or_never() {
                assert_eq!((m.encoding.as_str(), m.width, m.height), ("rgb8", 640, 480));
                assert_eq!(m.header.frame_id, "camera_color_optical_frame");
                seen.entry("color")
                    .or_default()
                    .push(stamp(&m.header.stamp));
            }
            while let Some(Some(m)) = depth_raw.next().now_or_never() {
                assert_eq!(m.encoding, "16UC1");
                seen.entry("raw").or_default().push(stamp(&m.header.stamp));
            }
            while let Some(Some(m)) = depth.next().now_or_never() {
                assert_eq!(m.encoding, "32FC1");
                if !checked_pixels {
                    // REP 118: metres, NaN where the PNG holds 0.
                    let d = convert::depth_from_msg(&m).unwrap();
                    let valid = d.valid_count();
                    assert!(valid > 100_000 && valid < 640 * 480, "{valid}");
                    checked_pixels = true;
                }
                seen.entry("depth")
                    .or_default()
                    .push(stamp(&m.header.stamp));
            }
            while let Some(Some(m)) = info.next().now_or_never() {
                assert_eq!(
                    convert::camera_info_from_msg(&m).unwrap(),
                    arlight_core::Intrinsics::kinect_vga()
                );
                seen.entry("info").or_default().push(stamp(&m.header.stamp));
            }
            while let Some(Some(m)) = pose.next().now_or_never() {
                assert_eq!(m.header.frame_id, "world");
                seen.entry("pose").or_default().push(stamp(&m.header.stamp));
            }
            while let Some(Some(m)) = gr.next().now_or_never() {
                let (g, _) = convert::gbuffer_from_msg(&m).unwrap();
                // No fusion node: the missing-Gv policy marks every valid pixel dynamic.
                let mask = g.source.expect("Gr carries the mask");
                assert!(mask
                    .as_slice()
                    .iter()
                    .all(|s| *s != arlight_core::PixelSource::Static));
                assert!(g.color.is_some());
                seen.entry("gr").or_default().push(stamp(&m.header.stamp));
            }
            // Printed with the failure when a topic falls short: which one, and how far.
            let counts: Vec<(&str, usize)> = seen.iter().map(|(k, v)| (*k, v.len())).collect();
            if counts != last_counts {
                eprintln!("frames per topic: {counts:?}");
                last_counts = counts;
            }
            done(&seen)
        },
    );
    for (topic, stamps) in &seen {
        assert_eq!(
            stamps, &expected,
            "{topic}: every frame once, in order, with the TUM stamp"
        );
    }
}

/// `stamps: now`: the sensor stamps each frame with the time it publishes it, not the
/// recording's (Mitsuba's stamps are from 2023), and depth and color of a frame share it.
#[test]
fn sensor_stamps_now_by_parameter() {
    let ns = format!("stamps_now_{}", std::process::id());
    let mut n = node("stamps_observer");
    let q = qos::lossless();
    let mut color = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(
            &format!("/{ns}/camera/color/image_raw"),
            q.clone(),
        )
        .unwrap();
    let mut depth = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(&format!("/{ns}/camera/depth/image"), q)
        .unwrap();
    let args = common::sensor_args(common::MITSUBA, 10.0, 1, &["stamps:=now"]);
    let _sensor = start(&ns, &args.iter().map(String::as_str).collect::<Vec<_>>());
    let c = common::next_message(
        &mut [&mut n],
        &mut color,
        Duration::from_secs(60),
        "a color frame",
    );
    let d = common::next_message(
        &mut [&mut n],
        &mut depth,
        Duration::from_secs(60),
        "a depth frame",
    );
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    let secs = |t: &r2r::builtin_interfaces::msg::Time| t.sec as f64 + t.nanosec as f64 * 1e-9;
    assert!(
        (now - secs(&c.header.stamp)).abs() < 30.0,
        "color stamp {:?} vs now {now}",
        c.header.stamp
    );
    assert_eq!(
        c.header.stamp, d.header.stamp,
        "depth and color of a frame share the stamp"
    );
    assert!(tum_stamps()
        .iter()
        .all(|&t| t != arlight_ros::convert::stamp_from_time(&c.header.stamp)));
}
