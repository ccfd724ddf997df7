//! `/diagnostics` of the five-node graph on the Mitsuba sequence, read by rclpy (the official
//! Python client, nothing we wrote) as rqt_robot_monitor or an aggregator would: every node
//! reports `<node>: frequency` with a positive input and output rate, a latency and level OK
//! while frames flow, and its stage's health — fusion its tracking state, illumination its light
//! confidence (WARN exactly under the documented threshold), the depth filter, compositor and
//! sensor what they published. A malformed light estimate then turns the frequency status of
//! both its subscribers to ERROR, naming the topic.
mod common;

use arlight_core::Stamp;
use arlight_ros::illumination_node::LOW_CONFIDENCE;
use arlight_ros::{convert, qos, r2r};
use common::rclpy::{Echo, Seen};
use common::{spin_until, start_node as start, MITSUBA};
use serde_json::Value;
use std::time::Duration;

const OK: u64 = 0;
const WARN: u64 = 1;

fn num(status: &Value, key: &str) -> f64 {
    status["values"][key]
        .as_str()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number {key} in {status}"))
}

/// Takes statuses from the echo into `seen`, by status name, until `done` holds.
fn receive(
    echo: &Echo,
    seen: &mut Seen,
    limit: Duration,
    what: &str,
    done: &dyn Fn(&Seen) -> bool,
) {
    common::rclpy::receive(echo, "name", seen, limit, what, done)
}

/// What the test waits for in each node's frequency status: OK, with frames in and out and a
/// latency.
fn flowing(status: &Value) -> bool {
    status["level"] == OK
        && num(status, "input_rate_hz") > 0.0
        && num(status, "output_rate_hz") > 0.0
        && status["values"].get("latency_mean_ms").is_some()
}

