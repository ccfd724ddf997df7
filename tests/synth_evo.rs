//! The synthetic renderer's TUM files read by an outside tool: `evo` (the TUM benchmark's
//! reference tooling, installed into .ros/venv by tools/setup.sh) parses the written
//! `groundtruth.txt` to the same stamps and poses as arlight's own TUM reader, and agrees that
//! the trajectory is ATE 0 against itself.
use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

const READ: &str = r#"
import json, sys
from evo.tools import file_interface
t = file_interface.read_tum_trajectory_file(sys.argv[1])
print(json.dumps({"stamps": t.timestamps.tolist(), "xyz": t.positions_xyz.tolist(),
                  "wxyz": t.orientations_quat_wxyz.tolist()}))
"#;

#[test]
fn evo_reads_the_written_trajectory_to_the_same_poses() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("desk");
    let status = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args([
            "synth", "--scene", "desk", "--frames", "4", "--spp", "1", "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let gt = out.join("groundtruth.txt");
    let ours = arlight_core::pose::read_tum_trajectory(&gt).unwrap();
    let python = root().join(".ros/venv/bin/python");
    let run = Command::new(&python)
        .args(["-c", READ])
        .arg(&gt)
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}; run tools/setup.sh", python.display()));
    assert!(
        run.status.success(),
        "evo: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let evo: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&run.stdout).lines().last().unwrap()).unwrap();
    assert_eq!(evo["stamps"].as_array().unwrap().len(), 4);
    assert_eq!(ours.len(), 4);
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    for (i, p) in ours.iter().enumerate() {
        assert!(
            (num(&evo["stamps"][i]) - p.stamp.secs_f64()).abs() < 1e-9,
            "stamp {i}"
        );
        let t = p.t_world_camera.translation;
        for (k, c) in [t.x, t.y, t.z].into_iter().enumerate() {
            assert!(
                (num(&evo["xyz"][i][k]) - c).abs() < 1e-9,
                "frame {i} position {k}"
            );
        }
        let q = p.t_world_camera.rotation;
        // Both normalise; a quaternion and its negation are the same rotation.
        let dot = num(&evo["wxyz"][i][0]) * q.w
            + num(&evo["wxyz"][i][1]) * q.x
            + num(&evo["wxyz"][i][2]) * q.y
            + num(&evo["wxyz"][i][3]) * q.z;
        assert!(
            (dot.abs() - 1.0).abs() < 1e-9,
            "frame {i} rotation: dot {dot}"
        );
    }
    // And ATE of the file against itself through our command is exactly zero.
    let ate = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["eval", "--tum-ate"])
        .arg(&gt)
        .arg(&gt)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&ate.stdout);
    assert!(ate.status.success(), "{text}");
    let rmse: f64 = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("rmse"))
        .map(|v| v.trim().parse().unwrap())
        .unwrap_or_else(|| panic!("no ATE rmse in {text}"));
    assert_eq!(rmse, 0.0, "{text}");
    assert!(
        text.starts_with("4 of 4 estimated poses associated"),
        "{text}"
    );
}
