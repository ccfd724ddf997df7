//! .oni recordings written by our own writer, read back by the pure-Rust reader and by OpenNI2's
//! file driver: exact pixels and stamps, the two readers frame for frame equal, a cut file ends
//! in one clear error after the frames before the cut; a device URI OpenNI2 does not know. The
//! OpenNI2 parts run with the `openni2` feature (the default) and open and close several file
//! players one after another in this process, which is what crashed this binary inside
//! libOniFile before `OpenNi2Source` tore players down only once their thread was parked
//! (`OpenNi2Source::open_recording`). The `Dummy` device's smoke test is in
//! `oni_dummy.rs`, a process of its own.
use arlight_core::{ColorImage, DepthImage, Intrinsics, Stamp};
use arlight_sensor::oni::record;
#[cfg(feature = "openni2")]
use arlight_sensor::OpenNi2Source;
use arlight_sensor::{
    open_source, ColorCodec, DepthCodec, FrameSource, OniReaderKind, OniWriter, OniWriterOptions,
    RgbdFrame, RustOniSource, SensorConfig, SourceKind,
};
use std::path::{Path, PathBuf};

/// OpenNI2 is one context per process; its tests take turns.
#[cfg(feature = "openni2")]
static OPENNI2: std::sync::Mutex<()> = std::sync::Mutex::new(());

const W: u32 = 32;
const H: u32 = 24;
const FRAMES: usize = 5;

fn camera() -> Intrinsics {
    Intrinsics {
        width: W,
        height: H,
        fx: 28.5,
        fy: 29.25,
        cx: 15.5,
        cy: 11.75,
    }
}

/// Frame `i`: depth in whole millimetres (a ramp, a far block, a hole row), color a gradient;
/// stamps 33 333 µs apart from a Unix-like origin, so every value is exact in the file.
fn frame(i: usize) -> RgbdFrame {
    let mm: Vec<u16> = (0..W * H)
        .map(|p| {
            let (u, v) = (p % W, p / W);
            match v {
                0 => 0,
                5..=8 if u > 20 => 9000 + i as u16,
                // Planes of repeated values, as real depth has (what 16zT compresses).
                _ => 800 + 4 * (v / 3) as u16 + (u / 8) as u16 + i as u16,
            }
        })
        .collect();
    let color = ColorImage::from_fn(W, H, |u, v| [(u * 8) as u8, (v * 10) as u8, (i * 40) as u8]);
    RgbdFrame {
        stamp: Stamp::from_nanos((1_305_031_102_175_304 + 33_333 * i as i64) * 1000),
        color,
        depth: DepthImage::from_u16(W, H, &mm, 1000.0).unwrap(),
        ground_truth: None,
    }
}

fn write(path: &Path, codec: DepthCodec, finish: bool) {
    write_with(path, codec, ColorCodec::Uncompressed, finish)
}

fn write_with(path: &Path, codec: DepthCodec, color_codec: ColorCodec, finish: bool) {
    let opts = OniWriterOptions {
        fps: 30,
        depth_codec: codec,
        color_codec,
    };
    let mut w = OniWriter::create(path, camera(), opts).unwrap();
    for i in 0..FRAMES {
        w.write_frame(&frame(i)).unwrap();
    }
    if finish {
        assert_eq!(w.finish().unwrap(), FRAMES as u32);
    }
}

/// Everything until the end; errors are collected, as the node logs and skips them.
fn drain(source: &mut dyn FrameSource) -> (Vec<RgbdFrame>, Vec<String>) {
    let (mut frames, mut errors) = (Vec::new(), Vec::new());
    for _ in 0..100 {
        match source.next_frame() {
            Ok(Some(f)) => frames.push(f),
            Ok(None) => return (frames, errors),
            Err(e) => errors.push(e.to_string()),
        }
    }
    panic!("source never ended");
}

/// Exact equality of stamps, color bytes and depth millimetres (NaN holes compare as 0).
fn assert_same(got: &RgbdFrame, want: &RgbdFrame, what: &str) {
    assert_eq!(got.stamp, want.stamp, "{what}: stamp");
    assert_eq!(got.color.as_slice(), want.color.as_slice(), "{what}: color");
    assert_eq!(
        got.depth.to_u16(1000.0),
        want.depth.to_u16(1000.0),
        "{what}: depth"
    );
    assert_eq!(
        got.depth.valid_count(),
        want.depth.valid_count(),
        "{what}: holes"
    );
}

