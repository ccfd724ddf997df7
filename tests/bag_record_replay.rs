//! `arlight record`, `replay` and `bag` through the ROS graph, checked from outside: the bag
//! opens with the `rosbags` and `mcap` Python packages (same topics, types, counts, pixels),
//! replay reproduces count, stamps and bytes, and nothing is lost under load (damaged and
//! foreign bags: tests/bag_interop.rs).
mod bag_support;
mod common;

use arlight_bag::BagReader;
use arlight_ros::{qos, r2r};
use bag_support::{
    arlight, checksum, image, pose, python, record_images_and_poses, run_arlight, Recorder,
};
use common::{node, spin_until, unique_topic};
use futures::{FutureExt, StreamExt};
use r2r::sensor_msgs::msg::Image;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn recorded_bag_opens_in_rosbags_and_mcap_with_the_same_pixels() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    // zstd chunks and files split at 2 MB, so the readers must follow several files.
    let (img, pose_t, light_t) =
        record_images_and_poses(&dir, 20, &["--compression", "zstd", "-b", "2000000"]);

    let out = Command::new(python())
        .args([
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../tests/python/check_bag.py"
            ),
            dir.to_str().unwrap(),
        ])
        .output()
        .expect("run python");
    assert!(
        out.status.success(),
        "check_bag.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON line");
    for reader in ["rosbags", "mcap"] {
        let r = &got[reader];
        assert_eq!(
            r["topics"][&img]["type"], "sensor_msgs/msg/Image",
            "{reader}"
        );
        assert_eq!(r["topics"][&img]["count"], 20, "{reader}");
        assert_eq!(
            r["topics"][&pose_t]["type"], "geometry_msgs/msg/PoseStamped",
            "{reader}"
        );
        assert_eq!(r["topics"][&pose_t]["count"], 20, "{reader}");
        let images = r["images"].as_array().unwrap();
        assert_eq!(images.len(), 20, "{reader}");
        for (i, im) in images.iter().enumerate() {
            let want = image(i as u32);
            assert_eq!(im["sec"], want.header.stamp.sec, "{reader} image {i}");
            assert_eq!(
                im["nanosec"], want.header.stamp.nanosec,
                "{reader} image {i}"
            );
            assert_eq!(im["frame_id"], "camera_color_optical_frame");
            assert_eq!(
                (im["width"].as_u64(), im["height"].as_u64()),
                (Some(640), Some(480))
            );
            assert_eq!(im["encoding"], "rgb8");
            assert_eq!(im["len"], 640 * 480 * 3);
            let first: Vec<u64> = im["first"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap())
                .collect();
            let want_first: Vec<u64> = want.data[..9].iter().map(|&b| u64::from(b)).collect();
            assert_eq!(first, want_first, "{reader} image {i}");
            assert_eq!(im["checksum"], checksum(&want.data), "{reader} image {i}");
        }
    }
    for reader in ["rosbags", "mcap"] {
        let t = &got[reader]["topics"][&light_t];
        assert_eq!(t["type"], "arlight_msgs/msg/LightEstimate", "{reader}");
        assert_eq!(t["count"], 20, "{reader}");
    }
    // mcap_ros2 decoded our LightEstimate from the schema text alone.
    let samples: Vec<u64> = got["mcap"]["light_samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(samples, (1000..1020).collect::<Vec<u64>>());
    let rb = &got["rosbags"];
    assert_eq!(rb["message_count"], 60);
    assert_eq!(rb["read"][&img], 20);
    // The offered QoS survives (what DDS discovery tells: reliability and durability; the
    // history is the publisher's own business).
    assert!(rb["qos"][&img][0]["reliability"]
        .as_str()
        .unwrap()
        .contains("RELIABLE"));
    assert!(rb["qos"][&pose_t][0]["durability"]
        .as_str()
        .unwrap()
        .contains("TRANSIENT_LOCAL"));
    let m = &got["mcap"];
    assert_eq!(m["profile"], "ros2");
    assert_eq!(m["compression"], serde_json::json!(["zstd"]));
    assert!(m["files"].as_u64().unwrap() >= 2, "files: {}", m["files"]);
    let schema = &m["schemas"]["sensor_msgs/msg/Image"];
    assert_eq!(schema["encoding"], "ros2msg");
    assert_eq!(schema["message_encoding"], "cdr");
    assert_eq!(schema["has_qos"], true);

    let info = run_arlight(&["bag", "info", dir.to_str().unwrap()]);
    assert!(info.status.success());
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(text.contains("Storage id:        mcap"), "{text}");
    assert!(text.contains("Messages:          60"), "{text}");
    assert!(
        text.contains(&format!(
            "Topic: {img} | Type: sensor_msgs/msg/Image | Count: 20 | Serialization Format: cdr"
        )),
        "{text}"
    );
}

