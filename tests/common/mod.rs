//! Helpers shared by the ROS graph tests: discovery waits with deadlines instead of sleeps, and
//! topic names unique per test so tests running in parallel never see each other's messages.
#![allow(dead_code)] // each test binary uses a different subset

pub mod rclpy;

use arlight_ros::r2r;
use futures::{FutureExt, Stream, StreamExt};
use std::pin::Pin;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A topic name no other test (or test run) uses.
pub fn unique_topic(base: &str) -> String {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "arlight_test/{base}_{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// A node of its own for one test.
pub fn node(name: &str) -> r2r::Node {
    let ctx = r2r::Context::create().expect("ROS context (run the tests through `make test`)");
    r2r::Node::create(ctx, &format!("{name}_{}", std::process::id()), "").expect("node")
}

/// Spins `nodes` until `done()` holds; panics with `what` after `limit`. With no nodes to spin
/// (publisher-only nodes have nothing to wait on; DDS discovery runs on its own threads) it
/// polls every 10 ms.
pub fn spin_until(
    nodes: &mut [&mut r2r::Node],
    limit: Duration,
    what: &str,
    mut done: impl FnMut() -> bool,
) {
    let start = Instant::now();
    while !done() {
        assert!(
            start.elapsed() < limit,
            "timed out after {limit:?} waiting for {what}"
        );
        if nodes.is_empty() {
            std::thread::sleep(Duration::from_millis(10));
        }
        for n in nodes.iter_mut() {
            n.spin_once(Duration::from_millis(10));
        }
    }
}

/// The next item of a subscription stream, spinning `nodes` meanwhile.
pub fn next_message<T, S: Stream<Item = T> + Unpin>(
    nodes: &mut [&mut r2r::Node],
    stream: &mut S,
    limit: Duration,
    what: &str,
) -> T {
    let mut got = None;
    spin_until(nodes, limit, what, || {
        if got.is_none() {
            got = stream.next().now_or_never().flatten();
        }
        got.is_some()
    });
    got.expect("spin_until returned")
}

/// A node process of the test graph in namespace `ns`, killed when the test ends however it ends.
pub struct NodeProc(Child);

impl Drop for NodeProc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl NodeProc {
    /// Starts `cmd`, killed when the test ends however it ends.
    pub fn spawn(cmd: &mut Command) -> Self {
        NodeProc(cmd.spawn().expect("start arlight"))
    }

    pub fn pid(&self) -> u32 {
        self.0.id()
    }

    /// True while the process has not exited.
    pub fn running(&mut self) -> bool {
        matches!(self.0.try_wait(), Ok(None))
    }
}

/// The sockets of process `pid` bound to an address other than loopback, as `proto addr:port`:
/// what another host could send to. From /proc: the process's socket inodes (its fds) looked
/// up in its network namespace's udp/tcp tables, whose addresses are hex in host byte order.
pub fn exposed_sockets(pid: u32) -> Vec<String> {
    let inodes: std::collections::HashSet<String> = std::fs::read_dir(format!("/proc/{pid}/fd"))
        .map(|d| {
            d.filter_map(|e| std::fs::read_link(e.ok()?.path()).ok())
                .filter_map(|l| {
                    let l = l.to_string_lossy().into_owned();
                    Some(l.strip_prefix("socket:[")?.strip_suffix(']')?.to_owned())
                })
                .collect()
        })
        .unwrap_or_default();
    let mut exposed = Vec::new();
    for proto in ["udp", "tcp", "udp6", "tcp6"] {
        let table = std::fs::read_to_string(format!("/proc/{pid}/net/{proto}")).unwrap_or_default();
        for line in table.lines().skip(1) {
            let f: Vec<&str> = line.split_whitespace().collect();
            let (Some(local), Some(inode)) = (f.get(1), f.get(9)) else {
                continue;
            };
            let Some((addr, port)) = local.split_once(':') else {
                continue;
            };
            // 127.0.0.0/8 is "7F" in the last byte of the v4 word; ::1 and ::ffff:127.x in v6.
            let loopback = match addr.len() {
                8 => addr.ends_with("7F"),
                _ => {
                    addr == "00000000000000000000000001000000"
                        || (addr.starts_with("0000000000000000FFFF0000") && addr.ends_with("7F"))
                }
            };
            if inodes.contains(*inode) && !loopback {
                let port = u16::from_str_radix(port, 16).unwrap_or(0);
                exposed.push(format!("{proto} {addr}:{port}"));
            }
        }
    }
    exposed
}

/// Starts `arlight <args>` (`node <stage> --ros-args …`) with its namespace set to `/ns`.
pub fn start_node(ns: &str, args: &[&str]) -> NodeProc {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_arlight"));
    cmd.args(args)
        .args(["-r", &format!("__ns:=/{ns}")])
        .stdout(Stdio::null())
        .stderr(Stdio::inherit());
    NodeProc(cmd.spawn().expect("start arlight node"))
}

/// A fusion node in `/ns` with a 128³ volume, which keeps the release tests quick; the
/// workspace still holds the desk.
pub fn start_fusion(ns: &str) -> NodeProc {
    start_node(
        ns,
        &[
            "node",
            "fusion",
            "--ros-args",
            "-p",
            "volume.resolution:=128",
        ],
    )
}

/// Subscriptions of `n` to Gv and Gr (`/ns/fusion/gbuffer`, `/ns/filter/gbuffer`).
pub fn g_buffer_streams(
    n: &mut r2r::Node,
    ns: &str,
) -> [Pin<Box<dyn Stream<Item = r2r::arlight_msgs::msg::GBuffer>>>; 2] {
    ["fusion/gbuffer", "filter/gbuffer"].map(|t| {
        let topic = format!("/{ns}/{t}");
        let s = n.subscribe(&topic, arlight_ros::qos::lossless()).unwrap();
        Box::pin(s) as Pin<Box<dyn Stream<Item = _>>>
    })
}

/// Fusion ([`start_fusion`]), the depth filter and the illumination node in `/ns`: the stages
/// between a sensor and the compositor.
pub fn start_estimation_stages(ns: &str) -> [NodeProc; 3] {
    [
        start_fusion(ns),
        start_node(ns, &["node", "depth_filter", "--ros-args"]),
        start_node(ns, &["node", "illumination", "--ros-args"]),
    ]
}

/// `arlight` arguments of a sensor node playing the TUM folder `folder` losslessly at `rate_hz`,
/// holding the first frame until `wait_for` subscribers listen; `extra` parameters follow.
pub fn sensor_args(folder: &str, rate_hz: f64, wait_for: usize, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["node", "sensor", "--ros-args"].map(String::from).to_vec();
    let params = [
        format!("path:={folder}"),
        "rate:=fixed".into(),
        format!("fixed_rate_hz:={rate_hz}"),
        "qos:=lossless".into(),
        format!("wait_for_subscribers:={wait_for}"),
    ];
    for p in params
        .iter()
        .map(String::as_str)
        .chain(extra.iter().copied())
    {
        args.push("-p".into());
        args.push(p.into());
    }
    args
}

/// Starts the sensor node of [`sensor_args`] in `/ns`.
pub fn start_sensor(ns: &str, folder: &str, rate_hz: f64, wait_for: usize) -> NodeProc {
    let args = sensor_args(folder, rate_hz, wait_for, &[]);
    start_node(ns, &args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// The Mitsuba desk folder of the shared data.
pub const MITSUBA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/mitsuba/desk_front_left"
);

/// Frame 0 of the Mitsuba desk as the depth filter makes Gr of it (at the true pose, no volume),
/// and that frame's true light.
pub fn gr_and_light() -> (arlight_core::GBuffer, arlight_core::LightEstimate) {
    use arlight_core::Stage;
    let cfg = arlight_sensor::SensorConfig {
        path: Some(MITSUBA.into()),
        ..Default::default()
    };
    let mut source = arlight_sensor::open_source(&cfg).unwrap();
    let k = source.intrinsics();
    let frame = source.next_frame().unwrap().unwrap();
    let truth = frame.ground_truth.unwrap();
    let mut filter = arlight_depth_filter::DepthFilter::new(Default::default()).unwrap();
    let gr = filter
        .process(arlight_depth_filter::FilterInput {
            depth: frame.depth,
            color: frame.color,
            intrinsics: k,
            t_world_camera: truth.t_world_camera,
            volume: None,
        })
        .unwrap();
    (gr, truth.light.unwrap())
}
