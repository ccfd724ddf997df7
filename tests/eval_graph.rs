//! `arlight eval --graph`: evaluating a running graph (sensor → fusion → depth_filter →
//! illumination, as processes or hosted by one container that hands the G-buffers over in
//! memory) gives the same per-frame light errors and poses as evaluating the same folder in one
//! process, since the pipeline pairs inputs exactly as the nodes do.
mod common;

use common::{node, spin_until, start_node as start, start_sensor, NodeProc};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const FRAMES: usize = 6;

fn results(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap()
}

#[test]
fn graph_evaluation_matches_the_one_process_evaluation() {
    matches_one_process("eval_graph_test", |ns| {
        ["fusion", "depth_filter", "illumination"]
            .map(|stage| start(ns, &["node", stage, "--ros-args"]))
            .into()
    });
}

#[test]
fn composed_graph_evaluation_matches_the_one_process_evaluation() {
    matches_one_process("eval_composed_test", |ns| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_arlight"));
        cmd.arg("container")
            .args(["fusion", "depth_filter", "illumination"].map(|s| format!("{s}=/{ns}/{s}")))
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        vec![NodeProc::spawn(&mut cmd)]
    });
}

/// Evaluates the graph that `stages` starts in namespace `name`_PID and the same frames in one
/// process, and compares them frame by frame.
fn matches_one_process(name: &str, stages: impl FnOnce(&str) -> Vec<NodeProc>) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("desk");
    let status = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args([
            "synth",
            "--scene",
            "desk",
            "--light",
            "front_left",
            "--spp",
            "1",
        ])
        .args([
            "--frames",
            &FRAMES.to_string(),
            "--noise",
            "kinect",
            "--out",
        ])
        .arg(&data)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());

    let ns = format!("{name}_{}", std::process::id());
    let _stages = stages(&ns);
    let graph_out = dir.path().join("graph");
    let mut eval = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args([
            "eval",
            "--graph",
            "--namespace",
            &ns,
            "--idle-timeout",
            "20",
        ])
        .args(["--frames", &FRAMES.to_string(), "--out"])
        .arg(&graph_out)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // The sensor holds its first frame until the depth image has three listeners (fusion,
    // depth_filter and the evaluator, which subscribes to it for this) and every stage publishes.
    let n = node("eval_graph_observer");
    let topic = |t: &str| format!("/{ns}/{t}");
    spin_until(
        &mut [],
        Duration::from_secs(60),
        "the stages' publishers",
        || {
            ["fusion/pose", "fusion/status", "illumination/light"]
                .iter()
                .all(|t| {
                    n.get_publishers_info_by_topic(&topic(t), false)
                        .is_ok_and(|p| !p.is_empty())
                })
        },
    );
    let _sensor = start_sensor(&ns, data.to_str().unwrap(), 5.0, 3);
    let started = Instant::now();
    let status = loop {
        if let Some(s) = eval.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > Duration::from_secs(240) {
            let _ = eval.kill();
            panic!("arlight eval --graph did not finish within 240 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "arlight eval --graph failed");

    let local_out = dir.path().join("local");
    let status = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .arg("eval")
        .arg(&data)
        .arg("--out")
        .arg(&local_out)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());

    let (g, l) = (results(&graph_out), results(&local_out));
    let (gf, lf) = (&g["sequences"][0]["frames"], &l["sequences"][0]["frames"]);
    assert_eq!(gf.as_array().unwrap().len(), FRAMES, "{g}");
    assert_eq!(g["sequences"][0]["name"], format!("graph_{ns}"));
    for i in 0..FRAMES {
        let (a, b) = (&gf[i], &lf[i]);
        assert!((a["stamp"].as_f64().unwrap() - b["stamp"].as_f64().unwrap()).abs() < 1e-6);
        assert_eq!(a["tracking"], b["tracking"], "frame {i}");
        let (ea, eb) = (
            a["angle_error_deg"].as_f64().expect("graph angle"),
            b["angle_error_deg"].as_f64().expect("local angle"),
        );
        assert!(
            (ea - eb).abs() < 1e-2,
            "frame {i}: graph {ea}° vs one process {eb}°"
        );
        for j in 0..3 {
            let (pa, pb) = (
                a["t_world_camera"]["translation"][j].as_f64().unwrap(),
                b["t_world_camera"]["translation"][j].as_f64().unwrap(),
            );
            assert!((pa - pb).abs() < 1e-5, "frame {i}: poses differ");
        }
    }
    let md = std::fs::read_to_string(graph_out.join("report.md")).unwrap();
    assert!(md.contains(&format!("## graph_{ns}")) && !md.contains("NaN"));
}
