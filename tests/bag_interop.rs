//! Bags that went wrong or came from elsewhere: a killed recorder or a damaged file gives errors
//! that name the file and the fix (and `bag reindex` recovers what was written); bags written by
//! the `rosbags` Python package are summarised and replayed message for message.
mod bag_support;
mod common;

use arlight_bag::BagReader;
use arlight_ros::{qos, r2r};
use bag_support::{arlight, checksum, image, python, run_arlight, wait_matched, Recorder};
use common::{node, spin_until, unique_topic};
use futures::{FutureExt, StreamExt};
use r2r::sensor_msgs::msg::Image;
use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn killed_or_damaged_bags_name_the_file_and_the_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("killed");
    let d = dir.to_str().unwrap();
    let topic = format!("/{}", unique_topic("killed"));
    let mut rec = Recorder::start(&[&topic, "-o", d]);
    let mut n_ = node("killed_publisher");
    let p = n_
        .create_publisher::<Image>(&topic, qos::lossless())
        .unwrap();
    wait_matched(
        &[&|| p.get_inter_process_subscription_count().unwrap_or(0)],
        "the recorder's subscription",
    );
    for i in 0..8 {
        p.publish(&image(i)).unwrap();
    }
    // The recorder pushes its open chunk to disk every second; then it is killed outright.
    std::thread::sleep(Duration::from_millis(2500));
    rec.signal(libc::SIGKILL);
    rec.wait(Duration::from_secs(10));

    let info = run_arlight(&["bag", "info", d]);
    let err = String::from_utf8_lossy(&info.stderr);
    assert!(!info.status.success());
    assert!(err.contains("metadata.yaml is missing"), "{err}");
    assert!(err.contains(&format!("arlight bag reindex {d}")), "{err}");
    let re = run_arlight(&["bag", "reindex", d]);
    assert!(
        re.status.success(),
        "{}",
        String::from_utf8_lossy(&re.stderr)
    );
    assert!(String::from_utf8_lossy(&re.stderr).contains("repaired"));
    let bag = BagReader::open(&dir).unwrap();
    assert_eq!(bag.metadata().topic(&topic).unwrap().message_count, 8);
    let pixels: Vec<Vec<u8>> = bag.messages(None).map(|m| m.unwrap().data).collect();
    assert_eq!(pixels.len(), 8);
    let decoded: Vec<u64> = pixels
        .iter()
        .map(|d| checksum(&d[d.len() - 640 * 480 * 3..]))
        .collect();
    let want: Vec<u64> = (0..8).map(|i| checksum(&image(i).data)).collect();
    assert_eq!(decoded, want);

    // A finished bag cut short afterwards: the error names the file.
    let file = dir.join(&bag.metadata().relative_file_paths[0]);
    let len = std::fs::metadata(&file).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&file)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    let info = run_arlight(&["bag", "info", d]);
    let err = String::from_utf8_lossy(&info.stderr);
    assert!(!info.status.success());
    assert!(
        err.contains(file.file_name().unwrap().to_str().unwrap()),
        "{err}"
    );
    assert!(err.contains("arlight bag reindex"), "{err}");
    let replay = run_arlight(&["replay", d]);
    assert!(!replay.status.success());
    assert!(String::from_utf8_lossy(&replay.stderr).contains("truncated or corrupt"));
}

/// Bags other tools write (here `rosbags`, metadata versions 8 and 9) are summarised and
/// replayed message for message.
#[test]
fn bags_written_by_rosbags_are_summarised_and_replayed() {
    let tmp = tempfile::tempdir().unwrap();
    for version in ["8", "9"] {
        let dir = tmp.path().join(format!("rosbags_v{version}"));
        let d = dir.to_str().unwrap();
        let topic = format!("/{}", unique_topic("chatter"));
        let wrote = Command::new(python())
            .args([
                concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/../../tests/python/write_bag.py"
                ),
                d,
                &topic,
                "10",
                version,
            ])
            .output()
            .unwrap();
        assert!(
            wrote.status.success(),
            "{}",
            String::from_utf8_lossy(&wrote.stderr)
        );
        let info = run_arlight(&["bag", "info", d]);
        let text = String::from_utf8_lossy(&info.stdout);
        assert!(
            info.status.success(),
            "{}",
            String::from_utf8_lossy(&info.stderr)
        );
        assert!(
            text.contains(&format!(
                "Topic: {topic} | Type: std_msgs/msg/String | Count: 10"
            )),
            "{text}"
        );
        assert!(text.contains("Duration:          0.450000000s"), "{text}");

        let mut n = node("rosbags_replay_observer");
        let mut sub = n
            .subscribe::<r2r::std_msgs::msg::String>(&topic, qos::lossless())
            .unwrap();
        let mut player = arlight()
            .args(["replay", d, "--rate", "5", "--wait-for-subscribers", "1"])
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let mut got = Vec::new();
        spin_until(&mut [&mut n], Duration::from_secs(60), "10 strings", || {
            while let Some(Some(m)) = sub.next().now_or_never() {
                got.push(m.data);
            }
            got.len() >= 10
        });
        assert!(player.wait().unwrap().success());
        let want: Vec<String> = (0..10).map(|i| format!("hello {i}")).collect();
        assert_eq!(got, want, "version {version}");
    }
}
