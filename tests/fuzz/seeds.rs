//! `seeds DIR`: the starting inputs of each fuzz target, written by the project's own writers
//! (valid files the mutations start from): DIR/oni, DIR/tum, DIR/bag. The config target starts
//! from config/*.yaml (tools/fuzz.sh copies them).
use arlight_bag::definitions::MessageDefinition;
use arlight_bag::{BagWriter, QosProfile, TopicSpec, WriterOptions};
use arlight_core::{ColorImage, DepthImage, Intrinsics};
use arlight_sensor::{ColorCodec, DepthCodec, OniWriter, OniWriterOptions, RgbdFrame};
use std::path::Path;

fn main() {
    let dir = std::env::args().nth(1).expect("usage: seeds DIR");
    let dir = Path::new(&dir);
    for sub in ["oni", "tum", "bag"] {
        std::fs::create_dir_all(dir.join(sub)).expect("create the seed folders");
    }
    oni(
        &dir.join("oni/raw.oni"),
        DepthCodec::Uncompressed,
        ColorCodec::Uncompressed,
    );
    oni(
        &dir.join("oni/16zt_jpeg.oni"),
        DepthCodec::Z16T,
        ColorCodec::Jpeg(90),
    );
    // calibration.yaml, rgb.txt, depth.txt and associations.txt, split at 0xFF as the target
    // reads them.
    std::fs::write(
        dir.join("tum/folder"),
        [
            "width: 4\nheight: 3\nfx: 3.5\nfy: 3.5\ncx: 1.5\ncy: 1\ndepth_scale: 5000\n",
            "# color\n1.0 rgb/1.png\n1.1 rgb/1.png\n",
            "# depth\n1.0 depth/1.png\n1.1 depth/1.png\n",
            "1.0 rgb/1.png 1.0 depth/1.png\n",
        ]
        .map(str::as_bytes)
        .join(&0xFF),
    )
    .expect("write the TUM seed");
    for zstd in [false, true] {
        let tmp = dir.join(format!("bag/tmp_{zstd}"));
        let _ = std::fs::remove_dir_all(&tmp);
        let mut w = BagWriter::create(
            &tmp,
            WriterOptions {
                zstd,
                chunk_size: 2048,
                ..WriterOptions::default()
            },
        )
        .expect("create the seed bag");
        w.add_topic(TopicSpec {
            name: "/a".into(),
            type_name: "std_msgs/msg/String".into(),
            offered_qos_profiles: vec![QosProfile::default()],
            definition: MessageDefinition {
                encoding: "ros2msg".into(),
                text: "string data\n".into(),
                type_hash: "RIHS01_00".into(),
            },
        })
        .expect("add a topic");
        for i in 0..20u64 {
            let t = 1_700_000_000_000_000_000 + i * 10_000_000;
            w.write("/a", t, t, format!("message {i}").repeat(20).as_bytes())
                .expect("write a message");
        }
        w.finish().expect("finish the seed bag");
        let mcap = std::fs::read_dir(&tmp)
            .expect("the bag folder")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .find(|p| p.extension().is_some_and(|e| e == "mcap"))
            .expect("an .mcap file");
        std::fs::copy(&mcap, dir.join(format!("bag/zstd_{zstd}.mcap"))).expect("copy the seed");
        std::fs::remove_dir_all(&tmp).expect("remove the seed bag folder");
    }
}

/// Three 8×6 frames: a depth ramp and a color gradient that change every frame.
fn oni(path: &Path, depth_codec: DepthCodec, color_codec: ColorCodec) {
    let (w, h) = (8, 6);
    let camera = Intrinsics {
        width: w,
        height: h,
        fx: 7.0,
        fy: 7.0,
        cx: 3.5,
        cy: 2.5,
    };
    let options = OniWriterOptions {
        fps: 30,
        depth_codec,
        color_codec,
    };
    let mut writer = OniWriter::create(path, camera, options).expect("create the seed .oni");
    for i in 0..3u16 {
        let mm: Vec<u16> = (0..w * h).map(|p| 800 + (p % w) as u16 * 3 + i).collect();
        let frame = RgbdFrame {
            stamp: 1.0 + f64::from(i) / 30.0,
            color: ColorImage::from_fn(w, h, |u, v| [(u * 30) as u8, (v * 40) as u8, i as u8]),
            depth: DepthImage::from_u16(w, h, &mm, 1000.0).expect("a depth image"),
            ground_truth: None,
        };
        writer.write_frame(&frame).expect("write a seed frame");
    }
    writer.finish().expect("finish the seed .oni");
}
