//! A stage started with `--lifecycle` is a managed node as lifecycle_msgs defines it, driven
//! here from rclpy the way `ros2 lifecycle` and nav2's lifecycle manager do: it starts
//! unconfigured and fuses nothing while camera frames arrive, refuses `activate` before
//! `configure`, tracks once configured and activated, and its process ends after `shutdown`.
mod common;

use arlight_ros::r2r::geometry_msgs::msg::PoseStamped;
use arlight_ros::r2r::sensor_msgs::msg::Image;
use common::{next_message, node, sensor_args, start_node, MITSUBA};
use futures::{FutureExt, StreamExt};
use serde_json::json;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_managed_fusion_node_fuses_only_while_active() {
    let ns = format!("lifecycle_{}", std::process::id());
    let mut fusion = common::NodeProc::spawn(
        Command::new(env!("CARGO_BIN_EXE_arlight"))
            .args(["node", "fusion", "--lifecycle", "--ros-args", "-r"])
            .arg(format!("__ns:=/{ns}"))
            .args(["-p", "volume.resolution:=128"])
            .stdout(Stdio::null()),
    );
    let target = format!("/{ns}/fusion");
    let lifecycle = |commands: &[&str]| {
        let mut args = vec![target.as_str(), "60"];
        args.extend_from_slice(commands);
        common::rclpy::json("lifecycle.py", &args)
    };
    assert_eq!(
        lifecycle(&["get", "transitions", "activate"]),
        json!(["unconfigured", ["configure", "shutdown"], false])
    );

    let mut n = node("lifecycle_observer");
    let qos = arlight_ros::qos::lossless();
    let mut poses = n
        .subscribe::<PoseStamped>(&format!("/{ns}/fusion/pose"), qos.clone())
        .unwrap()
        .boxed();
    let mut depth = n
        .subscribe::<Image>(&format!("/{ns}/camera/depth/image"), qos)
        .unwrap()
        .boxed();
    let args = sensor_args(MITSUBA, 5.0, 2, &["loop:=true"]);
    let _sensor = start_node(&ns, &args.iter().map(String::as_str).collect::<Vec<_>>());
    // Frames arrive; an unconfigured node fuses none of them.
    let limit = Duration::from_secs(60);
    for _ in 0..3 {
        next_message(&mut [&mut n], &mut depth, limit, "camera frames");
    }
    assert!(
        poses.next().now_or_never().is_none(),
        "fused while unconfigured"
    );

    assert_eq!(
        lifecycle(&["configure", "activate", "get"]),
        json!([true, true, "active"])
    );
    next_message(&mut [&mut n], &mut poses, limit, "a pose once active");

    assert_eq!(lifecycle(&["deactivate", "shutdown"]), json!([true, true]));
    let start = Instant::now();
    while fusion.running() {
        assert!(
            start.elapsed() < Duration::from_secs(15),
            "the node still runs after shutdown"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// `--autostart` (launch_ros's `autostart` on a `lifecycle_node`): the node configures and
/// activates itself as it starts.
#[test]
fn an_autostarted_node_is_active_at_once() {
    let ns = format!("lifecycle_auto_{}", std::process::id());
    let _filter = common::NodeProc::spawn(
        Command::new(env!("CARGO_BIN_EXE_arlight"))
            .args(["node", "depth_filter", "--lifecycle", "--autostart"])
            .args(["--ros-args", "-r"])
            .arg(format!("__ns:=/{ns}"))
            .stdout(Stdio::null()),
    );
    let target = format!("/{ns}/depth_filter");
    assert_eq!(
        common::rclpy::json("lifecycle.py", &[&target, "60", "get", "transitions"]),
        json!(["active", ["deactivate", "shutdown"]])
    );
}
