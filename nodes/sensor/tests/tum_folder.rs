//! The `tum` source on small folders written by the tests: exact pixels, association, and every
//! kind of bad input ending in an error that names the file and the fix.
use arlight_sensor::{open_source, FrameSource, SensorConfig, SourceError, TumOptions, TumSource};
use image::{GrayImage, ImageBuffer, Luma, Rgb, RgbImage};
use std::path::{Path, PathBuf};

const W: u32 = 8;
const H: u32 = 6;
/// Stamps as the list files hold them (microseconds).
const STAMPS: [f64; 3] = [10.0, 10.033333, 10.066667];

fn color_of(i: usize) -> RgbImage {
    RgbImage::from_fn(W, H, |u, v| Rgb([u as u8 * 30, v as u8 * 40, i as u8]))
}

/// Depth frame `i`: 1000 + 100·i + u + 8·v in PNG units, with pixel (0, 0) invalid.
fn depth_of(i: usize) -> ImageBuffer<Luma<u16>, Vec<u16>> {
    ImageBuffer::from_fn(W, H, |u, v| {
        Luma([if (u, v) == (0, 0) {
            0
        } else {
            1000 + 100 * i as u16 + (u + 8 * v) as u16
        }])
    })
}

/// A TUM folder with `W`×`H` images at the given stamps and a calibration.yaml.
struct Folder {
    dir: tempfile::TempDir,
}

impl Folder {
    fn new(rgb_stamps: &[f64], depth_stamps: &[f64]) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        std::fs::create_dir(root.join("rgb")).unwrap();
        std::fs::create_dir(root.join("depth")).unwrap();
        let mut rgb = String::from("# color images\n# timestamp filename\n");
        for (i, s) in rgb_stamps.iter().enumerate() {
            color_of(i)
                .save(root.join(format!("rgb/{s:.6}.png")))
                .unwrap();
            rgb.push_str(&format!("{s:.6} rgb/{s:.6}.png\n"));
        }
        let mut depth = String::from("# depth maps\n");
        for (i, s) in depth_stamps.iter().enumerate() {
            depth_of(i)
                .save(root.join(format!("depth/{s:.6}.png")))
                .unwrap();
            depth.push_str(&format!("{s:.6} depth/{s:.6}.png\n"));
        }
        std::fs::write(root.join("rgb.txt"), rgb).unwrap();
        std::fs::write(root.join("depth.txt"), depth).unwrap();
        let f = Self { dir };
        f.calibration(&format!(
            "width: {W}\nheight: {H}\nfx: 10\nfy: 10\ncx: 3.5\ncy: 2.5\ndepth_scale: 1000\nfps: 30\n"
        ));
        f
    }
    /// `n` ≤ 3 frames at 30 Hz from 10 s, color and depth on the same clock.
    fn simple(n: usize) -> Self {
        Self::new(&STAMPS[..n], &STAMPS[..n])
    }
    fn path(&self) -> &Path {
        self.dir.path()
    }
    fn file(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
    fn calibration(&self, text: &str) {
        std::fs::write(self.file("calibration.yaml"), text).unwrap();
    }
    /// The image file frame `i` reads, from the list file.
    fn listed(&self, list: &str, i: usize) -> PathBuf {
        let text = std::fs::read_to_string(self.file(list)).unwrap();
        let line = text.lines().filter(|l| !l.starts_with('#')).nth(i).unwrap();
        self.file(line.split_whitespace().nth(1).unwrap())
    }
    fn open(&self) -> Result<TumSource, SourceError> {
        TumSource::open(self.path(), &TumOptions::default())
    }
}

