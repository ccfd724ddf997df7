//! The `arlight` program as a user meets it: its help lists the subcommands that exist, and bad
//! parameter files are refused with messages that name the file and the key.
use std::process::Command;

fn arlight(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(args)
        .output()
        .expect("run arlight");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Subcommand names from clap's help text ("Commands:" section).
/// `arlight bench ARGS --out TMP` in DDS domain `domain`: its stdout and bench.json; a failed
/// run fails the test with its output.
fn bench(args: &[&str], domain: &str) -> (String, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .env(
            "ARLIGHT_ROOT",
            concat!(env!("CARGO_MANIFEST_DIR"), "/../.."),
        )
        .env("ROS_DOMAIN_ID", domain)
        .arg("bench")
        .args(args)
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("run arlight");
    let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("bench.json")).unwrap())
            .unwrap();
    (stdout, json)
}

fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|c| c != "help")
        .collect()
}

#[test]
fn help_lists_the_subcommands_and_each_has_help() {
    let (ok, out, _) = arlight(&["--help"]);
    assert!(ok);
    let cmds = subcommands(&out);
    for expected in ["config", "topic"] {
        assert!(
            cmds.iter().any(|c| c == expected),
            "`{expected}` missing from {cmds:?}"
        );
    }
    for c in &cmds {
        let (ok, out, err) = arlight(&[c, "--help"]);
        assert!(ok, "`arlight {c} --help` failed: {err}");
        assert!(out.contains("Usage: arlight"), "{out}");
    }
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn config_check_names_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let bad_yaml = write(dir.path(), "broken.yaml", "sensor: [1, 2\n");
    let (ok, _, err) = arlight(&["config", "check", &bad_yaml]);
    assert!(!ok);
    assert!(
        err.contains("broken.yaml") && err.contains("not valid YAML"),
        "{err}"
    );

    let unknown = write(dir.path(), "unknown.yaml", "sensr:\n  source: tum\n");
    let (ok, _, err) = arlight(&["config", "check", &unknown]);
    assert!(!ok);
    assert!(
        err.contains("`sensr`") && err.contains("depth_filter"),
        "{err}"
    );

    // The compositor's virtual objects are checked too, naming the key and the object.
    let radius = write(
        dir.path(),
        "radius.yaml",
        "compositor:\n  objects:\n    - {name: ball, shape: {type: sphere, radius: -0.1}, t_world_object: {translation: [0, 0, 0.5]}}\n",
    );
    let (ok, _, err) = arlight(&["config", "check", &radius]);
    assert!(!ok);
    assert!(
        err.contains("radius.yaml") && err.contains("compositor.objects") && err.contains("ball"),
        "{err}"
    );
    let mesh = write(
        dir.path(),
        "mesh.yaml",
        "compositor:\n  objects:\n    - {name: bunny, shape: {type: mesh, path: /nonexistent/bunny.obj}, t_world_object: {translation: [0, 0, 0.5]}}\n",
    );
    let (ok, out, _) = arlight(&["config", "check", &mesh]);
    assert!(
        ok && out.contains("bunny.obj"),
        "a path is loaded when the node starts: {out}"
    );

    let (ok, _, err) = arlight(&["config", "check", "/nonexistent/x.yaml"]);
    assert!(!ok);
    assert!(err.contains("/nonexistent/x.yaml"), "{err}");
}

#[test]
fn shipped_config_files_are_valid() {
    let config_dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config");
    let mut checked = 0;
    for entry in std::fs::read_dir(config_dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "yaml") {
            let (ok, out, err) = arlight(&["config", "check", &path.display().to_string()]);
            assert!(ok, "{}: {err}", path.display());
            assert!(out.contains(": ok"));
            checked += 1;
        }
    }
    assert!(checked >= 1, "no config/*.yaml found");
}

/// A reader that has gone before the first line (`arlight config check F | head -0`, or `head -1`
/// once the output outgrows the pipe's buffer): arlight ends normally, without a panic message.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/demo.yaml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["config", "check", demo])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run arlight");
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}

