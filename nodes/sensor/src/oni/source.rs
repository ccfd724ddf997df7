//! [`RustOniSource`]: an .oni recording played by [`OniReader`], as a [`FrameSource`], from its
//! first frame or from `start_frame`.
use crate::frame::{FrameSource, RgbdFrame};
use crate::oni::{OniError, OniReader};
use crate::SourceError;
use arlight_core::{ColorImage, DepthImage, Intrinsics, Stamp};
use std::path::{Path, PathBuf};

/// An .oni recording played by [`OniReader`], as a [`FrameSource`].
pub struct RustOniSource {
    reader: OniReader,
    camera: Intrinsics,
    /// Frames passed over at open and after each rewind.
    start_frame: usize,
}

impl RustOniSource {
    /// Opens `path`; `camera` overrides what the file says about the camera (needed where it
    /// records no field of view).
    pub fn open(path: &Path, camera: Option<Intrinsics>) -> Result<Self, SourceError> {
        Self::open_at(path, camera, 0)
    }

    /// Like [`RustOniSource::open`], but playback (and every rewind) starts at frame
    /// `start_frame` (0 = the first): the frames before it are passed over without being
    /// decoded. A start at or past the last frame is an error saying how many there are.
    pub fn open_at(
        path: &Path,
        camera: Option<Intrinsics>,
        start_frame: usize,
    ) -> Result<Self, SourceError> {
        let reader = OniReader::open(path)?;
        let camera = camera.or_else(|| reader.color.camera()).ok_or_else(|| OniError::Unsupported {
            path: path.to_path_buf(),
            reason: "the recording has no field of view for its color stream: set `sensor.intrinsics`".into(),
        })?;
        if (camera.width, camera.height) != (reader.color.width, reader.color.height) {
            return Err(OniError::Unsupported {
                path: path.to_path_buf(),
                reason: format!(
                    "`sensor.intrinsics` is {}x{} but the recording is {}x{}: fix width/height",
                    camera.width, camera.height, reader.color.width, reader.color.height
                ),
            }
            .into());
        }
        let mut source = Self {
            reader,
            camera,
            start_frame,
        };
        source.seek_start(path)?;
        Ok(source)
    }

    /// Passes over the frames before `start_frame`.
    fn seek_start(&mut self, path: &Path) -> Result<(), SourceError> {
        let passed = self.reader.skip_pairs(self.start_frame)?;
        let none_left = self.start_frame > 0 && self.reader.frames() == Some(passed as u32);
        if passed < self.start_frame || none_left {
            return Err(OniError::Unsupported {
                path: path.to_path_buf(),
                reason: format!(
                    "`sensor.start_frame` is {} but the recording has {passed} frames (the first is 0)",
                    self.start_frame
                ),
            }
            .into());
        }
        Ok(())
    }
}

/// Turns one decoded pair into the frame the node publishes (depth mm → metres).
pub(crate) fn to_frame(
    camera: &Intrinsics,
    ts_us: u64,
    depth: &[u16],
    color: Vec<[u8; 3]>,
) -> Result<RgbdFrame, SourceError> {
    let (w, h) = (camera.width, camera.height);
    let bad = |e: arlight_core::image::ImageError| SourceError::Decode {
        path: PathBuf::from(".oni"),
        reason: e.to_string(),
    };
    Ok(RgbdFrame {
        stamp: Stamp::from_nanos(ts_us as i64 * 1000),
        color: ColorImage::from_vec(w, h, color).map_err(bad)?,
        depth: DepthImage::from_u16(w, h, depth, 1000.0).map_err(bad)?,
        ground_truth: None,
    })
}

impl FrameSource for RustOniSource {
    fn intrinsics(&self) -> Intrinsics {
        self.camera
    }

    fn next_frame(&mut self) -> Result<Option<RgbdFrame>, SourceError> {
        match self.reader.next_pair()? {
            Some((ts, depth, color)) => to_frame(&self.camera, ts, &depth, color).map(Some),
            None => Ok(None),
        }
    }

