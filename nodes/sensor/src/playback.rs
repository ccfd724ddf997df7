//! The sensor node's loop without ROS: take the next frame from a source, skip (and count) the
//! ones that fail, rewind at the end in loop mode, and say when each frame is due. The node
//! only waits for the [`Pace`], publishes, and logs skips and the final [`PlaybackStats`].
use crate::error::SourceError;
use crate::frame::{FrameSource, RgbdFrame};
use crate::pacer::{Pace, Pacer, Pacing};
use std::collections::BTreeMap;
use std::fmt;
use std::time::Instant;

/// What the next call produced.
#[derive(Debug)]
pub enum Step {
    /// A frame to publish at `pace` (boxed: a frame with ground truth is ~280 bytes of fields,
    /// the other steps a few).
    Frame { frame: Box<RgbdFrame>, pace: Pace },
    /// A frame that could not be read; log the error and call again.
    Skipped(SourceError),
    /// The recording ended (and loop mode is off, or a whole pass yielded no frame).
    End,
}

/// Counters for the node's summary line.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PlaybackStats {
    pub frames: u64,
    /// Skipped frames by [`SourceError::reason`].
    pub skipped: BTreeMap<&'static str, u64>,
    /// Completed passes that were followed by a rewind.
    pub loops: u64,
}

impl fmt::Display for PlaybackStats {
    /// `frames 30, skipped 2 (corrupt_image 1, wrong_image_size 1), loops 0`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let total: u64 = self.skipped.values().sum();
        write!(f, "frames {}, skipped {total}", self.frames)?;
        if total > 0 {
            let why: Vec<String> = self
                .skipped
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            write!(f, " ({})", why.join(", "))?;
        }
        write!(f, ", loops {}", self.loops)
    }
}

/// A source played with a pacing, optionally in a loop.
pub struct Playback {
    source: Box<dyn FrameSource>,
    pacer: Pacer,
    loop_playback: bool,
    frames_this_pass: u64,
    stats: PlaybackStats,
}

impl Playback {
    pub fn new(source: Box<dyn FrameSource>, pacing: Pacing, loop_playback: bool) -> Self {
        Self {
            source,
            pacer: Pacer::new(pacing),
            loop_playback,
            frames_this_pass: 0,
            stats: PlaybackStats::default(),
        }
    }

    /// The source, for its intrinsics and distortion (CameraInfo).
    pub fn source(&self) -> &dyn FrameSource {
        self.source.as_ref()
    }

    pub fn stats(&self) -> &PlaybackStats {
        &self.stats
    }

    /// Starts the schedule afresh (after single-step or a pause the node imposed).
    pub fn restart_pacing(&mut self) {
        self.pacer.restart();
    }

    /// The next step, with `now` the current time for the pacer.
    pub fn next(&mut self, now: Instant) -> Step {
        match self.source.next_frame() {
            Ok(Some(frame)) => {
                self.frames_this_pass += 1;
                self.stats.frames += 1;
                let pace = self.pacer.deadline(frame.stamp, now);
                Step::Frame {
                    frame: Box::new(frame),
                    pace,
                }
            }
            Ok(None) if self.loop_playback && self.frames_this_pass > 0 => {
                self.frames_this_pass = 0;
                self.stats.loops += 1;
                match self.source.rewind() {
                    Ok(()) => self.next(now),
                    Err(e) => self.skip(e),
                }
            }
            Ok(None) => Step::End,
            Err(e) => self.skip(e),
        }
    }

    fn skip(&mut self, e: SourceError) -> Step {
        *self.stats.skipped.entry(e.reason()).or_default() += 1;
        Step::Skipped(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::{ColorImage, DepthImage, Intrinsics, Stamp};
    use std::path::PathBuf;

    /// Frames at 10 Hz from t = 0; the indices in `bad` fail with a decode error.
    struct Fake {
        n: usize,
        bad: Vec<usize>,
        at: usize,
    }

    impl FrameSource for Fake {
        fn intrinsics(&self) -> Intrinsics {
            Intrinsics::kinect_vga()
        }
        fn next_frame(&mut self) -> Result<Option<RgbdFrame>, SourceError> {
            let i = self.at;
            if i >= self.n {
                return Ok(None);
            }
            self.at += 1;
            if self.bad.contains(&i) {
                return Err(SourceError::Decode {
                    path: PathBuf::from(format!("{i}.png")),
                    reason: "truncated".into(),
                });
            }
            Ok(Some(RgbdFrame {
                stamp: Stamp::from_nanos(i as i64 * 100_000_000),
                color: ColorImage::filled(1, 1, [0; 3]),
                depth: DepthImage::filled(1, 1, 1.0),
                ground_truth: None,
            }))
        }
        fn len_hint(&self) -> Option<usize> {
            Some(self.n)
        }
        fn rewind(&mut self) -> Result<(), SourceError> {
            self.at = 0;
            Ok(())
        }
    }

    fn play(n: usize, bad: Vec<usize>, looping: bool, steps: usize) -> (Vec<String>, Playback) {
        let src = Box::new(Fake { n, bad, at: 0 });
        let mut p = Playback::new(src, Pacing::RealTime { speed: 1.0 }, looping);
        let t0 = Instant::now();
        let log = (0..steps)
            .map(|_| match p.next(t0) {
                Step::Frame {
                    frame,
                    pace: Pace::At(t),
                } => format!("{}@{}", frame.stamp.secs_f64(), (t - t0).as_millis()),
                Step::Frame { .. } => "step".into(),
                Step::Skipped(e) => e.reason().into(),
                Step::End => "end".into(),
            })
            .collect();
        (log, p)
    }

    #[test]
    fn bad_frames_are_skipped_and_counted() {
        let (log, p) = play(3, vec![1], false, 4);
        assert_eq!(log, ["0@0", "corrupt_image", "0.2@200", "end"]);
        assert_eq!(
            p.stats().to_string(),
            "frames 2, skipped 1 (corrupt_image 1), loops 0"
        );
    }

    #[test]
    fn loop_mode_rewinds_and_keeps_the_rhythm() {
        let (log, p) = play(2, vec![], true, 5);
        assert_eq!(log, ["0@0", "0.1@100", "0@200", "0.1@300", "0@400"]);
        assert_eq!(p.stats().loops, 2);
        assert_eq!(p.source().len_hint(), Some(2));
    }

    #[test]
    fn a_pass_without_frames_ends_even_in_loop_mode() {
        let (log, _) = play(2, vec![0, 1], true, 4);
        assert_eq!(log, ["corrupt_image", "corrupt_image", "end", "end"]);
        let (log, _) = play(0, vec![], true, 1);
        assert_eq!(log, ["end"]);
    }
}
