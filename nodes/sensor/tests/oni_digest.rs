//! The side-car SHA-256 of .oni recordings: the writer leaves it, opening verifies it.
use arlight_core::{ColorImage, DepthImage, Intrinsics, Stamp};
use arlight_sensor::{
    open_source, OniReaderKind, OniWriter, OniWriterOptions, RgbdFrame, SensorConfig, SourceKind,
};
use std::path::Path;

/// Three 8×6 frames, uncompressed, finished (which writes the digest).
fn write_small(path: &Path) {
    let camera = Intrinsics {
        width: 8,
        height: 6,
        fx: 7.0,
        fy: 7.0,
        cx: 3.5,
        cy: 2.5,
    };
    let mut w = OniWriter::create(path, camera, OniWriterOptions::default()).unwrap();
    for i in 0..3u16 {
        let mm: Vec<u16> = (0..48).map(|p| 800 + p + i).collect();
        w.write_frame(&RgbdFrame {
            stamp: Stamp::from_nanos(1_000_000_000 + i64::from(i) * 33_333_000),
            color: ColorImage::from_fn(8, 6, |u, v| [(u * 30) as u8, (v * 40) as u8, i as u8]),
            depth: DepthImage::from_u16(8, 6, &mm, 1000.0).unwrap(),
            ground_truth: None,
        })
        .unwrap();
    }
    w.finish().unwrap();
}

/// The writer leaves `FILE.oni.sha256` in sha256sum's format, and opening a recording verifies
/// it for either reader: one flipped byte in an image (which would otherwise play as a wrong
/// pixel) is refused naming the file; a recording without a digest plays unverified.
#[test]
fn the_side_car_digest_catches_a_flipped_byte() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.oni");
    write_small(&full);
    let side = arlight_sensor::oni::digest::sidecar(&full);
    let text = std::fs::read_to_string(&side).unwrap();
    assert!(
        text.len() == 64 + 2 + "full.oni\n".len() && text.ends_with("  full.oni\n"),
        "{text}"
    );
    if let Ok(out) = std::process::Command::new("sha256sum")
        .arg("-c")
        .arg(&side)
        .current_dir(dir.path())
        .output()
    {
        assert!(
            out.status.success(),
            "sha256sum -c: {}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
    let open = |reader| {
        let cfg = SensorConfig {
            source: SourceKind::Oni,
            path: Some(full.clone()),
            oni_reader: reader,
            ..SensorConfig::default()
        };
        open_source(&cfg).map(|_| ()).map_err(|e| e.to_string())
    };
    assert_eq!(open(OniReaderKind::Rust), Ok(()));
    let mut bytes = std::fs::read(&full).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x10;
    std::fs::write(&full, &bytes).unwrap();
    for reader in [OniReaderKind::Rust, OniReaderKind::Auto] {
        let err = open(reader).unwrap_err();
        assert!(
            err.contains("full.oni") && err.contains("damaged or changed after recording"),
            "{err}"
        );
    }
    std::fs::write(&side, "not a digest\n").unwrap();
    let err = open(OniReaderKind::Rust).unwrap_err();
    assert!(
        err.contains("full.oni.sha256") && err.contains("sha256sum line"),
        "{err}"
    );
    std::fs::remove_file(&side).unwrap();
    assert_eq!(
        open(OniReaderKind::Rust),
        Ok(()),
        "no digest: played unverified"
    );
}