fn err_text<T>(r: Result<T, SourceError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn frames_hold_the_exact_pixels_written() {
    let f = Folder::simple(3);
    let mut src = f.open().unwrap();
    assert_eq!(src.intrinsics().fx, 10.0);
    assert_eq!(src.camera().depth_scale, 1000.0);
    for i in 0..3 {
        let frame = src.next_frame().unwrap().unwrap();
        let want = color_of(i);
        for (u, v, px) in want.enumerate_pixels() {
            assert_eq!(*frame.color.get(u, v), px.0);
        }
        let raw = depth_of(i);
        for (u, v, px) in raw.enumerate_pixels() {
            let z = *frame.depth.get(u, v);
            match px.0[0] {
                0 => assert!(z.is_nan()),
                d => assert_eq!(z, d as f32 / 1000.0),
            }
        }
        assert!(frame.ground_truth.is_none());
    }
    assert!(src.next_frame().unwrap().is_none());
}

#[test]
fn jittered_stamps_and_a_missing_depth_frame() {
    // Depth runs a few ms off the color clock; the depth of color frame 2 was never written.
    let f = Folder::new(
        &[1.0, 1.0333, 1.0667, 1.1, 1.1333],
        &[1.004, 1.0291, 1.1072, 1.1401],
    );
    let mut src = f.open().unwrap();
    assert_eq!(src.len_hint(), Some(4));
    let want = [(1.0, 0), (1.0333, 1), (1.1, 2), (1.1333, 3)];
    for (stamp, depth_index) in want {
        let frame = src.next_frame().unwrap().unwrap();
        assert_eq!(frame.stamp.secs_f64(), stamp);
        let expected = (1000 + 100 * depth_index + 1) as f32 / 1000.0;
        assert_eq!(*frame.depth.get(1, 0), expected, "frame at {stamp}");
    }
    // A 5 ms tolerance keeps the first two pairs (4.0 and 4.2 ms apart), not the last (7.2, 6.8 ms).
    let tight = TumOptions {
        association_tolerance_s: 0.005,
        ..TumOptions::default()
    };
    let src = TumSource::open(f.path(), &tight).unwrap();
    let stamps: Vec<f64> = src.pairs().iter().map(|p| p.rgb.stamp.secs_f64()).collect();
    assert_eq!(stamps, vec![1.0, 1.0333]);
}

#[test]
fn associations_txt_wins_over_the_lists() {
    // rgb.txt is gone and associations.txt pairs color 0 with depth 2: only the latter counts.
    let f = Folder::simple(3);
    std::fs::remove_file(f.file("rgb.txt")).unwrap();
    std::fs::write(
        f.file("associations.txt"),
        "# rgb depth\n10.000000 rgb/10.000000.png 10.066667 depth/10.066667.png\n",
    )
    .unwrap();
    let src = f.open().unwrap();
    assert_eq!(src.pairs().len(), 1);
    let frame = src.read_frame(0).unwrap().unwrap();
    assert_eq!(frame.stamp.secs_f64(), 10.0);
    assert_eq!(*frame.depth.get(1, 0), (1000 + 200 + 1) as f32 / 1000.0);
}

#[test]
fn ground_truth_poses_attach_by_stamp() {
    let f = Folder::simple(2);
    std::fs::write(
        f.file("groundtruth.txt"),
        "# timestamp tx ty tz qx qy qz qw\n9.99 0 0 0 0 0 0 1\n10.01 2 0 0 0 0 0 1\n",
    )
    .unwrap();
    let src = f.open().unwrap();
    let gt0 = src.read_frame(0).unwrap().unwrap().ground_truth.unwrap();
    assert!(
        (gt0.t_world_camera.translation.x - 1.0).abs() < 1e-9,
        "interpolated halfway"
    );
    assert!(gt0.light.is_none());
    // Frame 1 (10.0333) is 23 ms from the last pose: beyond the 20 ms tolerance.
    assert!(src.read_frame(1).unwrap().unwrap().ground_truth.is_none());
}

#[test]
fn missing_folder() {
    let msg = err_text(TumSource::open(
        Path::new("/nonexistent/tum/fr1_xyz"),
        &TumOptions::default(),
    ));
    assert!(
        msg.contains("/nonexistent/tum/fr1_xyz") && msg.contains("sensor.path"),
        "{msg}"
    );
}

#[test]
fn missing_rgb_txt() {
    let f = Folder::simple(1);
    std::fs::remove_file(f.file("rgb.txt")).unwrap();
    let msg = err_text(f.open());
    assert!(
        msg.contains(&f.file("rgb.txt").display().to_string()),
        "{msg}"
    );
    assert!(
        msg.contains("rgb.txt and depth.txt (or associations.txt)"),
        "{msg}"
    );
}

#[test]
fn a_corrupt_png_skips_one_frame() {
    let f = Folder::simple(3);
    let bad = f.listed("rgb.txt", 1);
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let mut src = f.open().unwrap();
    assert!(src.next_frame().unwrap().is_some());
    let msg = err_text(src.next_frame());
    assert!(
        msg.contains(&bad.display().to_string()) && msg.contains("damaged"),
        "{msg}"
    );
    // The source moved past the bad frame.
    assert_eq!(
        src.next_frame().unwrap().unwrap().stamp.secs_f64(),
        STAMPS[2]
    );
}

#[test]
fn a_missing_png_names_the_file() {
    let f = Folder::simple(2);
    let gone = f.listed("depth.txt", 0);
    std::fs::remove_file(&gone).unwrap();
    let msg = err_text(f.open().unwrap().read_frame(0));
    assert!(
        msg.contains(&gone.display().to_string()) && msg.contains("folder is complete"),
        "{msg}"
    );
}

#[test]
fn an_eight_bit_depth_png() {
    let f = Folder::simple(1);
    let depth = f.listed("depth.txt", 0);
    GrayImage::from_pixel(W, H, Luma([200]))
        .save(&depth)
        .unwrap();
    let msg = err_text(f.open().unwrap().read_frame(0));
    assert!(msg.contains(&depth.display().to_string()), "{msg}");
    assert!(
        msg.contains("is 8-bit gray") && msg.contains("re-save it as 16-bit grayscale"),
        "{msg}"
    );
}

#[test]
fn wrong_image_size_vs_calibration() {
    let f = Folder::simple(1);
    f.calibration("width: 640\nheight: 480\nfx: 525\nfy: 525\ncx: 319.5\ncy: 239.5\n");
    let msg = err_text(f.open().unwrap().read_frame(0));
    assert!(
        msg.contains(&f.listed("rgb.txt", 0).display().to_string()),
        "{msg}"
    );
    assert!(
        msg.contains("is 8x6 but the camera") && msg.contains("is 640x480"),
        "{msg}"
    );
    assert!(
        msg.contains("calibration.yaml") && msg.contains("fix width/height"),
        "{msg}"
    );
}

#[test]
fn nan_producing_calibrations() {
    let f = Folder::simple(1);
    let calib = f.file("calibration.yaml").display().to_string();
    for (text, says) in [
        (
            "width: 8\nheight: 6\nfx: .nan\nfy: 10\ncx: 3.5\ncy: 2.5\n",
            "fx = NaN",
        ),
        (
            "width: 8\nheight: 6\nfx: 10\nfy: 0\ncx: 3.5\ncy: 2.5\n",
            "fy = 0",
        ),
        (
            "width: 8\nheight: 6\nfx: 10\nfy: 10\ncx: .inf\ncy: 2.5\n",
            "cx = inf",
        ),
        (
            "width: 0\nheight: 6\nfx: 10\nfy: 10\ncx: 3.5\ncy: 2.5\n",
            "0x6 is empty",
        ),
        (
            "width: 8\nheight: 6\nfx: 10\nfy: 10\ncx: 3.5\ncy: 2.5\ndepth_scale: 0\n",
            "depth_scale = 0",
        ),
        (
            "width: 8\nheight: 6\nfx: 10\nfy: 10\ncx: 3.5\ncy: 2.5\ndistortion: [0, .nan, 0, 0, 0]\n",
            "distortion holds NaN",
        ),
        (
            "width: 8\nheight: 6\nfx: 10\nfy: 10\ncy: 2.5\n",
            "missing field `cx`",
        ),
        (
            "width: 8\nheight: 6\nfx: ten\nfy: 10\ncx: 3.5\ncy: 2.5\n",
            "key `fx`",
        ),
    ] {
        f.calibration(text);
        let msg = err_text(f.open());
        assert!(msg.contains(&calib) && msg.contains(says), "{says}: {msg}");
        assert!(msg.contains("fix the key there"), "{msg}");
    }
}

#[test]
fn a_misspelt_calibration_key_is_refused() {
    // `depthscale` instead of `depth_scale`: read as the TUM default 5000, the depth would be
    // five times too short.
    let f = Folder::simple(1);
    f.calibration(
        "width: 8\nheight: 6\nfx: 10\nfy: 10\ncx: 3.5\ncy: 2.5\ndepthscale: 1000\nfps: 30\n",
    );
    let msg = err_text(f.open());
    let calib = f.file("calibration.yaml").display().to_string();
    assert!(
        msg.starts_with(&format!(
            "calibration {calib}: unknown key `depthscale` (did you mean depth_scale?)"
        )),
        "{msg}"
    );
    assert!(
        msg.contains("the keys are width height fx fy cx cy depth_scale distortion (the camera)"),
        "{msg}"
    );
    assert!(msg.contains("fix the key there"), "{msg}");
}

/// The stamp, color index (blue channel) and depth index of every frame `src` plays.
fn played(src: &mut TumSource) -> Vec<(f64, u8, u16)> {
    let mut out = Vec::new();
    while let Some(frame) = src.next_frame().unwrap() {
        let depth = (*frame.depth.get(1, 0) * 1000.0).round() as u16;
        out.push((
            frame.stamp.secs_f64(),
            frame.color.get(0, 0)[2],
            (depth - 1001) / 100,
        ));
    }
    out
}

/// The list file `name` with its image lines in reverse order.
fn reverse_lines(f: &Folder, name: &str) {
    let text = std::fs::read_to_string(f.file(name)).unwrap();
    let mut lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    lines.reverse();
    std::fs::write(f.file(name), lines.join("\n") + "\n").unwrap();
}

#[test]
fn unsorted_lists_play_in_stamp_order() {
    let all = vec![(STAMPS[0], 0, 0), (STAMPS[1], 1, 1), (STAMPS[2], 2, 2)];
    let f = Folder::simple(3);
    reverse_lines(&f, "rgb.txt");
    assert_eq!(played(&mut f.open().unwrap()), all);
    reverse_lines(&f, "depth.txt");
    assert_eq!(played(&mut f.open().unwrap()), all);
    let assoc: String = (0..3)
        .rev()
        .map(|i| format!("{0:.6} rgb/{0:.6}.png {0:.6} depth/{0:.6}.png\n", STAMPS[i]))
        .collect();
    std::fs::write(f.file("associations.txt"), assoc).unwrap();
    assert_eq!(played(&mut f.open().unwrap()), all);
}

#[test]
fn a_repeated_stamp_is_refused_naming_both_lines() {
    let f = Folder::simple(3);
    let rgb = f.file("rgb.txt");
    // Lines 3–5 hold the images; line 6 gives image 2 the stamp of image 0 (line 3).
    let text = std::fs::read_to_string(&rgb).unwrap() + "10.000000 rgb/10.066667.png\n";
    std::fs::write(&rgb, text).unwrap();
    let msg = err_text(f.open());
    let name = rgb.display();
    assert!(
        msg.starts_with(&format!(
            "{name}:6: stamp 10.000000 repeats the stamp of {name}:3; "
        )),
        "{msg}"
    );
    assert!(
        msg.contains("delete the line that names the wrong image"),
        "{msg}"
    );
}

#[test]
fn list_paths_outside_the_folder_are_refused_unless_allowed() {
    let f = Folder::simple(2);
    let elsewhere = tempfile::tempdir().unwrap();
    let outside = elsewhere.path().join("x.png");
    color_of(7).save(&outside).unwrap();
    let (rgb, depth) = (f.file("rgb.txt"), f.file("depth.txt"));
    let (rgb_list, depth_list) = (
        std::fs::read_to_string(&rgb).unwrap(),
        std::fs::read_to_string(&depth).unwrap(),
    );
    let with_outside =
        |bad: &str| format!("# color\n10.000000 rgb/10.000000.png\n10.033333 {bad}\n");
    for bad in [
        "../../outside/x.png",
        "/etc/passwd",
        outside.to_str().unwrap(),
    ] {
        std::fs::write(&rgb, with_outside(bad)).unwrap();
        let msg = err_text(f.open());
        let want = format!(
            "{}:3: image path `{bad}` leaves the dataset folder; ",
            rgb.display()
        );
        assert!(msg.starts_with(&want), "{msg}");
        assert!(msg.contains("`sensor.allow_outside_paths: true`"), "{msg}");
    }
    std::fs::write(&rgb, rgb_list).unwrap();
    std::fs::write(&depth, "10.000000 depth/../../../etc/passwd\n").unwrap();
    let msg = err_text(f.open());
    let want = format!(
        "{}:1: image path `depth/../../../etc/passwd` leaves",
        depth.display()
    );
    assert!(msg.starts_with(&want), "{msg}");

    // Allowed, the absolute path is read: frame 1 is the image outside the folder.
    std::fs::write(&depth, depth_list).unwrap();
    std::fs::write(&rgb, with_outside(outside.to_str().unwrap())).unwrap();
    let cfg = SensorConfig {
        path: Some(f.path().to_owned()),
        allow_outside_paths: true,
        ..SensorConfig::default()
    };
    let mut src = open_source(&cfg).unwrap();
    assert_eq!(src.next_frame().unwrap().unwrap().color.get(0, 0)[2], 0);
    assert_eq!(src.next_frame().unwrap().unwrap().color.get(0, 0)[2], 7);
}

#[test]
fn empty_lists_and_unpairable_stamps() {
    let f = Folder::new(&[1.0, 2.0], &[1.5, 2.5]);
    let msg = err_text(f.open());
    assert!(
        msg.contains("within 0.02 s") && msg.contains("association_tolerance_s"),
        "{msg}"
    );
    std::fs::write(f.file("depth.txt"), "# nothing\n").unwrap();
    let msg = err_text(f.open());
    assert!(
        msg.contains("depth.txt") && msg.contains("names no images"),
        "{msg}"
    );
}

#[test]
fn open_source_plays_a_folder_and_loops() {
    let f = Folder::simple(2);
    let cfg = SensorConfig {
        path: Some(f.path().to_owned()),
        ..SensorConfig::default()
    };
    let mut src = open_source(&cfg).unwrap();
    assert_eq!(src.intrinsics().width, W);
    assert_eq!(src.distortion(), [0.0; 5]);
    let mut stamps = Vec::new();
    for _ in 0..2 {
        while let Some(frame) = src.next_frame().unwrap() {
            stamps.push(frame.stamp.secs_f64());
        }
        src.rewind().unwrap();
    }
    assert_eq!(stamps, vec![STAMPS[0], STAMPS[1], STAMPS[0], STAMPS[1]]);
}
