//! A whole source through the pipeline, as fast as the stages compute (one-process mode has no
//! subscribers to pace for). Bad frames are skipped and counted as the sensor node does; a frame a
//! stage rejects is counted and logged, and the run goes on.
use crate::pipeline::{FrameResult, Pipeline, StageTimes};
use arlight_sensor::{FrameSource, Pacing, Playback, PlaybackStats, Step};
use std::time::Instant;

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Frames every stage processed (with or without a light estimate).
    pub processed: usize,
    /// Frames a stage rejected, with the reason (fusion or the depth filter).
    pub failed: Vec<(f64, String)>,
    /// Frames the source could not read.
    pub playback: PlaybackStats,
    /// Summed per-stage wall time of the processed frames.
    pub times: StageTimes,
}

/// Plays `source` (at most `max_frames` frames) through `pipeline`, handing each frame's result
/// to `on_frame`; returns early with the callback's error.
pub fn run_source<E>(
    source: Box<dyn FrameSource>,
    pipeline: &mut Pipeline,
    max_frames: Option<usize>,
    mut on_frame: impl FnMut(FrameResult) -> Result<(), E>,
) -> Result<RunSummary, E> {
    let intrinsics = source.intrinsics();
    let mut playback = Playback::new(source, Pacing::AsFastAsPossible, false);
    let mut summary = RunSummary::default();
    let mut seen = 0usize;
    while max_frames.is_none_or(|m| seen < m) {
        // Table 1's Input ([`crate::bench`]): reading and decoding the next frame.
        let step = tracing::info_span!("input").in_scope(|| playback.next(Instant::now()));
        let frame = match step {
            Step::Frame { frame, .. } => *frame,
            Step::Skipped(e) => {
                tracing::warn!("skipping a frame: {e}");
                continue;
            }
            Step::End => break,
        };
        seen += 1;
        let stamp = frame.stamp;
        match pipeline.process(frame, intrinsics) {
            Ok(result) => {
                summary.processed += 1;
                let t = &mut summary.times;
                t.fusion += result.times.fusion;
                t.depth_filter += result.times.depth_filter;
                t.illumination += result.times.illumination;
                t.compositor += result.times.compositor;
                if let Err(e) = &result.light {
                    tracing::warn!("no light estimate for {stamp:.6}: {e}");
                }
                on_frame(result)?;
            }
            Err(e) => {
                tracing::warn!("frame {stamp:.6} not processed: {e}");
                summary.failed.push((stamp, e.to_string()));
            }
        }
    }
    summary.playback = playback.stats().clone();
    Ok(summary)
}