#[test]
fn every_node_reports_rates_latency_and_stage_health_on_diagnostics() {
    let pid = std::process::id();
    let ns = format!("diagnostics_test_{pid}");
    // Node names of our own: `/diagnostics` is one topic for every graph on this ROS domain, and
    // status names carry the node name.
    let names = [
        "fusion",
        "depth_filter",
        "illumination",
        "compositor",
        "sensor",
    ]
    .map(|n| (n, format!("{n}_{pid}")));
    let name = |stage: &str| names.iter().find(|(s, _)| *s == stage).unwrap().1.clone();
    // Longer than every wait below together, so a wait times out before the echo ends.
    let mut echo_args = vec!["240".to_owned()];
    echo_args.extend(names.iter().map(|(_, n)| format!("{n}: ")));
    let echo = common::rclpy::echo("echo_diagnostics.py", &echo_args);

    let node = |stage: &str, extra: &[&str]| {
        let mut args = vec!["node", stage, "--ros-args"];
        args.extend_from_slice(extra);
        let rename = format!("__node:={}", name(stage));
        args.extend_from_slice(&["-r", &rename]);
        start(&ns, &args)
    };
    // A small volume and OursFast, as the pipeline graph test runs them.
    let _fusion = node("fusion", &["-p", "volume.resolution:=128"]);
    let _filter = node("depth_filter", &[]);
    let _illumination = node("illumination", &[]);
    let _compositor = node("compositor", &["-p", "mode:=fast"]);

    let mut seen = Seen::new();
    // The idle stages already report (the rclpy subscription has matched): waiting is OK.
    receive(
        &echo,
        &mut seen,
        Duration::from_secs(30),
        "the idle stages' statuses",
        &|seen| {
            ["fusion", "depth_filter", "illumination", "compositor"]
                .iter()
                .all(|s| seen.contains_key(&format!("{}: frequency", name(s))))
        },
    );
    for s in ["fusion", "depth_filter", "illumination", "compositor"] {
        let first = &seen[&format!("{}: frequency", name(s))][0];
        assert_eq!(first["level"], OK, "{first}");
        assert!(
            first["message"]
                .as_str()
                .unwrap()
                .starts_with("waiting for input from "),
            "{first}"
        );
    }

    // Paced by the AR frames, as the other graph tests are.
    let mut sensor_args = common::sensor_args(MITSUBA, 5.0, 2, &["pace_on:=compositor/image"]);
    sensor_args.extend(["-r".into(), format!("__node:={}", name("sensor"))]);
    let _sensor = start(
        &ns,
        &sensor_args.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let stage_status = |s: &str, what: &str| format!("{}: {what}", name(s));
    receive(
        &echo,
        &mut seen,
        Duration::from_secs(90),
        "every node's statuses while frames flow",
        &|seen| {
            let any = |key: &str, f: &dyn Fn(&Value) -> bool| {
                seen.get(key).is_some_and(|v| v.iter().any(f))
            };
            names
                .iter()
                .all(|(s, _)| any(&stage_status(s, "frequency"), &flowing))
                && any(&stage_status("fusion", "tracking"), &|v| {
                    v["values"]["state"] == "tracking"
                })
                && any(&stage_status("illumination", "light"), &|_| true)
                && any(&stage_status("depth_filter", "filter"), &|v| {
                    num(v, "published") > 0.0
                })
                && any(&stage_status("compositor", "composite"), &|v| {
                    num(v, "published") > 0.0
                })
                && any(&stage_status("sensor", "playback"), &|v| {
                    num(v, "published") > 0.0
                })
        },
    );

    for (s, _) in &names {
        let ok = seen[&stage_status(s, "frequency")]
            .iter()
            .find(|v| flowing(v))
            .unwrap();
        assert!(num(ok, "latency_mean_ms") > 0.0, "{ok}");
        assert!(
            num(ok, "latency_max_ms") >= num(ok, "latency_mean_ms"),
            "{ok}"
        );
        assert_eq!(num(ok, "malformed_total"), 0.0, "{ok}");
        assert!(ok["message"].as_str().unwrap().contains(" Hz in, "), "{ok}");
        assert_eq!(ok["hardware_id"], "camera_color_optical_frame", "{ok}");
    }
    let tracking = &seen[&stage_status("fusion", "tracking")];
    let t = tracking
        .iter()
        .find(|v| v["values"]["state"] == "tracking")
        .unwrap();
    assert_eq!(t["level"], OK, "{t}");
    assert!(num(t, "rmse_m") > 0.0, "{t}");
    assert!((0.0..=1.0).contains(&num(t, "inlier_ratio")), "{t}");
    assert_eq!(t["values"]["integrated"], "true", "{t}");
    for l in &seen[&stage_status("illumination", "light")] {
        let c = num(l, "confidence");
        assert!((0.0..=1.0).contains(&c), "{l}");
        // The value is printed to 4 decimals; the level was decided on the exact one.
        if (c - LOW_CONFIDENCE as f64).abs() > 1e-4 {
            let want = if c < LOW_CONFIDENCE as f64 { WARN } else { OK };
            assert_eq!(
                l["level"], want,
                "confidence {c} against {LOW_CONFIDENCE}: {l}"
            );
        }
        assert!(num(l, "samples") > 0.0, "{l}");
        assert!(num(l, "residual") >= 0.0, "{l}");
        // Tracked throughout: the state follows the confidence (printed rounded, so a printed
        // 0 may still be valid).
        let validity = l["values"]["validity"].as_str().unwrap();
        match validity {
            "valid" => {}
            "not yet" => assert_eq!(c, 0.0, "{l}"),
            _ => panic!("the desk is tracked: {l}"),
        }
        if c > 0.0 {
            assert_eq!(validity, "valid", "{l}");
        }
    }

    // A light estimate with confidence 2: fusion and the compositor drop it, and say so.
    let mut n = common::node("diagnostics_bad_light");
    let bad_pub = n
        .create_publisher::<r2r::arlight_msgs::msg::LightEstimate>(
            &format!("/{ns}/illumination/light"),
            qos::stage_output(),
        )
        .unwrap();
    spin_until(
        &mut [],
        Duration::from_secs(30),
        "fusion's and the compositor's light subscriptions",
        || bad_pub.get_inter_process_subscription_count().unwrap_or(0) >= 2,
    );
    let mut bad = convert::light_msg(&Default::default(), "world", "camera_color_optical_frame");
    bad.confidence = 2.0;
    bad_pub.publish(&bad).unwrap();
    let error_on_light = |v: &Value| {
        v["level"] == 2
            && v["message"]
                .as_str()
                .unwrap()
                .contains("1 on illumination/light")
            && num(v, "malformed_total") == 1.0
    };
    receive(
        &echo,
        &mut seen,
        Duration::from_secs(30),
        "ERROR for the malformed light estimate",
        &|seen| {
            ["fusion", "compositor"].iter().all(|s| {
                seen[&stage_status(s, "frequency")]
                    .iter()
                    .any(error_on_light)
            })
        },
    );
}

/// The illumination node reads fusion's status of each Gr's stamp: the estimate of a frame
/// fusion tracked is valid, the estimate of a frame fusion lost says lost tracking (WARN), however
/// confident its fit.
#[test]
fn a_frame_fusion_lost_gives_a_light_estimate_of_lost_tracking() {
    let pid = std::process::id();
    let ns = format!("validity_test_{pid}");
    let name = format!("illumination_validity_{pid}");
    let topic = |t: &str| format!("/{ns}/{t}");
    let mut n = common::node("validity_feeder");
    let gr_pub = n
        .create_publisher::<r2r::arlight_msgs::msg::GBuffer>(
            &topic("filter/gbuffer"),
            qos::lossless(),
        )
        .unwrap();
    let status_pub = n
        .create_publisher::<r2r::arlight_msgs::msg::TrackingStatus>(
            &topic("fusion/status"),
            qos::lossless(),
        )
        .unwrap();
    let echo = common::rclpy::echo("echo_diagnostics.py", &["120".into(), name.clone()]);
    let _illumination = start(
        &ns,
        &[
            "node",
            "illumination",
            "--ros-args",
            "-r",
            &format!("__node:={name}"),
        ],
    );
    spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "the illumination node",
        || {
            gr_pub.get_inter_process_subscription_count().unwrap_or(0) > 0
                && status_pub
                    .get_inter_process_subscription_count()
                    .unwrap_or(0)
                    > 0
        },
    );
    let (gr, _) = common::gr_and_light();
    let camera = arlight_core::frames::CAMERA_OPTICAL;
    let send = |stamp: Stamp, status: arlight_fusion::TrackingStatus| {
        let time = arlight_ros::convert::time_from_stamp(stamp);
        status_pub
            .publish(&convert::tracking_status_msg(
                status,
                None,
                false,
                time,
                arlight_core::frames::WORLD,
            ))
            .unwrap();
        gr_pub
            .publish(&convert::gbuffer_msg(&gr, stamp, camera))
            .unwrap();
    };
    let light = format!("{name}: light");
    let mut seen = Seen::new();
    let with = |validity: &'static str| {
        let light = light.clone();
        move |seen: &Seen| {
            seen.get(&light)
                .is_some_and(|v| v.iter().any(|s| s["values"]["validity"] == validity))
        }
    };
    send(
        Stamp::from_sec_nanosec(1, 0),
        arlight_fusion::TrackingStatus::Tracking,
    );
    receive(
        &echo,
        &mut seen,
        Duration::from_secs(90),
        "a valid estimate",
        &with("valid"),
    );
    send(
        Stamp::from_sec_nanosec(2, 0),
        arlight_fusion::TrackingStatus::Lost,
    );
    receive(
        &echo,
        &mut seen,
        Duration::from_secs(90),
        "an estimate of lost tracking",
        &with("lost tracking"),
    );
    let lost = seen[&light]
        .iter()
        .find(|s| s["values"]["validity"] == "lost tracking")
        .unwrap();
    assert_eq!(lost["level"], WARN, "{lost}");
    assert!(
        num(lost, "confidence") > 0.0,
        "the fit itself holds: {lost}"
    );
    assert!(lost["message"].as_str().unwrap().contains("lost"), "{lost}");
}