#[cfg(feature = "openni2")]
fn openni2_player(path: &Path) -> OpenNi2Source {
    OpenNi2Source::open_recording(path, None)
        .unwrap_or_else(|e| panic!("OpenNI2 cannot play {}: {e}", path.display()))
}

#[test]
fn rust_reader_returns_exact_pixels_and_stamps() {
    let dir = tempfile::tempdir().unwrap();
    for codec in [DepthCodec::Uncompressed, DepthCodec::Z16T] {
        let path = dir.path().join(format!("{codec:?}.oni"));
        write(&path, codec, true);
        let mut src = RustOniSource::open(&path, None).unwrap();
        assert_eq!(
            src.intrinsics(),
            camera(),
            "our intrinsics record survives exactly"
        );
        assert_eq!(src.len_hint(), Some(FRAMES));
        let (frames, errors) = drain(&mut src);
        assert!(errors.is_empty(), "{errors:?}");
        assert_eq!(frames.len(), FRAMES);
        for (i, f) in frames.iter().enumerate() {
            assert_same(f, &frame(i), &format!("{codec:?} frame {i}"));
        }
        src.rewind().unwrap();
        assert_same(
            &src.next_frame().unwrap().unwrap(),
            &frame(0),
            "after rewind",
        );
    }
    let raw = std::fs::metadata(dir.path().join("Uncompressed.oni"))
        .unwrap()
        .len();
    let z = std::fs::metadata(dir.path().join("Z16T.oni"))
        .unwrap()
        .len();
    println!("{FRAMES} frames {W}x{H}: uncompressed {raw} bytes, 16zT depth {z} bytes");
    assert!(z < raw);
}

#[cfg(feature = "openni2")]
#[test]
fn openni2_plays_our_files_frame_exact_and_equal_to_the_rust_reader() {
    let _turn = OPENNI2.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    for codec in [DepthCodec::Uncompressed, DepthCodec::Z16T] {
        let path = dir.path().join(format!("{codec:?}.oni"));
        write(&path, codec, true);
        let mut player = openni2_player(&path);
        assert_eq!(player.len_hint(), Some(FRAMES), "OpenNI2 counts the frames");
        let (theirs, errors) = drain(&mut player);
        assert!(errors.is_empty(), "{codec:?}: {errors:?}");
        let (ours, _) = drain(&mut RustOniSource::open(&path, None).unwrap());
        assert_eq!(
            theirs.len(),
            FRAMES,
            "{codec:?}: OpenNI2 delivered every frame"
        );
        for (i, (a, b)) in theirs.iter().zip(&ours).enumerate() {
            assert_same(a, &frame(i), &format!("OpenNI2 {codec:?} frame {i}"));
            assert_same(a, b, &format!("readers agree on {codec:?} frame {i}"));
        }
        player.rewind().unwrap();
        assert_same(
            &player.next_frame().unwrap().unwrap(),
            &frame(0),
            "OpenNI2 after rewind",
        );
    }
}

/// Cuts a finished file in the middle of frame 3's color image.
fn cut_copy(dir: &Path) -> PathBuf {
    let full = dir.join("full.oni");
    write(&full, DepthCodec::Uncompressed, true);
    let bytes = std::fs::read(&full).unwrap();
    let per_frame = (W * H * 5) as usize + 2 * 40; // depth + color payloads and two record headers
    let cut_at = bytes.len() - 28 - (FRAMES - 3) * per_frame - per_frame / 2;
    let cut = dir.join("cut.oni");
    std::fs::write(&cut, &bytes[..cut_at]).unwrap();
    cut
}

#[test]
fn a_cut_file_delivers_the_frames_before_the_cut_then_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let cut = cut_copy(dir.path());
    let (frames, errors) = drain(&mut RustOniSource::open(&cut, None).unwrap());
    assert_eq!(
        frames.len(),
        2,
        "frames 0 and 1 are whole; frame 2's color is cut"
    );
    for (i, f) in frames.iter().enumerate() {
        assert_same(f, &frame(i), &format!("frame {i} before the cut"));
    }
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        errors[0].contains("cut.oni")
            && errors[0].contains("damaged at byte")
            && errors[0].contains("cut short"),
        "{}",
        errors[0]
    );

    // A writer that died before `finish` leaves no end record and unknown counts.
    let unfinished = dir.path().join("unfinished.oni");
    write(&unfinished, DepthCodec::Z16T, false);
    let mut src = RustOniSource::open(&unfinished, None).unwrap();
    assert_eq!(src.len_hint(), None);
    let (frames, errors) = drain(&mut src);
    assert_eq!(frames.len(), FRAMES);
    assert!(
        errors.len() == 1 && errors[0].contains("without an end record"),
        "{errors:?}"
    );

    // Not asked of OpenNI2's own player: on a cut file it can deliver the frames before the
    // damage and then crash the process, because at the damage its file driver's thread spins
    // through its unlocked stream list until the device closes, so destroying the streams races
    // with it whatever the order. docs/parameters.md says to play damaged recordings with
    // `oni_reader: rust`.
}

