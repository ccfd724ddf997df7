//! An rclpy node (the official Python client from the same prefix, nothing we wrote) receives a
//! LightEstimate and an Image from an r2r node, with correct field values.
mod common;

use arlight_core::{Image, LightEstimate, LightValidity, Stamp};
use arlight_ros::{convert, qos, r2r};
use common::rclpy::python;
use common::{node, spin_until, unique_topic};
use glam::Vec3;
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn rclpy_receives_light_and_image_from_r2r() {
    let light_topic = unique_topic("light");
    let image_topic = unique_topic("image");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/python/receive_light_and_image.py"
    );
    let mut child = Command::new(python())
        .args([script, &light_topic, &image_topic, "40"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start python");

    let mut n = node("r2r_to_rclpy");
    let light_pub = n
        .create_publisher::<r2r::arlight_msgs::msg::LightEstimate>(
            &light_topic,
            qos::stage_output(),
        )
        .unwrap();
    let image_pub = n
        .create_publisher::<r2r::sensor_msgs::msg::Image>(&image_topic, qos::stage_output())
        .unwrap();
    // Wait for the Python subscriptions to match instead of sleeping.
    spin_until(
        &mut [],
        Duration::from_secs(40),
        "rclpy subscriptions",
        || {
            light_pub
                .get_inter_process_subscription_count()
                .unwrap_or(0)
                > 0
                && image_pub
                    .get_inter_process_subscription_count()
                    .unwrap_or(0)
                    > 0
        },
    );

    let light = LightEstimate {
        stamp: Stamp::from_sec_nanosec(1_700_000_000, 500_000_000),
        sh_world: std::array::from_fn(|i| 0.1 * i as f32 - 0.5),
        ambient_sh_rgb: std::array::from_fn(|i| i as f32),
        dominant_direction_world: Vec3::new(-0.454519, -0.454519, 0.766044),
        intensity_rgb: [0.75, 0.5, 0.25],
        ambient_sh_world: std::array::from_fn(|i| 0.05 * i as f32),
        confidence: 0.75,
        validity: LightValidity::LostTracking,
        sample_count: 999,
        ..Default::default()
    };
    let image = Image::from_fn(640, 480, |u, v| {
        [(u % 251) as u8, (v % 241) as u8, ((u + v) % 7) as u8]
    });
    let image_bytes: Vec<u8> = image.as_slice().iter().flatten().copied().collect();
    let light_msg = convert::light_msg(&light, "world", "camera_color_optical_frame");
    let image_msg = convert::color_msg(
        &image,
        Stamp::from_sec_nanosec(1_700_000_000, 500_000_000),
        "camera_color_optical_frame",
    );
    // Reliable QoS: one publication each is delivered once matched; repeat at a slow pace in case
    // the Python side's reader was not yet ready when the match was reported.
    let start = Instant::now();
    let mut last = None::<Instant>;
    loop {
        if last.is_none_or(|t| t.elapsed() > Duration::from_secs(2)) {
            light_pub.publish(&light_msg).unwrap();
            image_pub.publish(&image_msg).unwrap();
            last = Some(Instant::now());
        }
        std::thread::sleep(Duration::from_millis(20));
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "rclpy receiver failed: {status}");
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(45),
            "rclpy receiver did not finish"
        );
    }
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    let got: serde_json::Value =
        serde_json::from_str(out.trim()).expect("one JSON line from rclpy");

    let l = &got["light"];
    assert_eq!(l["frame_id"], "world");
    assert_eq!(l["sec"], 1700000000);
    assert_eq!(l["nanosec"], 500000000);
    assert_eq!(l["sh_bands"], 4);
    let sh: Vec<f32> = l["sh"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    assert_eq!(sh, light.sh_world.to_vec());
    assert_eq!(l["ambient"].as_array().unwrap().len(), 27);
    let floats = |key: &str| -> Vec<f32> {
        l[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect()
    };
    assert_eq!(floats("ambient_sh"), light.ambient_sh_world.to_vec());
    assert_eq!(floats("intensity_rgb"), light.intensity_rgb.to_vec());
    assert!((l["dir"][2].as_f64().unwrap() - 0.766044).abs() < 1e-6);
    assert_eq!(l["samples"], 999);
    assert!((l["confidence"].as_f64().unwrap() - 0.75).abs() < 1e-7);
    // The state reaches Python as the message's own constant.
    assert_eq!(l["validity"], l["lost_tracking_code"]);
    assert_eq!(l["validity"], 2);

    let i = &got["image"];
    assert_eq!(
        (i["width"].as_u64(), i["height"].as_u64()),
        (Some(640), Some(480))
    );
    assert_eq!(i["encoding"], "rgb8");
    assert_eq!(i["step"], 1920);
    assert_eq!(i["len"], 640 * 480 * 3);
    let first: Vec<u8> = i["first_pixels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as u8)
        .collect();
    assert_eq!(first, image_bytes[..9].to_vec());
    let checksum = image_bytes.iter().map(|&b| b as u64).sum::<u64>() % 1000003;
    assert_eq!(i["checksum"].as_u64(), Some(checksum));
}
