//! Small recordings for the unit tests, written by our own writer.
use crate::frame::RgbdFrame;
use crate::oni::{ColorCodec, DepthCodec, OniWriter, OniWriterOptions};
use arlight_core::{ColorImage, DepthImage, Intrinsics, Stamp};
use std::path::Path;

/// Writes `frames` frames of 16×12 to `path` and returns them: depth a ramp that moves by 1 mm
/// a frame, color a gradient whose blue channel counts frames, stamps 1/30 s apart.
pub fn write_small(
    path: &Path,
    depth_codec: DepthCodec,
    color_codec: ColorCodec,
    frames: u16,
) -> Vec<RgbdFrame> {
    let (w, h) = (16, 12);
    let camera = Intrinsics {
        width: w,
        height: h,
        fx: 14.0,
        fy: 14.0,
        cx: 7.5,
        cy: 5.5,
    };
    let opts = OniWriterOptions {
        fps: 30,
        depth_codec,
        color_codec,
    };
    let mut writer = OniWriter::create(path, camera, opts).unwrap();
    let written: Vec<RgbdFrame> = (0..frames)
        .map(|i| {
            let mm: Vec<u16> = (0..w * h).map(|p| 700 + (p % w) as u16 + i).collect();
            RgbdFrame {
                // Whole microseconds, as .oni stores them.
                stamp: Stamp::from_nanos(1_000_000_000 + i as i64 * 1_000_000 / 30 * 1000),
                color: ColorImage::from_fn(w, h, |u, v| [(u * 9) as u8, (v * 9) as u8, i as u8]),
                depth: DepthImage::from_u16(w, h, &mm, 1000.0).unwrap(),
                ground_truth: None,
            }
        })
        .collect();
    for f in &written {
        writer.write_frame(f).unwrap();
    }
    writer.finish().unwrap();
    written
}
