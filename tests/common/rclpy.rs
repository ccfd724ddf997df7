//! Checking the graph from rclpy, the official Python client (nothing we wrote): a script of
//! tests/python prints one JSON object per line as messages arrive (`rclpy_echo.py`), and the
//! test collects them here by a key field until what it waits for holds.
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The ROS prefix's Python, which has rclpy and our message packages.
pub fn python() -> String {
    std::env::var("ARLIGHT_PREFIX")
        .map(|p| format!("{p}/bin/python"))
        .expect("ARLIGHT_PREFIX (run through `make test`)")
}

/// A running rclpy echo, killed when the test ends however it ends.
pub struct Echo {
    child: Child,
    /// Its JSON lines, in arrival order.
    pub lines: mpsc::Receiver<Value>,
}

impl Drop for Echo {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts tests/python/`script` with `args`, reading its stdout as JSON lines.
pub fn echo(script: &str, args: &[String]) -> Echo {
    let path = format!("{}/../../tests/python/{script}", env!("CARGO_MANIFEST_DIR"));
    let mut child = Command::new(python())
        .arg(&path)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("start {path}: {e}"));
    let stdout = child.stdout.take().unwrap();
    let (tx, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let v: Value = serde_json::from_str(&line)
                .unwrap_or_else(|e| panic!("one JSON object per line from rclpy: {e}: {line}"));
            if tx.send(v).is_err() {
                break;
            }
        }
    });
    Echo { child, lines }
}

/// Every line received, grouped by the value of its key field, in arrival order.
pub type Seen = BTreeMap<String, Vec<Value>>;

/// Takes lines from `echo` into `seen` (grouped by their string field `key`) until `done`
/// holds; panics with `what` and everything seen after `limit`.
pub fn receive(
    echo: &Echo,
    key: &str,
    seen: &mut Seen,
    limit: Duration,
    what: &str,
    done: &dyn Fn(&Seen) -> bool,
) {
    let start = Instant::now();
    while !done(seen) {
        let left = limit.checked_sub(start.elapsed()).unwrap_or_else(|| {
            panic!("timed out after {limit:?} waiting for {what}; seen: {seen:#?}")
        });
        match echo
            .lines
            .recv_timeout(left.min(Duration::from_millis(200)))
        {
            Ok(v) => {
                let k = v[key]
                    .as_str()
                    .unwrap_or_else(|| panic!("no string `{key}` in {v}"))
                    .to_owned();
                seen.entry(k).or_default().push(v);
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => panic!("the rclpy echo ended early"),
        }
    }
}

/// Runs tests/python/`script` with `args` to its end and parses the one JSON object it prints
/// (the parameter clients).
pub fn json(script: &str, args: &[&str]) -> Value {
    json_with_env(script, args, &[])
}

/// The longest a one-shot script may run: each has its own, shorter deadline, but an rclpy
/// client whose server vanished mid-request can spin past it, and a hung script must fail the
/// test with its output rather than hang it.
const SCRIPT_LIMIT: Duration = Duration::from_secs(180);

/// [`json`] with `env` set for the script.
pub fn json_with_env(script: &str, args: &[&str], env: &[(&str, String)]) -> Value {
    let path = format!("{}/../../tests/python/{script}", env!("CARGO_MANIFEST_DIR"));
    let mut child = Command::new(python())
        .arg(path)
        .args(args)
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run python");
    // Read both pipes while the script runs, so a full pipe cannot stall it.
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_string(&mut text);
            }
            text
        })
    };
    let stdout = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let stderr = drain(child.stderr.take().map(|p| Box::new(p) as _));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for python") {
            break Some(status);
        }
        if start.elapsed() > SCRIPT_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (text, errors) = (stdout.join().unwrap(), stderr.join().unwrap());
    assert!(
        status.is_some_and(|s| s.success()),
        "{script} {args:?}: {} {text} {errors}",
        match status {
            None => format!("still running after {} s, killed;", SCRIPT_LIMIT.as_secs()),
            Some(s) => format!("{s};"),
        }
    );
    serde_json::from_str(text.trim()).unwrap()
}
