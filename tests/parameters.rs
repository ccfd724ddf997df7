//! Every config key of a stage is a ROS parameter of its node, with the paper's value as default
//! and command-line overrides applied, served through the standard parameter services — checked
//! with rclpy's GetParameters/ListParameters clients (what `ros2 param get/list` use).
mod common;

use common::start_node;
use std::process::Command;

#[test]
fn depth_filter_parameters_are_served_with_paper_defaults_and_overrides() {
    let ns = format!("param_test_{}", std::process::id());
    let _filter = start_node(
        &ns,
        &[
            "node",
            "depth_filter",
            "--ros-args",
            "-p",
            "merge.lambda_d:=0.03",
        ],
    );
    let node = format!("/{ns}/depth_filter");
    let got = rclpy(
        "get_parameters.py",
        &node,
        &[
            "40",
            "merge.lambda_d",
            "merge.k",
            "merge.lambda_i",
            "denoise.k",
            "cleanup.k",
        ],
    );
    let v = &got["values"];
    assert!(
        (v["merge.lambda_d"].as_f64().unwrap() - 0.03).abs() < 1e-9,
        "override applied: {v}"
    );
    // The paper's values (Section 4): k = 20, λI = 7 for D′; k = 8 for D″; k = 2 for D‴.
    assert_eq!(v["merge.k"], 20);
    assert_eq!(v["merge.lambda_i"].as_f64(), Some(7.0));
    assert_eq!(v["denoise.k"], 8);
    assert_eq!(v["cleanup.k"], 2);
    let names: Vec<&str> = got["names"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    for key in [
        "merge.lambda_d",
        "denoise.subsample",
        "cleanup.enabled",
        "min_weight",
        "backend",
    ] {
        assert!(names.contains(&key), "{key} missing from {names:?}");
    }
}

/// `ros2 param set` at run time: a valid value is applied (and served), an impossible one
/// (`merge.k = 0`, a window of no pixels) or one of the wrong type is refused and the value in
/// force is served again.
#[test]
fn run_time_changes_are_applied_or_refused_and_restored() {
    let ns = format!("param_live_{}", std::process::id());
    let _filter = start_node(&ns, &["node", "depth_filter", "--ros-args"]);
    let node = format!("/{ns}/depth_filter");
    let got = rclpy(
        "set_parameters.py",
        &node,
        &[
            "60",
            "merge.lambda_d=0.04",
            "merge.k=0",
            "denoise.k=\"eight\"",
        ],
    );
    let v = &got["values"];
    assert!(
        (v["merge.lambda_d"].as_f64().unwrap() - 0.04).abs() < 1e-9,
        "valid change applied: {v}"
    );
    assert_eq!(
        v["merge.k"], 20,
        "impossible value refused, paper value restored: {v}"
    );
    assert_eq!(v["denoise.k"], 8, "wrong type refused: {v}");
}

/// Runs `tests/python/SCRIPT NODE ARGS…` with the prefix's Python (rclpy) and parses the JSON it
/// prints.
fn rclpy(script: &str, node: &str, args: &[&str]) -> serde_json::Value {
    let script = format!("{}/../../tests/python/{script}", env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(common::rclpy::python())
        .arg(script)
        .arg(node)
        .args(args)
        .output()
        .expect("run python");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(text.trim()).unwrap()
}
