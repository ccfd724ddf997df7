//! A whole source through the pipeline, as fast as the stages compute (one-process mode has no
//! subscribers to pace for). Bad frames are skipped and counted as the sensor node does; a frame a
//! stage rejects is counted and logged, and the run goes on.
use crate::pipeline::{FrameResult, Pipeline, Rejected, StageTimes};
use arlight_sensor::{FrameSource, Pacing, Playback, PlaybackStats, Step};
use std::time::Instant;

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Frames every stage processed (with or without a light estimate).
    pub processed: usize,
    /// Frames a stage rejected, with the reason (fusion or the depth filter).
    pub failed: Vec<(arlight_core::Stamp, String)>,
    /// Frames the source could not read.
    pub playback: PlaybackStats,
    /// Summed per-stage wall time of the processed frames.
    pub times: StageTimes,
}

/// Plays `source` (at most `max_frames` frames) through `pipeline`, handing each frame's result
/// to `on_frame` in order ([`Pipeline::push`]: a frame's light and AR frame are computed while
/// the next frame is fused); returns early with the callback's error.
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
        for done in pipeline.push(frame, intrinsics) {
            finished(done, &mut summary, &mut on_frame)?;
        }
    }
    if let Some(last) = pipeline.finish() {
        finished(Ok(last), &mut summary, &mut on_frame)?;
    }
    summary.playback = playback.stats().clone();
    Ok(summary)
}

/// Counts a frame the pipeline finished or rejected and hands a result to `on_frame`.
fn finished<E>(
    done: Result<FrameResult, Rejected>,
    summary: &mut RunSummary,
    on_frame: &mut impl FnMut(FrameResult) -> Result<(), E>,
) -> Result<(), E> {
    match done {
        Ok(result) => {
            summary.processed += 1;
            let t = &mut summary.times;
            t.fusion += result.times.fusion;
            t.depth_filter += result.times.depth_filter;
            t.illumination += result.times.illumination;
            t.compositor += result.times.compositor;
            if let Err(e) = &result.light {
                tracing::warn!("no light estimate for {:.6}: {e}", result.frame.stamp);
            }
            on_frame(result)
        }
        Err(Rejected { stamp, error }) => {
            tracing::warn!("frame {stamp:.6} not processed: {error}");
            summary.failed.push((stamp, error.to_string()));
            Ok(())
        }
    }
}
