//! Any stage is replaceable: record the stage outputs a live graph gives the illumination node
//! (`filter/gbuffer` = Gr, `fusion/aux_gbuffers`, and `fusion/status`, which says which frames
//! made a new auxiliary set), then replay that bag into an illumination
//! node alone, in a fresh namespace — the light estimates are the live run's, frame for frame.
//! A user's node (or their own illumination) drops in the same way.
mod common;

use arlight_core::Stamp;
use arlight_ros::{convert, qos, r2r};
use common::{node, spin_until, start_node, start_sensor};
use futures::{FutureExt, StreamExt};
use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::time::Duration;

type Estimates = BTreeMap<Stamp, arlight_core::LightEstimate>;

fn collect(
    n: &mut r2r::Node,
    sub: &mut (impl futures::Stream<Item = r2r::arlight_msgs::msg::LightEstimate> + Unpin),
    want: usize,
    what: &str,
) -> Estimates {
    let mut got = Estimates::new();
    spin_until(&mut [n], Duration::from_secs(300), what, || {
        while let Some(Some(m)) = sub.next().now_or_never() {
            let stamp = arlight_ros::convert::stamp_from_time(&m.header.stamp);
            got.insert(
                stamp,
                convert::light_from_msg(&m).expect("a valid estimate"),
            );
        }
        got.len() >= want
    });
    got
}

#[test]
fn illumination_alone_on_a_recorded_bag_gives_the_live_estimates() {
    let pid = std::process::id();
    let (live, again) = (
        format!("replace_live_{pid}"),
        format!("replace_again_{pid}"),
    );
    let bag = tempfile::tempdir().unwrap().keep().join("stage_bag");
    let mut n = node("replace_observer");
    let q = qos::lossless().transient_local();
    let mut live_light = n
        .subscribe::<r2r::arlight_msgs::msg::LightEstimate>(
            &format!("/{live}/illumination/light"),
            q.clone(),
        )
        .unwrap();
    let mut again_light = n
        .subscribe::<r2r::arlight_msgs::msg::LightEstimate>(
            &format!("/{again}/illumination/light"),
            q,
        )
        .unwrap();

    // The live graph, and the recorder on the two inputs of the illumination stage.
    let _fusion = start_node(
        &live,
        &[
            "node",
            "fusion",
            "--ros-args",
            "-p",
            "volume.resolution:=128",
        ],
    );
    let _filter = start_node(&live, &["node", "depth_filter", "--ros-args"]);
    let _illumination = start_node(&live, &["node", "illumination", "--ros-args"]);
    let (gr, aux, status) = (
        format!("/{live}/filter/gbuffer"),
        format!("/{live}/fusion/aux_gbuffers"),
        format!("/{live}/fusion/status"),
    );
    let mut recorder = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["record", "-o", bag.to_str().unwrap(), &gr, &aux, &status])
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    // The recorder subscribes as soon as the stages' publishers appear (they exist before the
    // sensor starts), and both topics are transient-local: a reader that joins a little late
    // still receives the history (Gr keeps 5, the auxiliary set the latest).
    let sensor = start_sensor(&live, common::MITSUBA, 5.0, 2);
    let recorded = collect(&mut n, &mut live_light, 30, "30 live light estimates");
    drop(sensor);
    // Gr of the last frame was published before its estimate: the recorder has it. SIGINT
    // finishes the bag.
    std::thread::sleep(Duration::from_millis(500));
    unsafe { libc::kill(recorder.id() as i32, libc::SIGINT) };
    assert!(recorder.wait().unwrap().success(), "recorder exit");

    // Only an illumination node, in another namespace, fed by the bag. Its estimates keep a
    // history of 5 for late joiners: the replay starts once this observer has discovered the
    // node's light publisher, or the first frames' estimates could be gone before it matched.
    let _alone = start_node(&again, &["node", "illumination", "--ros-args"]);
    let light_topic = format!("/{again}/illumination/light");
    spin_until(
        &mut [],
        Duration::from_secs(60),
        "the replaying illumination node's light publisher",
        || {
            n.get_publishers_info_by_topic(&light_topic, false)
                .is_ok_and(|p| !p.is_empty())
        },
    );
    let remap = |from: &str| format!("{from}:={}", from.replace(&live, &again));
    let replay = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args([
            "replay",
            bag.to_str().unwrap(),
            "--wait-for-subscribers",
            "1",
        ])
        .args(["--remap", &remap(&gr), "--remap", &remap(&aux)])
        .args(["--remap", &remap(&status)])
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let replayed = collect(
        &mut n,
        &mut again_light,
        30,
        "30 light estimates from the bag",
    );
    let status = replay.wait_with_output().unwrap().status;
    assert!(status.success(), "replay exit {status}");

    assert_eq!(
        recorded.keys().collect::<Vec<_>>(),
        replayed.keys().collect::<Vec<_>>()
    );
    for (stamp, l) in &recorded {
        let r = &replayed[stamp];
        let angle = l
            .dominant_direction_world
            .angle_between(r.dominant_direction_world)
            .to_degrees();
        assert!(
            angle < 1e-3,
            "frame {stamp}: {angle}° between live and replayed"
        );
        assert!((l.confidence - r.confidence).abs() < 1e-5, "frame {stamp}");
        for (a, b) in l.sh_world.iter().zip(&r.sh_world) {
            assert!(
                (a - b).abs() <= 1e-4 * b.abs().max(1.0),
                "frame {stamp}: SH {a} vs {b}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(bag.parent().unwrap());
}
