//! The graph split over two "hosts": the sensor node in one network namespace, fusion, the depth
//! filter, illumination and a listener in another, joined by a veth pair this test makes. DDS
//! discovery is unicast only: `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (no multicast; the nodes of
//! one host find each other on loopback) and `ROS_STATIC_PEERS` = the other host. Fast DDS is held
//! to UDP (`FASTDDS_BUILTIN_TRANSPORTS=UDPv4`: no shared memory, which would bypass the network
//! between processes of one machine) with the profile `ARLIGHT_NETWORK=hosts` selects. The light estimate must still arrive — the settings
//! docs/graph.md ("Across hosts") gives for a sensor on a robot and the rest on a GPU box.
mod common;

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::Instant;

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// Two namespaces joined by a veth pair, removed when dropped.
struct Hosts {
    a: String,
    b: String,
}

impl Hosts {
    fn create(tag: u32) -> Result<Self, String> {
        let hosts = Self {
            a: format!("arl_a{tag}"),
            b: format!("arl_b{tag}"),
        };
        let (va, vb) = (format!("arva{tag}"), format!("arvb{tag}"));
        ip(&["netns", "add", &hosts.a])?;
        ip(&["netns", "add", &hosts.b])?;
        ip(&["link", "add", &va, "type", "veth", "peer", "name", &vb])?;
        ip(&["link", "set", &va, "netns", &hosts.a])?;
        ip(&["link", "set", &vb, "netns", &hosts.b])?;
        for (ns, dev, addr) in [
            (&hosts.a, &va, "10.47.0.1/24"),
            (&hosts.b, &vb, "10.47.0.2/24"),
        ] {
            ip(&["-n", ns, "addr", "add", addr, "dev", dev])?;
            ip(&["-n", ns, "link", "set", dev, "up"])?;
            ip(&["-n", ns, "link", "set", "lo", "up"])?;
        }
        Ok(hosts)
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        let _ = ip(&["netns", "del", &self.a]);
        let _ = ip(&["netns", "del", &self.b]);
    }
}

/// `arlight ARGS` inside namespace `ns`, discovering only `peer`; killed when dropped.
struct Remote(Child);

impl Remote {
    fn start(ns: &str, peer: &str, args: &[&str], stdout: Stdio) -> Self {
        let child = Command::new("ip")
            .args(["netns", "exec", ns, env!("CARGO_BIN_EXE_arlight")])
            .args(args)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env("ROS_STATIC_PEERS", peer)
            .env("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
            // The profile tools/env.sh sets with ARLIGHT_NETWORK=hosts; its default one keeps
            // DDS on loopback.
            .env(
                "FASTRTPS_DEFAULT_PROFILES_FILE",
                concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/../../config/fastdds-hosts.xml"
                ),
            )
            .stdout(stdout)
            .stderr(Stdio::inherit())
            .spawn()
            .expect("ip netns exec arlight");
        Self(child)
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn light_estimate_arrives_with_the_sensor_on_another_host() {
    let hosts = match Hosts::create(std::process::id() % 10_000) {
        Ok(h) => h,
        // Only where the test may not make network namespaces (no CAP_NET_ADMIN): say so, and
        // fail under CI=true, which runs as root.
        Err(e) if e.contains("Operation not permitted") => {
            let why = format!("cannot create network namespaces here (run as root): {e}");
            return arlight_core::skip::skip(
                "light_estimate_arrives_with_the_sensor_on_another_host",
                &why,
            );
        }
        Err(e) => panic!("{e}"),
    };
    let (robot, gpu_box) = ("10.47.0.1", "10.47.0.2");
    let stage = |name: &str, extra: &[&str]| {
        let mut args = vec!["node", name, "--ros-args"];
        args.extend_from_slice(extra);
        Remote::start(&hosts.b, robot, &args, Stdio::null())
    };
    let _fusion = stage("fusion", &["-p", "volume.resolution:=128"]);
    let _filter = stage("depth_filter", &[]);
    let _illumination = stage("illumination", &[]);
    let sensor_args = common::sensor_args(common::MITSUBA, 5.0, 2, &[]);
    let sensor_args: Vec<&str> = sensor_args.iter().map(String::as_str).collect();
    let _sensor = Remote::start(&hosts.a, gpu_box, &sensor_args, Stdio::null());
    let started = Instant::now();
    let mut listener = Remote::start(
        &hosts.b,
        robot,
        &[
            "topic",
            "echo",
            "illumination/light",
            "--count",
            "1",
            "--timeout",
            "240",
        ],
        Stdio::piped(),
    );
    let mut text = String::new();
    let mut stdout = listener.0.stdout.take().expect("piped stdout");
    stdout
        .read_to_string(&mut text)
        .expect("the listener's output");
    let status = listener.0.wait().expect("the listener's exit");
    assert!(
        status.success(),
        "no light estimate crossed the hosts: {text}"
    );
    let msg: serde_json::Value = serde_json::from_str(text.lines().next().unwrap_or("{}"))
        .unwrap_or_else(|e| panic!("listener printed `{text}`: {e}"));
    assert_eq!(msg["header"]["frame_id"], "world", "{msg}");
    assert!(msg["confidence"].as_f64().unwrap() > 0.0, "{msg}");
    eprintln!(
        "light estimate across the veth pair after {:.1} s",
        started.elapsed().as_secs_f64()
    );
}