    /// Frames of one pass: from `start_frame` to the end.
    fn len_hint(&self) -> Option<usize> {
        let frames = self.reader.frames()? as usize;
        Some(frames.saturating_sub(self.start_frame))
    }

    fn rewind(&mut self) -> Result<(), SourceError> {
        self.reader.rewind()?;
        Ok(self.reader.skip_pairs(self.start_frame).map(|_| ())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oni::testing::write_small;
    use crate::oni::{ColorCodec, DepthCodec};
    use crate::{open_source, OniReaderKind, SensorConfig, SourceKind};

    fn drain(source: &mut dyn FrameSource) -> Vec<RgbdFrame> {
        std::iter::from_fn(|| source.next_frame().unwrap()).collect()
    }

    /// Exact stamps and pixels (the stamps of `want` as the file holds them, in µs).
    fn same(got: &RgbdFrame, want: &RgbdFrame) -> bool {
        got.stamp == want.stamp
            && got.color.as_slice() == want.color.as_slice()
            && got.depth.to_u16(1000.0) == want.depth.to_u16(1000.0)
    }

    #[test]
    fn start_frame_plays_from_that_frame_and_rewinds_there() {
        let dir = tempfile::tempdir().unwrap();
        for depth in [DepthCodec::Uncompressed, DepthCodec::Z16T] {
            let path = dir.path().join(format!("{depth:?}.oni"));
            write_small(&path, depth, ColorCodec::Uncompressed, 5);
            let written = drain(&mut RustOniSource::open(&path, None).unwrap());
            let mut src = RustOniSource::open_at(&path, None, 2).unwrap();
            assert_eq!(src.len_hint(), Some(3));
            let got = drain(&mut src);
            assert_eq!(got.len(), 3, "{depth:?}");
            assert!(
                got.iter().zip(&written[2..]).all(|(g, w)| same(g, w)),
                "{depth:?}"
            );
            src.rewind().unwrap();
            let again = src.next_frame().unwrap().unwrap();
            assert!(
                same(&again, &written[2]),
                "{depth:?}: a rewind starts at frame 2 again"
            );
        }
    }

    #[test]
    fn a_start_past_the_last_frame_says_how_many_there_are() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("five.oni");
        write_small(&path, DepthCodec::Z16T, ColorCodec::Uncompressed, 5);
        assert!(
            RustOniSource::open_at(&path, None, 4).is_ok(),
            "frame 4 is the last"
        );
        for start in [5, 9] {
            let err = RustOniSource::open_at(&path, None, start)
                .err()
                .unwrap()
                .to_string();
            assert!(
                err.contains("five.oni")
                    && err.contains(&format!("`sensor.start_frame` is {start}"))
                    && err.contains("has 5 frames"),
                "{err}"
            );
        }
    }

    #[test]
    fn start_frame_through_the_config() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cfg.oni");
        let written = write_small(&path, DepthCodec::Z16T, ColorCodec::Jpeg(90), 4);
        let cfg = SensorConfig {
            source: SourceKind::Oni,
            path: Some(path),
            start_frame: 3,
            ..Default::default()
        };
        let got = drain(open_source(&cfg).unwrap().as_mut());
        assert_eq!(
            got.len(),
            1,
            "auto plays it with the Rust reader, from frame 3"
        );
        assert!(
            got[0].stamp.seconds_since(written[3].stamp).abs() < 1e-6,
            "{}",
            got[0].stamp
        );
        let refused = [
            SensorConfig {
                oni_reader: OniReaderKind::Openni2,
                ..cfg.clone()
            },
            SensorConfig {
                source: SourceKind::Tum,
                ..cfg.clone()
            },
        ];
        for bad in refused {
            let err = bad.validate().unwrap_err();
            assert_eq!(
                (err.key, err.value.as_str()),
                ("start_frame", "3"),
                "{err:?}"
            );
        }
    }
}
