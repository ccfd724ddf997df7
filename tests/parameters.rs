//! Every config key of a stage is a ROS parameter of its node, with the paper's value as default
//! and command-line overrides applied, served through the standard parameter services — checked
//! with rclpy's GetParameters/ListParameters clients (what `ros2 param get/list` use).
mod common;

use common::start_node;
use serde_json::json;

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

/// `ros2 param set` at run time: a valid value is applied (and served, and announced on
/// `/parameter_events`), an impossible one (`merge.k = 0`, a window of no pixels) or one of the
/// wrong type is refused (no event) and the value in force is served again.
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
    assert_eq!(
        got["events"],
        json!([{"merge.lambda_d": 0.04}]),
        "one event, for the accepted change: {got}"
    );
}

/// `ros2 param describe` and `ros2 param set` on a running depth filter: each descriptor carries
/// the parameter's row of docs/parameters.md (its meaning, its range as ROS's inclusive range),
/// and a value outside the range, or one the stage's `validate` refuses, comes back
/// `successful: false` with a reason naming the parameter, the node running on with the value
/// in force; an in-range value is applied; an atomic request with one bad value applies none.
#[test]
fn descriptors_carry_the_docs_rows_and_bad_values_are_refused_with_the_reason() {
    let ns = format!("param_describe_{}", std::process::id());
    let mut filter = start_node(&ns, &["node", "depth_filter", "--ros-args"]);
    let node = format!("/{ns}/depth_filter");
    let got = rclpy(
        "param_services.py",
        &node,
        &[
            "60",
            "merge.k,merge.lambda_d,min_weight,backend,use_sim_time",
            "merge.k=500",
            "denoise.subsample=20",
            "merge.lambda_d=0.04",
            "atomic:merge.k=10;merge.lambda_i=-1.0",
        ],
    );
    let docs = arlight_ros::params::docs::section("depth_filter").unwrap();
    let row = |key: &str| {
        docs.iter()
            .find(|r| r.key == key)
            .unwrap()
            .description
            .clone()
    };
    let d = &got["descriptors"];
    assert_eq!(d["merge.k"]["description"], row("merge.k"), "{d}");
    assert!(row("merge.k").contains("window"), "{d}");
    assert_eq!(d["merge.k"]["type"], 2, "integer: {d}");
    assert_eq!(d["merge.k"]["integer_range"], json!([[1, 128, 1]]), "{d}");
    assert_eq!(d["merge.k"]["read_only"], false, "{d}");
    // (0, ∞): ROS ranges are inclusive, so the excluded 0 becomes the next double above it.
    let lambda = &d["merge.lambda_d"];
    assert_eq!(lambda["description"], row("merge.lambda_d"), "{d}");
    let from = lambda["floating_point_range"][0][0].as_f64().unwrap();
    assert!(from > 0.0 && from < 1e-300, "{d}");
    assert_eq!(lambda["floating_point_range"][0][1], "inf", "{d}");
    assert_eq!(lambda["additional_constraints"], "in (0, ∞)", "{d}");
    assert_eq!(
        d["min_weight"]["floating_point_range"],
        json!([[0.0, "inf", 0.0]]),
        "{d}"
    );
    assert_eq!(d["min_weight"]["additional_constraints"], "", "{d}");
    assert_eq!(d["backend"]["type"], 4, "string: {d}");
    assert_eq!(d["backend"]["integer_range"], json!([]), "{d}");
    assert_eq!(d["use_sim_time"]["read_only"], true, "{d}");

    let sets = &got["sets"];
    let result = |i: usize| sets[i]["results"][0].clone();
    assert_eq!(result(0)["successful"], false, "out of range: {sets}");
    let reason = result(0)["reason"].as_str().unwrap().to_owned();
    assert!(
        reason.contains("merge.k") && reason.contains("[1, 128]"),
        "{reason}"
    );
    assert_eq!(result(1)["successful"], false, "validate refuses: {sets}");
    let reason = result(1)["reason"].as_str().unwrap().to_owned();
    assert!(
        reason.contains("denoise.subsample") && reason.contains("width"),
        "{reason}"
    );
    assert_eq!(result(2)["successful"], true, "in range: {sets}");
    assert_eq!(result(3)["successful"], false, "atomic: {sets}");
    let reason = result(3)["reason"].as_str().unwrap().to_owned();
    assert!(reason.contains("merge.lambda_i"), "{reason}");

    let v = &got["values"];
    assert_eq!(v["merge.k"], 20, "neither refused k applied: {v}");
    assert_eq!(
        v["merge.lambda_d"], 0.04,
        "the in-range value is in force: {v}"
    );
    assert!(filter.running(), "the node serves on after refusing");
}

/// A value the stage config accepts but the stage cannot be built with (an OBJ mesh that does
/// not exist) is refused with the stage's error, and the objects in force stay served.
#[test]
fn a_change_the_stage_cannot_be_built_with_is_refused() {
    let ns = format!("param_build_{}", std::process::id());
    let mut compositor = start_node(&ns, &["node", "compositor", "--ros-args"]);
    let missing = "/nonexistent/arlight_test_mesh.obj";
    let objects = format!(r#"objects=["{{name: m, shape: {{type: mesh, path: {missing}}}}}"]"#);
    let got = rclpy(
        "param_services.py",
        &format!("/{ns}/compositor"),
        &["60", "objects", &objects],
    );
    let r = &got["sets"][0]["results"][0];
    assert_eq!(r["successful"], false, "{r}");
    let reason = r["reason"].as_str().unwrap();
    assert!(reason.contains(missing), "{reason}");
    let served = got["values"]["objects"].as_array().unwrap();
    assert_eq!(served.len(), 1, "{served:?}");
    assert!(served[0].as_str().unwrap().contains("sphere"), "{served:?}");
    assert!(compositor.running(), "the node serves on after refusing");
}

/// The sensor builds its source from its parameters at start: they are read-only, and a set
/// request is refused saying a restart is needed.
#[test]
fn sensor_parameters_are_read_only() {
    let ns = format!("param_sensor_{}", std::process::id());
    // Holding the first frame for subscribers that never come: the node only serves.
    let args = common::sensor_args(common::MITSUBA, 3.0, 100, &[]);
    let _sensor = start_node(&ns, &args.iter().map(String::as_str).collect::<Vec<_>>());
    let got = rclpy(
        "param_services.py",
        &format!("/{ns}/sensor"),
        &["60", "speed,rate", "speed=2.0"],
    );
    let d = &got["descriptors"];
    assert_eq!(d["speed"]["read_only"], true, "{d}");
    assert_eq!(d["rate"]["read_only"], true, "{d}");
    let r = &got["sets"][0]["results"][0];
    assert_eq!(r["successful"], false, "{r}");
    let reason = r["reason"].as_str().unwrap();
    assert!(
        reason.contains("speed") && reason.contains("read-only"),
        "{reason}"
    );
    assert_eq!(got["values"]["speed"], 1.0, "{got}");
}

/// Runs `tests/python/SCRIPT NODE ARGS…` and parses the JSON it prints.
fn rclpy(script: &str, node: &str, args: &[&str]) -> serde_json::Value {
    let mut all = vec![node];
    all.extend_from_slice(args);
    common::rclpy::json(script, &all)
}
