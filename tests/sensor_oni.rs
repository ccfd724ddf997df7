//! `arlight node sensor --ros-args -p source:=oni -p path:=FILE` publishes an .oni recording:
//! every frame, its stamp, its exact pixels and the recorded camera, with either reader.
mod common;

use arlight_core::{ColorImage, DepthImage, Intrinsics, Stamp};
use arlight_ros::{convert, qos, r2r};
use arlight_sensor::{OniWriter, OniWriterOptions, RgbdFrame};
use common::{node, spin_until, start_node};
use futures::{FutureExt, StreamExt};
use std::path::Path;
use std::time::Duration;

const W: u32 = 40;
const H: u32 = 30;
const FRAMES: usize = 6;

fn camera() -> Intrinsics {
    Intrinsics {
        width: W,
        height: H,
        fx: 35.0,
        fy: 35.5,
        cx: 19.5,
        cy: 14.5,
    }
}

fn stamp_us(i: usize) -> u64 {
    1_700_000_000_000_000 + 33_333 * i as u64
}

fn frame(i: usize) -> RgbdFrame {
    let mm: Vec<u16> = (0..W * H)
        .map(|p| {
            if p % 7 == 0 {
                0
            } else {
                600 + (p % W) as u16 * 3 + i as u16
            }
        })
        .collect();
    RgbdFrame {
        stamp: Stamp::from_nanos(stamp_us(i) as i64 * 1000),
        color: ColorImage::from_fn(W, H, |u, v| [(u * 6) as u8, (v * 8) as u8, (i * 30) as u8]),
        depth: DepthImage::from_u16(W, H, &mm, 1000.0).unwrap(),
        ground_truth: None,
    }
}

fn write_oni(path: &Path) {
    let mut w = OniWriter::create(path, camera(), OniWriterOptions::default()).unwrap();
    for i in 0..FRAMES {
        w.write_frame(&frame(i)).unwrap();
    }
    w.finish().unwrap();
}

fn plays_through_the_node(reader: &str) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rec.oni");
    write_oni(&file);
    let ns = format!("sensor_oni_{reader}_{}", std::process::id());
    let mut n = node(&format!("oni_observer_{reader}"));
    let topic = |t: &str| format!("/{ns}/{t}");
    let q = qos::lossless();
    type Img = r2r::sensor_msgs::msg::Image;
    let mut color = n
        .subscribe::<Img>(&topic("camera/color/image_raw"), q.clone())
        .unwrap();
    let mut depth = n
        .subscribe::<Img>(&topic("camera/depth/image_raw"), q.clone())
        .unwrap();
    let mut info = n
        .subscribe::<r2r::sensor_msgs::msg::CameraInfo>(&topic("camera/color/camera_info"), q)
        .unwrap();
    let path = format!("path:={}", file.display());
    let oni_reader = format!("oni_reader:={reader}");
    let _sensor = start_node(
        &ns,
        &[
            "node",
            "sensor",
            "--ros-args",
            "-p",
            "source:=oni",
            "-p",
            &path,
            "-p",
            &oni_reader,
            "-p",
            "rate:=fixed",
            "-p",
            "fixed_rate_hz:=20.0",
            "-p",
            "qos:=lossless",
            "-p",
            "wait_for_subscribers:=1",
        ],
    );
    let (mut colors, mut depths, mut camera_seen) = (Vec::new(), Vec::new(), None);
    spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "every .oni frame",
        || {
            while let Some(Some(m)) = color.next().now_or_never() {
                colors.push((
                    arlight_ros::convert::stamp_from_time(&m.header.stamp),
                    convert::color_from_msg(&m).unwrap(),
                ));
            }
            while let Some(Some(m)) = depth.next().now_or_never() {
                assert_eq!(m.encoding, "16UC1");
                depths.push((
                    arlight_ros::convert::stamp_from_time(&m.header.stamp),
                    convert::depth_from_msg(&m).unwrap(),
                ));
            }
            while let Some(Some(m)) = info.next().now_or_never() {
                camera_seen = Some(convert::camera_info_from_msg(&m).unwrap());
            }
            colors.len() >= FRAMES && depths.len() >= FRAMES && camera_seen.is_some()
        },
    );
    assert_eq!(colors.len(), FRAMES, "{reader}: no frame twice");
    assert_eq!(camera_seen, Some(camera()), "{reader}: the recorded camera");
    for i in 0..FRAMES {
        let want = frame(i);
        assert_eq!(
            colors[i].0, want.stamp,
            "{reader}: color stamp {i}, the file's to the microsecond"
        );
        assert_eq!(
            depths[i].0, colors[i].0,
            "{reader}: depth and color stamps {i}"
        );
        assert_eq!(
            colors[i].1.as_slice(),
            want.color.as_slice(),
            "{reader}: color {i}"
        );
        assert_eq!(
            depths[i].1.to_u16(1000.0),
            want.depth.to_u16(1000.0),
            "{reader}: depth {i}"
        );
    }
}

#[test]
fn node_publishes_an_oni_recording_with_the_rust_reader() {
    plays_through_the_node("rust");
}

#[test]
fn node_publishes_an_oni_recording_with_openni2() {
    plays_through_the_node("openni2");
}

/// `arlight sensor record-oni` writes the 640×480 Mitsuba folder as 16zT .oni; both readers play
/// it back equal to the folder (color exact, depth at the file's 1 mm steps, stamps to 1 µs).
#[test]
fn record_oni_writes_a_tum_folder_both_readers_play_equal() {
    use arlight_sensor::{open_source, OniReaderKind, SensorConfig, SourceKind};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("desk.oni");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["sensor", "record-oni", common::MITSUBA, "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let all = |cfg: &SensorConfig| {
        let mut src = open_source(cfg).unwrap();
        let mut frames = Vec::new();
        while let Some(f) = src.next_frame().unwrap() {
            frames.push(f);
        }
        (src.intrinsics(), frames)
    };
    let tum = SensorConfig {
        source: SourceKind::Tum,
        path: Some(common::MITSUBA.into()),
        ..Default::default()
    };
    let (k, want) = all(&tum);
    assert_eq!(want.len(), 30);
    for reader in [OniReaderKind::Rust, OniReaderKind::Openni2] {
        let cfg = SensorConfig {
            source: SourceKind::Oni,
            path: Some(out.clone()),
            oni_reader: reader,
            ..Default::default()
        };
        let (got_k, got) = all(&cfg);
        assert_eq!(got_k, k, "{reader:?}: camera");
        assert_eq!(got.len(), 30, "{reader:?}");
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            assert_eq!(a.stamp, b.stamp, "{reader:?} {i}");
            assert_eq!(
                a.color.as_slice(),
                b.color.as_slice(),
                "{reader:?} color {i}"
            );
            assert_eq!(
                a.depth.to_u16(1000.0),
                b.depth.to_u16(1000.0),
                "{reader:?} depth {i}"
            );
        }
    }
}