/// `arlight bench` on a tiny run (2 frames, one timed, a 64³ volume): bench.json carries the keys
/// a script reads, every row of the paper's Table 1 has its statistics, the rows partition the
/// frame (their means sum to the mean Update), and `--report` keeps one section per mode.
#[test]
fn bench_writes_table_1_whose_rows_sum_to_the_update() {
    let dir = tempfile::tempdir().unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/demo.yaml");
    let (out, docs) = (dir.path().join("out"), dir.path().join("docs"));
    let bench = |mode: &str| {
        let run = Command::new(env!("CARGO_BIN_EXE_arlight"))
            // The sequence cache goes under ARLIGHT_ROOT.
            .env("ARLIGHT_ROOT", dir.path())
            .args(["bench", "--mode", mode, "--frames", "2", "--spp", "1"])
            .args(["--set", "fusion.volume.resolution=64", "--config", config])
            .arg("--out")
            .arg(&out)
            .arg("--report")
            .arg(&docs)
            .output()
            .expect("run arlight");
        let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
        assert!(
            run.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&run.stderr)
        );
        stdout
    };
    let stdout = bench("full");
    for row in [
        "Update (total)",
        "Reconstruct",
        "Surface",
        "RadTransfer",
        "FPS",
        "FPS, frames overlapped",
    ] {
        assert!(stdout.contains(&format!("| {row} |")), "{stdout}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    assert!(json["fps"].as_f64().unwrap() > 0.0, "{json}");
    assert!(json["fps_overlapped"].as_f64().unwrap() > 0.0, "{json}");
    assert!(json["overlap_gain"].as_f64().unwrap() > 0.0, "{json}");
    assert!(json["peak_rss_mb"].as_f64().unwrap() > 0.0, "{json}");
    assert_eq!(json["frames"], 1);
    let mean = |row: &str| {
        let stats = &json["rows"][row];
        for key in ["median_ms", "p90_ms", "cpu_mean_ms"] {
            assert!(stats[key].as_f64().is_some(), "{row}.{key}: {json}");
        }
        stats["mean_ms"].as_f64().unwrap()
    };
    let parts = [
        "Input",
        "Reconstruct",
        "Surface",
        "DynGeo",
        "RadTransfer",
        "LightEst",
        "Rendering",
        "Other",
    ];
    let sum: f64 = parts.iter().map(|r| mean(r)).sum();
    let update = mean("Update");
    assert!((sum - update).abs() <= 1e-6 * update.max(1.0), "{json}");
    for stage in ["Reconstruct", "Surface", "DynGeo", "LightEst", "Rendering"] {
        assert!(mean(stage) > 0.0, "{stage} has no span time: {json}");
    }

    bench("fast");
    bench("full");
    let report = std::fs::read_to_string(docs.join("results.md")).unwrap();
    for mode in ["full", "fast"] {
        let marker = format!("<!-- arlight bench --mode {mode} -->");
        assert_eq!(report.matches(&marker).count(), 1, "{report}");
    }
    assert!(
        report.contains("` at commit ") && report.contains("`arlight bench "),
        "{report}"
    );
}

/// `arlight bench --graph` on a tiny run (4 frames, one warm-up, a 64³ volume): the same frames
/// go through the five launched nodes, and bench.json says what a subscriber at the end saw —
/// throughput beside the one-process FPS of the same run, the camera → AR frame latency, and
/// every process's CPU time and memory, with every node its own process and with the stages
/// composed in one container.
#[test]
fn bench_graph_measures_the_launched_nodes() {
    // Its own DDS domain: the graph's topics are not namespaced.
    let domain = (48 + std::process::id() % 40 + 1).to_string();
    let (stdout, json) = bench(
        &[
            "--graph",
            "--mode",
            "fast",
            "--frames",
            "4",
            "--spp",
            "1",
            "--set",
            "fusion.volume.resolution=64",
        ],
        &domain,
    );
    assert!(stdout.contains("| graph / one-process |"), "{stdout}");
    assert!(
        stdout.contains("| graph / one-process overlapped |"),
        "{stdout}"
    );
    for (layout, processes) in [
        (
            "processes",
            &[
                "sensor",
                "fusion",
                "depth_filter",
                "illumination",
                "compositor",
            ][..],
        ),
        ("composed", &["sensor", "stages"][..]),
    ] {
        let graph = &json["graph"][layout];
        assert_eq!(graph["frames"], 3, "{layout}: {json}");
        assert!(graph["fps"].as_f64().unwrap() > 0.0, "{layout}: {json}");
        assert!(
            graph["one_process_fps"].as_f64() == json["fps"].as_f64(),
            "{json}"
        );
        assert!(
            graph["one_process_fps_overlapped"].as_f64() == json["fps_overlapped"].as_f64(),
            "{json}"
        );
        let latency = graph["latency_ms_median"].as_f64().unwrap();
        assert!(
            latency > 0.0 && latency <= graph["latency_ms_p90"].as_f64().unwrap(),
            "{layout}: {json}"
        );
        assert!(json["latency_ms_median"].as_f64().unwrap() <= latency);
        let nodes = graph["nodes"].as_object().unwrap();
        assert_eq!(nodes.len(), processes.len(), "{layout}: {json}");
        let cpu = |name: &str| nodes[name]["cpu_ms_per_frame"].as_f64().unwrap();
        for name in processes {
            // CPU time comes in clock ticks (10 ms): a process that does little may show none.
            assert!(cpu(name).is_finite() && cpu(name) >= 0.0, "{name}: {json}");
            assert!(
                nodes[*name]["peak_rss_mb"].as_f64().unwrap() > 1.0,
                "{name}: {json}"
            );
        }
        // Tracking, integration and the ray cast cost more than the sensor's reading and
        // sending.
        assert!(cpu(processes[1]) > cpu("sensor"), "{layout}: {json}");
    }
}

/// `arlight bench --peer open3d`: Open3D's TSDF fusion runs on the same frames in the same run,
/// its ray cast finds the desk (not an empty cast from a wrong pose), and bench.json holds both
/// sides' times and their ratio.
#[test]
fn bench_times_open3d_beside_our_fusion() {
    let domain = (48 + std::process::id() % 40 + 2).to_string();
    let (stdout, json) = bench(
        &[
            "--mode", "fast", "--frames", "3", "--spp", "1", "--peer", "open3d",
        ],
        &domain,
    );
    assert!(stdout.contains("| arlight / Open3D |"), "{stdout}");
    let peer = &json["peer"];
    for key in [
        "integrate_ms_mean",
        "ray_cast_ms_mean",
        "ours_integrate_ms_mean",
        "ratio",
    ] {
        let v = peer[key].as_f64().unwrap_or(f64::NAN);
        assert!(v.is_finite() && v > 0.0, "{key}: {json}");
    }
    assert!(
        peer["hit_share_last_frame"].as_f64().unwrap() > 0.5,
        "Open3D's cast misses the desk: {json}"
    );
}
