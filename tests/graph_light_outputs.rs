//! The illumination node's outputs for RViz and robot perception, read by rclpy (the official
//! Python client, nothing we wrote) from a running graph on the built-in synthetic desk
//! (sensor → fusion → depth_filter → illumination): for every trusted light estimate, the
//! `illumination/marker` arrow of the same stamp starts at fusion's camera position and points
//! along the estimate's `dominant_direction`, the /tf frame `light_dominant` hangs off the
//! camera optical frame with +x along `dominant_direction_camera`, and `illumination/illuminance`
//! carries a finite positive reading in that frame.
mod common;

use arlight_core::light_view::ARROW_LENGTH_M;
use common::rclpy::{self, Seen};
use common::start_node as start;
use glam::{DQuat, DVec3};
use serde_json::Value;
use std::time::Duration;

fn vec3(v: &Value) -> DVec3 {
    let c = |i: usize| {
        v[i].as_f64()
            .unwrap_or_else(|| panic!("no number {i} in {v}"))
    };
    DVec3::new(c(0), c(1), c(2))
}

fn stamp(v: &Value) -> (u64, u64) {
    (v["sec"].as_u64().unwrap(), v["nanosec"].as_u64().unwrap())
}

/// The line of `topic` with the stamp of `light` that `pick` accepts.
fn of_stamp<'a>(
    seen: &'a Seen,
    topic: &str,
    light: &Value,
    pick: impl Fn(&Value) -> bool,
) -> Option<&'a Value> {
    seen.get(topic)?
        .iter()
        .find(|v| stamp(v) == stamp(light) && pick(v))
}

/// The light estimates with confidence > 0 whose marker, light frame, illuminance and fusion
/// pose of the same stamp have all arrived.
fn complete<'a>(seen: &'a Seen, camera: &str) -> Vec<&'a Value> {
    let Some(lights) = seen.get("light") else {
        return Vec::new();
    };
    lights
        .iter()
        .filter(|l| l["confidence"].as_f64().unwrap() > 0.0)
        .filter(|l| {
            of_stamp(seen, "marker", l, |_| true).is_some()
                && of_stamp(seen, "illuminance", l, |_| true).is_some()
                && of_stamp(seen, "tf", l, |t| t["child"] == "light_dominant").is_some()
                && of_stamp(seen, "tf", l, |t| t["child"] == camera).is_some()
        })
        .collect()
}

#[test]
fn marker_light_frame_and_illuminance_follow_each_light_estimate() {
    let pid = std::process::id();
    let ns = format!("light_outputs_test_{pid}");
    // /tf is one topic for every graph on the domain: a camera frame of this graph's own.
    let camera = format!("camera_color_optical_frame_{pid}");
    // Longer than the wait below, so the wait times out before the echo ends.
    let echo = rclpy::echo(
        "echo_light_outputs.py",
        &["240".into(), ns.clone(), camera.clone()],
    );
    let _stages = common::start_estimation_stages(&ns);
    let frame_ids = [
        format!("color_frame_id:={camera}"),
        format!("depth_frame_id:={camera}"),
    ];
    let sensor_args = common::sensor_args(
        "desk",
        5.0,
        2,
        &[
            "source:=synthetic",
            "synthetic.frames:=5",
            "synthetic.spp:=2",
            "pace_on:=illumination/light",
            &frame_ids[0],
            &frame_ids[1],
        ],
    );
    let _sensor = start(
        &ns,
        &sensor_args.iter().map(String::as_str).collect::<Vec<_>>(),
    );

    let mut seen = Seen::new();
    rclpy::receive(
        &echo,
        "topic",
        &mut seen,
        Duration::from_secs(200),
        "two trusted light estimates with their marker, light frame and illuminance",
        &|seen| complete(seen, &camera).len() >= 2,
    );
    for light in complete(&seen, &camera) {
        assert_eq!(light["frame_id"], "world", "{light}");
        assert_eq!(light["camera_frame_id"], camera.as_str(), "{light}");
        let c = light["confidence"].as_f64().unwrap();

        // The arrow: from the camera position (fusion's world → camera transform of the frame)
        // half a metre toward the light, coloured red → green by confidence.
        let marker = of_stamp(&seen, "marker", light, |_| true).unwrap();
        assert_eq!(marker["frame_id"], "world", "{marker}");
        assert_eq!(
            (&marker["ns"], &marker["id"]),
            (&"illumination".into(), &0.into())
        );
        assert_eq!(
            (marker["type"].as_i64(), marker["action"].as_i64()),
            (Some(0), Some(0)),
            "ARROW, ADD: {marker}"
        );
        let points = marker["points"].as_array().unwrap();
        assert_eq!(points.len(), 2, "{marker}");
        let (start_at, end) = (vec3(&points[0]), vec3(&points[1]));
        let pose = of_stamp(&seen, "tf", light, |t| t["child"] == camera.as_str()).unwrap();
        let camera_at = vec3(&pose["translation"]);
        assert!(
            start_at.distance(camera_at) < 1e-6,
            "arrow starts at {start_at}, camera at {camera_at}"
        );
        let arrow = end - start_at;
        assert!((arrow.length() - ARROW_LENGTH_M).abs() < 1e-6, "{arrow}");
        let toward = vec3(&light["dir"]);
        assert!(
            arrow.normalize().distance(toward) < 1e-4,
            "arrow {arrow} vs dominant_direction {toward}"
        );
        let rgba: Vec<f64> = marker["color"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let want = [1.0 - c, c, 0.0, 1.0];
        assert!(
            rgba.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6),
            "{rgba:?} at confidence {c}"
        );

        // The light frame: at the camera origin, +x toward the light as the camera sees it.
        let frame = of_stamp(&seen, "tf", light, |t| t["child"] == "light_dominant").unwrap();
        assert_eq!(frame["frame_id"], camera.as_str(), "{frame}");
        assert!(vec3(&frame["translation"]).length() < 1e-12, "{frame}");
        let q = frame["rotation"].as_array().unwrap();
        let q = DQuat::from_xyzw(
            q[0].as_f64().unwrap(),
            q[1].as_f64().unwrap(),
            q[2].as_f64().unwrap(),
            q[3].as_f64().unwrap(),
        );
        let x = q * DVec3::X;
        let toward_camera = vec3(&light["dir_camera"]);
        assert!(
            x.distance(toward_camera) < 1e-5,
            "+x of light_dominant {x} vs {toward_camera}"
        );

        // The reading, in that frame.
        let lux = of_stamp(&seen, "illuminance", light, |_| true).unwrap();
        assert_eq!(lux["frame_id"], "light_dominant", "{lux}");
        let v = lux["value"].as_f64().unwrap();
        assert!(v.is_finite() && v > 0.0, "{lux}");
        assert_eq!(lux["variance"].as_f64(), Some(0.0), "{lux}");
    }
}