#[test]
fn replay_reproduces_count_stamps_and_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let (img, pose_t, _) = record_images_and_poses(&dir, 15, &[]);
    let bag = BagReader::open(&dir).unwrap();
    let recorded: Vec<_> = bag.messages(None).map(Result::unwrap).collect();
    let recorded_img: Vec<&Vec<u8>> = recorded
        .iter()
        .filter(|m| m.topic == img)
        .map(|m| &m.data)
        .collect();
    assert_eq!(recorded_img.len(), 15);

    // Replay the images remapped, at half the speed, into a raw and a typed subscriber.
    let out_topic = format!("/{}", unique_topic("replayed"));
    let mut n = node("replay_observer");
    let mut raw = n
        .subscribe_raw(&out_topic, "sensor_msgs/msg/Image", qos::lossless())
        .unwrap();
    let mut typed = n.subscribe::<Image>(&out_topic, qos::lossless()).unwrap();
    let remap = format!("{img}:={out_topic}");
    let started = Instant::now();
    let mut player = arlight()
        .args([
            "replay",
            dir.to_str().unwrap(),
            "--rate",
            "0.5",
            "--topics",
            &img,
        ])
        .args(["--remap", &remap, "--wait-for-subscribers", "2"])
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let (mut got_raw, mut got_typed) = (Vec::new(), Vec::new());
    let mut first_at = None;
    spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "15 replayed images",
        || {
            while let Some(Some(b)) = raw.next().now_or_never() {
                first_at.get_or_insert_with(Instant::now);
                got_raw.push(b);
            }
            while let Some(Some(m)) = typed.next().now_or_never() {
                got_typed.push(m);
            }
            got_raw.len() >= 15 && got_typed.len() >= 15
        },
    );
    let replay_span = first_at.unwrap().elapsed().as_secs_f64();
    assert!(player.wait().unwrap().success());
    assert_eq!(got_raw.len(), 15);
    for (i, (bytes, m)) in got_raw.iter().zip(&got_typed).enumerate() {
        assert_eq!(bytes, recorded_img[i], "image {i} bytes");
        let want = image(i as u32);
        assert_eq!(m.header.stamp, want.header.stamp, "image {i} stamp");
        assert_eq!(m.data, want.data, "image {i} pixels");
    }
    // The recorded spacing of the images, doubled: first to last arrival takes twice the first
    // to last receive time in the bag. Bounds at ±25 % (plus 0.1 s for a loaded machine's late
    // delivery) tell rate 0.5 from 1 (half as long) and from 0.25 (twice as long).
    let times: Vec<u64> = recorded
        .iter()
        .filter(|m| m.topic == img)
        .map(|m| m.log_time)
        .collect();
    let expected = (times[times.len() - 1] - times[0]) as f64 / 1e9 / 0.5;
    assert!(
        replay_span > 0.75 * expected && replay_span < 1.25 * expected + 0.1,
        "replay took {replay_span:.3} s for images recorded over {:.3} s at rate 0.5 (started {:.1} s ago)",
        0.5 * expected,
        started.elapsed().as_secs_f64()
    );

    // As fast as possible, poses only, skipping the first 0.2 s: the bag says how many remain.
    let skip_ns = bag.metadata().starting_time.nanoseconds_since_epoch + 200_000_000;
    let expected = recorded
        .iter()
        .filter(|m| m.topic == pose_t && m.log_time >= skip_ns)
        .count();
    assert!(expected > 0 && expected < 15, "{expected}");
    let mut poses = n
        .subscribe::<r2r::geometry_msgs::msg::PoseStamped>(
            &pose_t,
            qos::lossless().transient_local(),
        )
        .unwrap();
    let mut player = arlight()
        .args([
            "replay",
            dir.to_str().unwrap(),
            "--rate",
            "0",
            "--topics",
            &pose_t,
        ])
        .args(["--start-offset", "0.2", "--wait-for-subscribers", "1"])
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut got = Vec::new();
    spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "replayed poses",
        || {
            while let Some(Some(m)) = poses.next().now_or_never() {
                got.push(m);
            }
            got.len() >= expected
        },
    );
    assert!(player.wait().unwrap().success());
    let first = 15 - expected as u32;
    for (k, m) in got.iter().enumerate() {
        assert_eq!(
            m.header.stamp,
            pose(first + k as u32).header.stamp,
            "pose {k}"
        );
    }

    // --loop plays the bag again and again until SIGINT.
    let player = arlight()
        .args([
            "replay",
            dir.to_str().unwrap(),
            "--loop",
            "--rate",
            "4",
            "--topics",
            &pose_t,
        ])
        .args(["--wait-for-subscribers", "1"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut looped = Vec::new();
    spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "three passes of poses",
        || {
            while let Some(Some(m)) = poses.next().now_or_never() {
                looped.push(m.header.stamp);
            }
            looped.len() >= 35
        },
    );
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(player.id() as i32, libc::SIGINT) };
    let out = player.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let passes = String::from_utf8_lossy(&out.stderr);
    assert!(passes.contains("full pass(es)"), "{passes}");
    // Each pass starts over with the first pose.
    assert_eq!(looped[0], pose(0).header.stamp);
    assert_eq!(looped[15], pose(0).header.stamp);
    assert_eq!(looped[30], pose(0).header.stamp);
}

