//! `arlight launch` from outside, as a user runs it: the shipped launch files parse; a launched
//! graph produces light estimates and AR frames and stops cleanly on SIGINT within bounded time; a node that
//! dies is reported, the rest are stopped and the exit code names it; a respawning node comes
//! back.
mod common;

use arlight_ros::{qos, r2r};
use common::{next_message, node};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// A running launcher with its stdout lines.
struct Launcher {
    child: Child,
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl Launcher {
    fn start(args: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_arlight"))
            .arg("launch")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start arlight launch");
        let (tx, lines) = channel();
        let out = child.stdout.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// Waits for a line containing `pattern`; returns it.
    fn wait_for(&mut self, pattern: &str, limit: Duration) -> String {
        if let Some(l) = self.seen.iter().find(|l| l.contains(pattern)) {
            return l.clone();
        }
        let until = Instant::now() + limit;
        loop {
            let left = until.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(l) => {
                    self.seen.push(l.clone());
                    if l.contains(pattern) {
                        return l;
                    }
                }
                Err(_) => panic!(
                    "no `{pattern}` from the launcher within {limit:?}; it said:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    fn pid_of(&mut self, node: &str) -> i32 {
        let line = self.wait_for(
            &format!("[launch] {node} started (pid "),
            Duration::from_secs(20),
        );
        line.rsplit("pid ")
            .next()
            .unwrap()
            .trim_end_matches(')')
            .parse()
            .unwrap()
    }

    /// Waits for the launcher to exit; its exit code and how long it took.
    fn wait_exit(&mut self, limit: Duration) -> (i32, Duration) {
        let start = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                while let Ok(l) = self.lines.recv_timeout(Duration::from_millis(200)) {
                    self.seen.push(l);
                }
                return (s.code().unwrap_or(-1), start.elapsed());
            }
            assert!(
                start.elapsed() < limit,
                "launcher still running after {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Launcher {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn alive(pid: i32) -> bool {
    // Reaped children are gone; a zombie would still answer, but the launcher reaps its nodes.
    unsafe { libc::kill(pid, 0) == 0 }
}

fn sigint(pid: i32) {
    unsafe { libc::kill(pid, libc::SIGINT) };
}

#[test]
fn shipped_launch_files_show_their_arguments() {
    for f in [
        "synthetic",
        "tum",
        "openni2",
        "demo",
        "bench",
        "from_bag",
        "illumination_from_bag",
    ] {
        let path = format!("{ROOT}/launch/{f}.launch.yaml");
        let out = Command::new(env!("CARGO_BIN_EXE_arlight"))
            .args(["launch", &path, "--show-args"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{path}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("config:"), "{path}: {text}");
    }
}

#[test]
fn launched_graph_estimates_the_light_and_stops_on_sigint() {
    let ns = format!("launch_test_{}", std::process::id());
    let mut n = node("launch_observer");
    let mut light = n
        .subscribe::<r2r::arlight_msgs::msg::LightEstimate>(
            &format!("/{ns}/illumination/light"),
            qos::lossless().transient_local(),
        )
        .unwrap();
    let mut ar = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(
            &format!("/{ns}/compositor/image"),
            qos::lossless().transient_local(),
        )
        .unwrap();
    let file = format!("{ROOT}/launch/tum.launch.yaml");
    let mut launcher = Launcher::start(&[
        &file,
        &format!("path:={}", common::MITSUBA),
        "rate:=fixed",
        &format!("namespace:={ns}"),
    ]);
    let pids: Vec<i32> = [
        "fusion",
        "depth_filter",
        "illumination",
        "compositor",
        "sensor",
    ]
    .iter()
    .map(|name| launcher.pid_of(name))
    .collect();
    let m = next_message(
        &mut [&mut n],
        &mut light,
        Duration::from_secs(180),
        "a light estimate",
    );
    assert_eq!(m.header.frame_id, "world");
    assert!(m.confidence > 0.0);
    let frame = next_message(
        &mut [&mut n],
        &mut ar,
        Duration::from_secs(180),
        "an AR frame",
    );
    assert_eq!(
        (frame.width, frame.height, frame.encoding.as_str()),
        (640, 480, "rgb8")
    );
    // The prefixed log carries each node's own lines.
    launcher.wait_for("[sensor] ", Duration::from_secs(5));
    sigint(launcher.child.id() as i32);
    let (code, took) = launcher.wait_exit(Duration::from_secs(30));
    assert_eq!(code, 0, "{}", launcher.seen.join("\n"));
    assert!(took < Duration::from_secs(15), "stopping took {took:?}");
    assert!(launcher
        .seen
        .iter()
        .any(|l| l.contains("all nodes stopped")));
    for pid in pids {
        assert!(
            !alive(pid),
            "node pid {pid} still running after the launcher exited"
        );
    }
}

fn write_launch(dir: &std::path::Path, respawn: bool) -> String {
    let path = dir.join("two.launch.yaml");
    std::fs::write(
        &path,
        format!(
            "launch:\n  - arg: {{name: ns}}\n  - node: {{pkg: arlight, exec: illumination, namespace: \"$(var ns)\"}}\n  - node: {{pkg: arlight, exec: fusion, namespace: \"$(var ns)\", respawn: \"{respawn}\", respawn_delay: \"0.2\", param: [{{name: volume.resolution, value: 64}}]}}\n"
        ),
    )
    .unwrap();
    path.display().to_string()
}

#[test]
fn a_killed_node_stops_the_graph_and_the_exit_code_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_launch(dir.path(), false);
    let ns = format!("ns:=launch_kill_{}", std::process::id());
    let mut launcher = Launcher::start(&[&file, &ns]);
    let illumination = launcher.pid_of("illumination");
    let fusion = launcher.pid_of("fusion");
    launcher.wait_for("[fusion] ", Duration::from_secs(20));
    unsafe { libc::kill(fusion, libc::SIGKILL) };
    let (code, took) = launcher.wait_exit(Duration::from_secs(30));
    assert_eq!(
        code,
        101,
        "fusion is node #1 of the file: {}",
        launcher.seen.join("\n")
    );
    assert!(took < Duration::from_secs(15), "{took:?}");
    assert!(launcher.seen.iter().any(|l| l.contains("fusion FAILED")));
    assert!(!alive(illumination), "the other node was stopped");
}

#[test]
fn a_respawning_node_comes_back() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_launch(dir.path(), true);
    let ns = format!("ns:=launch_respawn_{}", std::process::id());
    let mut launcher = Launcher::start(&[&file, &ns]);
    let first = launcher.pid_of("fusion");
    launcher.wait_for("[fusion] ", Duration::from_secs(20));
    unsafe { libc::kill(first, libc::SIGKILL) };
    launcher.wait_for("respawning fusion", Duration::from_secs(10));
    // The second start line carries a new pid.
    let until = Instant::now() + Duration::from_secs(10);
    let second = loop {
        let starts: Vec<i32> = launcher
            .seen
            .iter()
            .filter(|l| l.contains("[launch] fusion started (pid "))
            .map(|l| {
                l.rsplit("pid ")
                    .next()
                    .unwrap()
                    .trim_end_matches(')')
                    .parse()
                    .unwrap()
            })
            .collect();
        if starts.len() >= 2 {
            break starts[1];
        }
        assert!(
            Instant::now() < until,
            "no second start: {}",
            launcher.seen.join("\n")
        );
        if let Ok(l) = launcher.lines.recv_timeout(Duration::from_millis(100)) {
            launcher.seen.push(l);
        }
    };
    assert_ne!(second, first);
    assert!(alive(second));
    sigint(launcher.child.id() as i32);
    let (code, _) = launcher.wait_exit(Duration::from_secs(30));
    assert_eq!(code, 0, "{}", launcher.seen.join("\n"));
}