/// A record whose size field is damaged (4 GB claimed) ends the file with one error after the
/// frames before it, without trying to allocate what it claims.
#[test]
fn a_damaged_record_size_is_an_error_not_an_allocation() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.oni");
    write(&full, DepthCodec::Uncompressed, true);
    let mut bytes = std::fs::read(&full).unwrap();
    let per_frame = (W * H * 5) as usize + 2 * 40;
    let frame2 = bytes.len() - 28 - (FRAMES - 2) * per_frame;
    assert_eq!(
        &bytes[frame2..frame2 + 4],
        b"NIR\0",
        "frame 2's depth record"
    );
    bytes[frame2 + 16..frame2 + 20].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
    let bad = dir.path().join("bad_size.oni");
    std::fs::write(&bad, &bytes).unwrap();
    let (frames, errors) = drain(&mut RustOniSource::open(&bad, None).unwrap());
    assert_eq!(frames.len(), 2);
    assert!(
        errors.len() == 1 && errors[0].contains(&format!("byte {frame2}")),
        "{errors:?}"
    );
}

#[test]
fn not_an_oni_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notes.oni");
    std::fs::write(
        &path,
        b"PNG? no, just text that is long enough to hold a header",
    )
    .unwrap();
    let err = RustOniSource::open(&path, None).err().unwrap().to_string();
    assert!(
        err.contains("notes.oni") && err.contains("not an .oni recording"),
        "{err}"
    );
    let err = RustOniSource::open(&dir.path().join("absent.oni"), None)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("absent.oni"), "{err}");
}

/// A TUM-like folder (depth_scale 1000, so millimetres are exact) recorded to .oni plays back
/// equal to the folder, through `open_source` with either reader.
#[test]
fn a_tum_folder_recorded_to_oni_plays_back_equal() {
    let dir = tempfile::tempdir().unwrap();
    let tum = dir.path().join("tum");
    std::fs::create_dir_all(tum.join("rgb")).unwrap();
    std::fs::create_dir_all(tum.join("depth")).unwrap();
    let (mut rgb, mut depth) = (String::new(), String::new());
    for i in 0..3 {
        let s = 10.0 + i as f64 / 30.0;
        let f = frame(i);
        let bytes: Vec<u8> = f.color.as_slice().iter().flatten().copied().collect();
        image::RgbImage::from_raw(W, H, bytes)
            .unwrap()
            .save(tum.join(format!("rgb/{s:.6}.png")))
            .unwrap();
        let mm = f.depth.to_u16(1000.0);
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(W, H, mm)
            .unwrap()
            .save(tum.join(format!("depth/{s:.6}.png")))
            .unwrap();
        rgb.push_str(&format!("{s:.6} rgb/{s:.6}.png\n"));
        depth.push_str(&format!("{s:.6} depth/{s:.6}.png\n"));
    }
    std::fs::write(tum.join("rgb.txt"), rgb).unwrap();
    std::fs::write(tum.join("depth.txt"), depth).unwrap();
    let k = camera();
    std::fs::write(
        tum.join("calibration.yaml"),
        format!(
            "width: {W}\nheight: {H}\nfx: {}\nfy: {}\ncx: {}\ncy: {}\ndepth_scale: 1000\n",
            k.fx, k.fy, k.cx, k.cy
        ),
    )
    .unwrap();
    let tum_cfg = SensorConfig {
        source: SourceKind::Tum,
        path: Some(tum.clone()),
        ..Default::default()
    };
    let (want, _) = drain(open_source(&tum_cfg).unwrap().as_mut());
    assert_eq!(want.len(), 3);
    let oni = dir.path().join("tum.oni");
    let n = record(
        open_source(&tum_cfg).unwrap().as_mut(),
        &oni,
        OniWriterOptions::default(),
    )
    .unwrap();
    assert_eq!(n, 3);
    #[cfg(feature = "openni2")]
    let _turn = OPENNI2.lock().unwrap_or_else(|p| p.into_inner());
    let mut readers = vec![OniReaderKind::Rust, OniReaderKind::Auto];
    if cfg!(feature = "openni2") {
        readers.push(OniReaderKind::Openni2);
    }
    for reader in readers {
        let cfg = SensorConfig {
            source: SourceKind::Oni,
            path: Some(oni.clone()),
            oni_reader: reader,
            ..Default::default()
        };
        let mut src = open_source(&cfg).unwrap();
        assert_eq!(src.intrinsics(), k, "{reader:?}");
        let (got, errors) = drain(src.as_mut());
        assert!(errors.is_empty(), "{reader:?}: {errors:?}");
        assert_eq!(got.len(), 3, "{reader:?}");
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            assert_same(a, b, &format!("{reader:?} frame {i}"));
        }
    }
}

