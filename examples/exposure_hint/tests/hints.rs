//! The two consumer examples against a light estimate published here: the Rust exposure hint
//! turns irradiance 2 → 1 → 0.5 into 0, +1, +2 EV; the rclpy white-balance hint turns a warm
//! light (R 2, G 1, B 0.5) into gains (0.5, 1, 2), a white one into (1, 1, 1), and skips an
//! estimate that is not valid yet.
use futures::{FutureExt, Stream, StreamExt};
use r2r::arlight_msgs::msg::LightEstimate;
use r2r::geometry_msgs::msg::Vector3Stamped;
use r2r::sensor_msgs::msg::Illuminance;
use r2r::std_msgs::msg::Float64;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A process killed when the test ends however it ends.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn python() -> String {
    std::env::var("ARLIGHT_PREFIX")
        .map(|p| format!("{p}/bin/python"))
        .expect("ARLIGHT_PREFIX (run through `make test`)")
}

/// Spins `node` until `publisher` has a subscriber, then publishes each message.
fn publish_when_heard<T: r2r::WrappedTypesupport + 'static>(
    node: &mut r2r::Node,
    publisher: &r2r::Publisher<T>,
    messages: &[T],
) {
    let start = Instant::now();
    while publisher.get_inter_process_subscription_count().unwrap() == 0 {
        assert!(start.elapsed() < Duration::from_secs(60), "no subscriber");
        node.spin_once(Duration::from_millis(20));
    }
    for m in messages {
        publisher.publish(m).unwrap();
    }
}

/// The first `n` messages of `stream`.
fn take<T>(node: &mut r2r::Node, stream: &mut (impl Stream<Item = T> + Unpin), n: usize) -> Vec<T> {
    let start = Instant::now();
    let mut got = Vec::new();
    while got.len() < n {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} of {n} hints",
            got.len()
        );
        node.spin_once(Duration::from_millis(20));
        while let Some(Some(m)) = stream.next().now_or_never() {
            got.push(m);
        }
    }
    got
}

#[test]
fn exposure_and_white_balance_hints_follow_the_light() {
    let ns = format!("/hints_{}", std::process::id());
    let remap = format!("__ns:={ns}");
    let _exposure = Proc(
        Command::new(env!("CARGO_BIN_EXE_exposure_hint"))
            .args(["--ros-args", "-r", &remap])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../white_balance_hint.py");
    let _white = Proc(
        Command::new(python())
            .args([script, "--ros-args", "-r", &remap])
            .spawn()
            .unwrap(),
    );
    let ctx = r2r::Context::create().unwrap();
    let mut node = r2r::Node::create(ctx, "hints_test", &ns[1..]).unwrap();
    let qos = r2r::QosProfile::default().reliable();
    let mut ev = node
        .subscribe::<Float64>("light_hints/exposure", qos.clone())
        .unwrap();
    let mut wb = node
        .subscribe::<Vector3Stamped>("light_hints/white_balance", qos.clone())
        .unwrap();

    let illuminance = node
        .create_publisher::<Illuminance>("illumination/illuminance", qos.clone())
        .unwrap();
    let lux = |e: f64| Illuminance {
        illuminance: e,
        ..Default::default()
    };
    publish_when_heard(&mut node, &illuminance, &[lux(2.0), lux(1.0), lux(0.5)]);
    let got: Vec<f64> = take(&mut node, &mut ev, 3).iter().map(|m| m.data).collect();
    for (g, want) in got.iter().zip([0.0, 1.0, 2.0]) {
        assert!((g - want).abs() < 1e-9, "EV {got:?}");
    }

    let light = node
        .create_publisher::<LightEstimate>("illumination/light", qos)
        .unwrap();
    let estimate = |rgb: [f32; 3], validity: u8| LightEstimate {
        intensity_rgb: rgb.to_vec(),
        ambient_sh_rgb: vec![0.0; 27],
        validity,
        ..Default::default()
    };
    publish_when_heard(
        &mut node,
        &light,
        &[
            estimate([2.0, 1.0, 0.5], LightEstimate::VALID as u8),
            estimate([1.0, 1.0, 1.0], LightEstimate::NOT_YET as u8),
            estimate([1.0, 1.0, 1.0], LightEstimate::VALID as u8),
        ],
    );
    let got: Vec<[f64; 3]> = take(&mut node, &mut wb, 2)
        .iter()
        .map(|m| [m.vector.x, m.vector.y, m.vector.z])
        .collect();
    assert_eq!(got, [[0.5, 1.0, 2.0], [1.0, 1.0, 1.0]]);
}
