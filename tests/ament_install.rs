//! `arlight ament-install`: the ament package that `ros2 run` and `ros2 launch` (launch_ros) use
//! where a full ROS 2 is installed. launch_ros is not on PyPI, so the test resolves the
//! executable with ament_index_python exactly as launch_ros does, starts it with the arguments
//! launch_ros gives a node (`--ros-args -r __node:= -r __ns:= -p`), and asks the running node
//! for its parameters over the standard services with rclpy.
mod common;

use std::process::{Child, Command, Stdio};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

struct Kill(Child);
impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn ros2_run_and_launch_find_the_installed_executables() {
    let prefix = tempfile::tempdir().unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["ament-install", "--prefix"])
        .arg(prefix.path())
        .env("ARLIGHT_ROOT", ROOT)
        .status()
        .unwrap();
    assert!(status.success());
    let ament_path = format!(
        "{}:{}",
        prefix.path().display(),
        std::env::var("AMENT_PREFIX_PATH").unwrap_or_default()
    );
    let env = [("AMENT_PREFIX_PATH", ament_path)];
    for exec in [
        "sensor",
        "fusion",
        "depth_filter",
        "illumination",
        "compositor",
        "container",
        "record",
        "replay",
    ] {
        let found = common::rclpy::json_with_env("ament_resolve.py", &["arlight", exec], &env);
        assert!(found.get("error").is_none(), "{found}");
    }
    let found =
        common::rclpy::json_with_env("ament_resolve.py", &["arlight", "illumination"], &env);
    let share = std::path::PathBuf::from(found["share"].as_str().unwrap());
    // The launch files find their parameter files beside them, as in the checkout.
    for (launch, config) in [("tum", "tum"), ("demo", "demo"), ("synthetic", "synthetic")] {
        assert!(share.join(format!("launch/{launch}.launch.yaml")).is_file());
        assert!(share.join(format!("config/{config}.yaml")).is_file());
    }
    // Started as launch_ros starts a node: the resolved file, the file's args, then --ros-args.
    let ns = format!("/ament_{}", std::process::id());
    let _node = Kill(
        Command::new(found["executable"].as_str().unwrap())
            .args(["--config", &format!("{}/config/tum.yaml", share.display())])
            .args(["--ros-args", "-r", "__node:=my_illumination", "-r"])
            .arg(format!("__ns:={ns}"))
            .args(["-p", "readout:=band1"])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let got = common::rclpy::json(
        "get_parameters.py",
        &[
            &format!("{ns}/my_illumination"),
            "60",
            "readout",
            "transfer.n_directions",
        ],
    );
    assert_eq!(got["values"]["readout"], "band1", "{got}");
    assert_eq!(got["values"]["transfer.n_directions"], 64, "{got}");
}