#[cfg(feature = "openni2")]
#[test]
fn unknown_device_uri_is_named_with_the_devices_present() {
    let _turn = OPENNI2.lock().unwrap_or_else(|p| p.into_inner());
    let cfg = SensorConfig {
        source: SourceKind::Openni2,
        path: Some(PathBuf::from("1d27/0601@9/99")),
        ..Default::default()
    };
    let err = open_source(&cfg).err().unwrap().to_string();
    assert!(
        err.contains("1d27/0601@9/99") && err.contains("devices present") && err.contains("Dummy"),
        "{err}"
    );
}

/// Largest difference of any color channel between two frames.
#[cfg(feature = "openni2")]
fn max_color_diff(a: &RgbdFrame, b: &RgbdFrame) -> u8 {
    let pairs = a.color.as_slice().iter().zip(b.color.as_slice());
    pairs
        .flat_map(|(p, q)| (0..3).map(move |c| p[c].abs_diff(q[c])))
        .max()
        .unwrap_or(0)
}

/// JPEG color (what OpenNI2's recorder writes when lossy compression is allowed): the Rust
/// reader decodes it near the original, and OpenNI2's libjpeg decodes it near the Rust reader;
/// depth and stamps stay exact.
#[cfg(feature = "openni2")]
#[test]
fn jpeg_color_decodes_in_both_readers() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("jpeg.oni");
    write_with(&path, DepthCodec::Z16T, ColorCodec::Jpeg(95), true);
    let (ours, errors) = drain(&mut RustOniSource::open(&path, None).unwrap());
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(ours.len(), FRAMES);
    let _turn = OPENNI2.lock().unwrap_or_else(|p| p.into_inner());
    let (theirs, errors) = drain(&mut openni2_player(&path));
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(theirs.len(), FRAMES);
    let (mut to_original, mut between) = (0, 0);
    for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
        let want = frame(i);
        assert_eq!((a.stamp, b.stamp), (want.stamp, want.stamp));
        assert_eq!(a.depth.to_u16(1000.0), want.depth.to_u16(1000.0));
        assert_eq!(b.depth.to_u16(1000.0), want.depth.to_u16(1000.0));
        to_original = to_original.max(max_color_diff(a, &want));
        between = between.max(max_color_diff(a, b));
    }
    println!("JPEG q95: Rust reader vs original ≤ {to_original} codes, Rust reader vs OpenNI2 ≤ {between} codes");
    assert!(
        to_original <= 12,
        "JPEG q95 stays near the original: {to_original}"
    );
    // Measured 3: libjpeg and zune-jpeg upsample chroma slightly differently.
    assert!(
        between <= 4,
        "the two JPEG decoders agree within a few codes: {between}"
    );
}

/// A build without OpenNI2 says so where OpenNI2 is asked for, and `auto` plays .oni files with
/// the Rust reader (covered by the TUM test above).
#[cfg(not(feature = "openni2"))]
#[test]
fn a_build_without_openni2_refuses_it_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.oni");
    write(&path, DepthCodec::Uncompressed, true);
    for (source, reader) in [
        (SourceKind::Openni2, OniReaderKind::Auto),
        (SourceKind::Oni, OniReaderKind::Openni2),
    ] {
        let cfg = SensorConfig {
            source,
            path: Some(path.clone()),
            oni_reader: reader,
            ..Default::default()
        };
        let err = open_source(&cfg).err().unwrap().to_string();
        assert!(
            err.contains("built without OpenNI2") && err.contains("oni_reader: rust"),
            "{err}"
        );
    }
}
