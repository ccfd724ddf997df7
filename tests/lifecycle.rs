//! A stage started with `--lifecycle` is a managed node as lifecycle_msgs defines it, driven
//! here from rclpy the way `ros2 lifecycle` and nav2's lifecycle manager do: it starts
//! unconfigured and fuses nothing while camera frames arrive, refuses `activate` before
//! `configure`, tracks once configured and activated, and its process ends after `shutdown`. A
//! whole estimation graph of managed nodes comes up in order under such a manager.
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
    // The process exits once its DDS participant is torn down, which on a loaded machine was
    // seen to take over 15 s after the node had stopped; a node that never exits still fails.
    let start = Instant::now();
    while fusion.running() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the node still runs 60 s after shutdown"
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

/// Several managed nodes brought up the way nav2's lifecycle manager does it: all configured,
/// then activated consumers first (fusion, depth filter, illumination, then the camera), so no
/// stage drops a frame its upstream sent while it was inactive. Until the camera is active no
/// light estimate appears; once the last node is active the graph estimates the light; shut
/// down in reverse order, every process ends.
#[test]
fn a_manager_brings_the_estimation_graph_up_in_order() {
    let ns = format!("lifecycle_graph_{}", std::process::id());
    let managed = |stage: &str, extra: &[&str]| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_arlight"));
        cmd.args(["node", stage, "--lifecycle", "--ros-args", "-r"])
            .arg(format!("__ns:=/{ns}"))
            .args(extra)
            .stdout(Stdio::null());
        common::NodeProc::spawn(&mut cmd)
    };
    let camera_params = sensor_args(MITSUBA, 5.0, 2, &["loop:=true"]);
    let camera_params: Vec<&str> = camera_params[3..].iter().map(String::as_str).collect();
    let mut nodes = [
        (
            "fusion",
            managed("fusion", &["-p", "volume.resolution:=128"]),
        ),
        ("depth_filter", managed("depth_filter", &[])),
        ("illumination", managed("illumination", &[])),
        ("sensor", managed("sensor", &camera_params)),
    ];
    let lifecycle = |stage: &str, commands: &[&str]| {
        let target = format!("/{ns}/{stage}");
        let mut args = vec![target.as_str(), "60"];
        args.extend_from_slice(commands);
        common::rclpy::json("lifecycle.py", &args)
    };
    let mut n = node("lifecycle_graph_observer");
    let mut light = n
        .subscribe::<arlight_ros::r2r::arlight_msgs::msg::LightEstimate>(
            &format!("/{ns}/illumination/light"),
            arlight_ros::qos::lossless(),
        )
        .unwrap()
        .boxed();
    for (stage, _) in &nodes {
        assert_eq!(
            lifecycle(stage, &["configure", "get"]),
            json!([true, "inactive"])
        );
    }
    for (stage, _) in &nodes[..3] {
        assert_eq!(
            lifecycle(stage, &["activate", "get"]),
            json!([true, "active"])
        );
    }
    // Every stage is active, the camera is not: it sends nothing, and nothing is estimated.
    let quiet = Instant::now();
    while quiet.elapsed() < Duration::from_secs(3) {
        n.spin_once(Duration::from_millis(20));
        assert!(
            light.next().now_or_never().is_none(),
            "a light estimate before the camera was active"
        );
    }
    assert_eq!(lifecycle("sensor", &["activate"]), json!([true]));
    next_message(
        &mut [&mut n],
        &mut light,
        Duration::from_secs(120),
        "a light estimate once the graph is up",
    );
    for (stage, _) in nodes.iter().rev() {
        assert_eq!(
            lifecycle(stage, &["deactivate", "shutdown"]),
            json!([true, true])
        );
    }
    let start = Instant::now();
    for (stage, process) in &mut nodes {
        while process.running() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "{stage} still runs after shutdown"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}