#[test]
fn recorder_loses_nothing_under_load_and_stops_cleanly_on_sigint() {
    use r2r::WrappedTypesupport;
    // `--all` records every topic of its domain: run it in a domain of its own, so it never
    // subscribes to (and never satisfies the match waits of) other tests on this host.
    let domain = (48 + std::process::id() % 40).to_string();
    let tmp = tempfile::tempdir().unwrap();
    let (source, dir) = (tmp.path().join("source"), tmp.path().join("load"));
    // 300 images and, after every 20th, three poses on each of two small topics: 390 in all.
    const N: u32 = 300;
    let (topic, small) = ("/load/color/image_raw", ["/load/pose", "/load/camera_pose"]);
    let mut w = arlight_bag::BagWriter::create(&source, Default::default()).unwrap();
    let mut definitions = arlight_bag::DefinitionSource::from_env();
    for (name, type_name) in [
        (topic, "sensor_msgs/msg/Image"),
        (small[0], "geometry_msgs/msg/PoseStamped"),
        (small[1], "geometry_msgs/msg/PoseStamped"),
    ] {
        w.add_topic(arlight_bag::TopicSpec {
            name: name.into(),
            type_name: type_name.into(),
            offered_qos_profiles: vec![arlight_bag::QosProfile::default()],
            definition: definitions.full_text(type_name),
        })
        .unwrap();
    }
    let frames: Vec<Vec<u8>> = (0..16)
        .map(|i| image(i).to_serialized_bytes().unwrap())
        .collect();
    let poses: Vec<Vec<u8>> = (0..N / 20 * 3)
        .map(|i| pose(i).to_serialized_bytes().unwrap())
        .collect();
    let mut t = 1_700_000_000_000_000_000u64;
    for i in 0..N {
        t += 1_000_000;
        w.write(topic, t, t, &frames[(i % 16) as usize]).unwrap();
        if i % 20 == 19 {
            for k in 0..3 {
                t += 1_000;
                for name in small {
                    w.write(name, t, t, &poses[(i / 20 * 3 + k) as usize])
                        .unwrap();
                }
            }
        }
    }
    assert_eq!(w.finish().unwrap().message_count, 390);

    let d = dir.to_str().unwrap();
    let mut rec = Recorder(
        arlight()
            .args(["record", "--all", "-o", d])
            .env("ROS_DOMAIN_ID", &domain)
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap(),
    );
    // Published back to back (rate 0) on reliable keep-all publishers, as fast as DDS takes
    // them, with the default acknowledgement wait: replay returns once the recorder has all.
    let start = Instant::now();
    let played = arlight()
        .args([
            "replay",
            source.to_str().unwrap(),
            "--rate",
            "0",
            "--wait-for-subscribers",
            "1",
        ])
        .env("ROS_DOMAIN_ID", &domain)
        .output()
        .unwrap();
    let play_s = start.elapsed().as_secs_f64();
    let said = String::from_utf8_lossy(&played.stderr);
    assert!(played.status.success(), "{said}");
    assert!(said.contains("published 390 messages"), "{said}");
    rec.signal(libc::SIGINT);
    assert!(
        rec.wait(Duration::from_secs(60)).success(),
        "recorder failed on SIGINT"
    );

    let bag = BagReader::open(&dir).unwrap();
    let written: Vec<Vec<u8>> = bag
        .messages(Some([topic.to_string()].into()))
        .map(|m| m.unwrap().data)
        .collect();
    let mb = written.iter().map(|d| d.len()).sum::<usize>() as f64 / 1e6;
    // First to last receive stamp: how fast DDS delivered and the recorder took them.
    let span = bag.metadata().duration.nanoseconds as f64 / 1e9;
    eprintln!(
        "published {N} images ({mb:.0} MB); written {}, received over {span:.2} s ({:.0} MB/s); player ran {play_s:.1} s",
        written.len(),
        mb / span.max(1e-9)
    );
    assert_eq!(
        written.len(),
        N as usize,
        "published {N}, written {}",
        written.len()
    );
    for (i, d) in written.iter().enumerate() {
        assert_eq!(d, &frames[i % 16], "message {i}");
    }
    for name in small {
        let got: Vec<Vec<u8>> = bag
            .messages(Some([name.to_string()].into()))
            .map(|m| m.unwrap().data)
            .collect();
        assert_eq!(got, poses, "{name}: every pose, in order");
    }
}
