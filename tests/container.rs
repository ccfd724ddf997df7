//! `arlight container`: stage nodes hosted by one process are still ROS nodes of their own —
//! each with the name and namespace it was given, its own parameters (a value given to one is
//! not seen by another) and its own remaps — checked from rclpy's parameter clients and the
//! graph's topic list.
mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn hosted_nodes_keep_their_own_names_parameters_and_remaps() {
    let ns = format!("container_{}", std::process::id());
    let filter = format!("/{ns}/filt");
    let _container = common::NodeProc::spawn(
        Command::new(env!("CARGO_BIN_EXE_arlight"))
            .args(["container", "--param"])
            .arg(format!("{filter}:merge.lambda_d:=0.03"))
            .arg(format!("depth_filter={filter}"))
            .arg(format!("illumination=/{ns}/illumination"))
            .args(["--ros-args", "-r"])
            .arg(format!("filt:filter/gbuffer:=/{ns}/gr_renamed"))
            .stdout(Stdio::null())
            .stderr(Stdio::inherit()),
    );
    let got = common::rclpy::json(
        "get_parameters.py",
        &[&filter, "40", "merge.lambda_d", "merge.k"],
    );
    assert!(
        (got["values"]["merge.lambda_d"].as_f64().unwrap() - 0.03).abs() < 1e-9,
        "{got}"
    );
    // The paper's k = 20 for D′ where nothing overrides it.
    assert_eq!(got["values"]["merge.k"], 20, "{got}");
    let light = common::rclpy::json(
        "get_parameters.py",
        &[&format!("/{ns}/illumination"), "40", "mode"],
    );
    let names = light["names"].as_array().unwrap();
    assert!(names.iter().any(|n| n == "mode"), "{light}");
    assert!(
        !names.iter().any(|n| n == "merge.lambda_d"),
        "the filter's parameter reached the illumination node: {light}"
    );
    // The remap given to `filt` applies to it alone.
    let deadline = Instant::now() + Duration::from_secs(30);
    let topics = loop {
        let out = Command::new(env!("CARGO_BIN_EXE_arlight"))
            .args(["topic", "list", "--wait", "2"])
            .output()
            .expect("run arlight topic list");
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        if text.contains(&format!("/{ns}/gr_renamed")) || Instant::now() > deadline {
            break text;
        }
    };
    assert!(topics.contains(&format!("/{ns}/gr_renamed ")), "{topics}");
    // The illumination node's subscription to Gr keeps its name: the remap was the filter's.
    assert!(
        topics.contains(&format!("/{ns}/filter/gbuffer ")),
        "{topics}"
    );
}

/// The G-buffers that hosted nodes hand each other in memory still reach a subscriber outside
/// the process over DDS, whole: Gv from fusion and Gr from the depth filter, with the frame's
/// stamp, the camera frame and every pixel's depth.
#[test]
fn hosted_g_buffers_reach_subscribers_outside_the_process() {
    let ns = format!("container_dds_{}", std::process::id());
    let _container = common::NodeProc::spawn(
        Command::new(env!("CARGO_BIN_EXE_arlight"))
            .args(["container", "--param"])
            .arg(format!("/{ns}/fusion:volume.resolution:=128"))
            .arg(format!("fusion=/{ns}/fusion"))
            .arg(format!("depth_filter=/{ns}/depth_filter"))
            .stdout(Stdio::null())
            .stderr(Stdio::inherit()),
    );
    let mut n = common::node("container_observer");
    let [mut gv, mut gr] = common::g_buffer_streams(&mut n, &ns);
    let _sensor = common::start_sensor(&ns, common::MITSUBA, 5.0, 2);
    let limit = Duration::from_secs(120);
    let gv = common::next_message(&mut [&mut n], &mut gv, limit, "Gv over DDS");
    let gr = common::next_message(&mut [&mut n], &mut gr, limit, "Gr over DDS");
    for (what, m) in [("Gv", &gv), ("Gr", &gr)] {
        assert!(m.header.stamp.sec > 0, "{what}: {:?}", m.header.stamp);
        assert!(!m.header.frame_id.is_empty(), "{what}: no camera frame");
        let pixels = (m.projection.width * m.projection.height) as usize;
        assert_eq!(m.depth.len(), pixels, "{what}: one depth per pixel");
        let seen = m
            .depth
            .iter()
            .filter(|d| d.is_finite() && **d > 0.0)
            .count();
        // The desk fills most of the view; the first Gv sees what one frame integrated.
        assert!(
            seen > pixels / 4,
            "{what}: {seen} of {pixels} pixels have depth"
        );
    }
}
