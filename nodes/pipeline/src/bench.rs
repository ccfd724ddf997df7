//! The paper's Table 1 from the stages' own `tracing` spans: [`SpanClock`] is a `tracing` layer
//! that charges every instant of the thread that runs a frame to the innermost span open there
//! (its self time), by span name and by the row of Table 1 the span belongs to ([`Row`]).
//!
//! A frame is the `input` span of [`crate::run_source`] (reading the source) followed by the
//! `frame` span of [`crate::Pipeline::process`] (every stage); each stage opens its own span
//! (`fusion`, `raycast`, `depth_filter`, `illumination`, `radiance_transfer`, `compositor`, …)
//! and the spans inside them. A span whose name has no row inherits the row of the span it is
//! in, so a stage's inner passes (`icp`, `integrate`, `merge_d1`, …) count towards their
//! stage's row without a table entry each, and time in `frame` outside every stage span (the
//! hand-over between stages) is [`Row::Other`]. Spans entered on other threads (rayon workers)
//! are not charged: the frame's thread waits for them inside the span that started them.
//!
//! Each charge also reads the process's CPU time (all threads): a row's CPU time is what the
//! process computed while the frame's thread was in it, rayon's workers included. Wall time is
//! what a user waits; CPU time is what a row costs on a machine shared with other work, where
//! wall time also counts the time other processes held the cores.
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};
use tracing::span::Id;
use tracing::Subscriber;
use tracing_subscriber::layer::{Context, Layer};
use tracing_subscriber::registry::LookupSpan;

/// A row of the paper's Table 1 (Section 6.3), plus the time between the stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Row {
    /// Capturing RGB and depth: reading and decoding the source's frame.
    Input,
    /// KinectFusion: the tracking pyramid, ICP and the integration into V.
    Reconstruct,
    /// Ray casting V: Gv (also for tracking's prediction) and the auxiliary occlusion buffers.
    Surface,
    /// The dynamic geometry processing: the depth filter's D′, D″, D‴ and Gr.
    DynGeo,
    /// Image-space directional occlusion: T of the light samples and of the compositor's Rd, R′d.
    RadTransfer,
    /// Normals, sample selection and the SH solve around the radiance transfer.
    LightEst,
    /// Rasterizing the virtual objects, differential rendering and compositing.
    Rendering,
    /// Inside a frame, outside every stage's span: handing buffers from one stage to the next.
    Other,
}

impl Row {
    /// Table 1's order, then [`Row::Other`].
    pub const ALL: [Row; 8] = [
        Row::Input,
        Row::Reconstruct,
        Row::Surface,
        Row::DynGeo,
        Row::RadTransfer,
        Row::LightEst,
        Row::Rendering,
        Row::Other,
    ];

    /// The row's name in Table 1.
    pub fn name(self) -> &'static str {
        match self {
            Row::Input => "Input",
            Row::Reconstruct => "Reconstruct",
            Row::Surface => "Surface",
            Row::DynGeo => "DynGeo",
            Row::RadTransfer => "RadTransfer",
            Row::LightEst => "LightEst",
            Row::Rendering => "Rendering",
            Row::Other => "Other",
        }
    }

    /// The row a span named `span` starts; `None`: the row of the span it is in.
    pub fn of_span(span: &str) -> Option<Row> {
        Some(match span {
            "input" => Row::Input,
            "frame" => Row::Other,
            "fusion" => Row::Reconstruct,
            "raycast" | "ray_starts" => Row::Surface,
            "depth_filter" => Row::DynGeo,
            "illumination" => Row::LightEst,
            "radiance_transfer"
            | "radiance_transfer_samples"
            | "radiance_transfer_wgpu"
            | "radiance_transfer_samples_wgpu"
            | "rd"
            | "rd_prime_ri" => Row::RadTransfer,
            "compositor" => Row::Rendering,
            _ => return None,
        })
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// One frame's times.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameTimes {
    /// Table 1's Update: the `input` spans before the frame plus the `frame` span, each from its
    /// entry to its exit; the rows partition it.
    pub update: Duration,
    /// Self time charged to each row, in [`Row::ALL`]'s order.
    pub rows: [Duration; Row::ALL.len()],
    /// Process CPU time charged to each row, in [`Row::ALL`]'s order.
    pub cpu_rows: [Duration; Row::ALL.len()],
    /// Self time of each span name.
    pub spans: HashMap<&'static str, Duration>,
}

impl FrameTimes {
    pub fn row(&self, row: Row) -> Duration {
        self.rows[row.index()]
    }

    pub fn cpu_row(&self, row: Row) -> Duration {
        self.cpu_rows[row.index()]
    }
}

/// The `tracing` layer that times frames (see the module docs). Clones share the frames.
#[derive(Debug, Clone, Default)]
pub struct SpanClock {
    frames: Arc<Mutex<Vec<FrameTimes>>>,
}

impl SpanClock {
    pub fn new() -> Self {
        Self::default()
    }

    /// The frames finished so far, oldest first.
    pub fn frames(&self) -> Vec<FrameTimes> {
        self.frames
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

/// A span open on this thread.
struct Open {
    id: Id,
    name: &'static str,
    row: Row,
    entered: Instant,
}

/// The charging state of one thread: its open spans, when the innermost was last charged, and
/// the frame being accumulated.
#[derive(Default)]
struct ThreadClock {
    open: Vec<Open>,
    /// Wall and process CPU time at the last transition.
    last: Option<(Instant, Duration)>,
    pending: FrameTimes,
}

impl ThreadClock {
    /// Charges the time since the last transition to the innermost open span.
    fn charge(&mut self, now: Instant) {
        let cpu = process_cpu_time();
        if let (Some(top), Some((last, last_cpu))) = (self.open.last(), self.last) {
            let dt = now - last;
            self.pending.rows[top.row.index()] += dt;
            self.pending.cpu_rows[top.row.index()] += cpu.saturating_sub(last_cpu);
            *self.pending.spans.entry(top.name).or_default() += dt;
        }
        self.last = Some((now, cpu));
    }
}

/// CPU time of every thread of this process so far (CLOCK_PROCESS_CPUTIME_ID); zero where the
/// clock cannot be read.
fn process_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer to a local.
    let ok = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } == 0;
    match ok {
        true => Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32),
        false => Duration::ZERO,
    }
}

thread_local! {
    static CLOCK: RefCell<ThreadClock> = RefCell::new(ThreadClock::default());
}

impl<S> Layer<S> for SpanClock
where
    S: Subscriber + for<'a> LookupSpan<'a>,
{
    fn on_enter(&self, id: &Id, ctx: Context<'_, S>) {
        let Some(span) = ctx.span(id) else { return };
        let name = span.metadata().name();
        CLOCK.with_borrow_mut(|c| {
            let parent = c.open.last().map(|o| o.row);
            // Only spans of a frame are timed: the two that start one, and what opens inside.
            let Some(row) = Row::of_span(name)
                .filter(|_| parent.is_some() || matches!(name, "input" | "frame"))
                .or(parent)
            else {
                return;
            };
            let now = Instant::now();
            c.charge(now);
            c.open.push(Open {
                id: id.clone(),
                name,
                row,
                entered: now,
            });
        });
    }

    fn on_exit(&self, id: &Id, _ctx: Context<'_, S>) {
        CLOCK.with_borrow_mut(|c| {
            if c.open.last().is_none_or(|o| o.id != *id) {
                return;
            }
            let now = Instant::now();
            c.charge(now);
            let Some(closed) = c.open.pop() else { return };
            if !c.open.is_empty() {
                return;
            }
            c.last = None;
            c.pending.update += now - closed.entered;
            if closed.name == "frame" {
                let frame = std::mem::take(&mut c.pending);
                self.frames
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .push(frame);
            }
        });
    }
}

/// Median, 90th percentile and mean of one row over the frames, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowStats {
    pub median_ms: f64,
    pub p90_ms: f64,
    pub mean_ms: f64,
}

impl RowStats {
    /// Nearest-rank median and 90th percentile; zeros without samples.
    pub fn of(values: impl IntoIterator<Item = Duration>) -> Self {
        let mut ms: Vec<f64> = values.into_iter().map(|d| d.as_secs_f64() * 1e3).collect();
        if ms.is_empty() {
            return Self {
                median_ms: 0.0,
                p90_ms: 0.0,
                mean_ms: 0.0,
            };
        }
        ms.sort_by(f64::total_cmp);
        let rank = |q: f64| ms[((q * ms.len() as f64).ceil() as usize).clamp(1, ms.len()) - 1];
        Self {
            median_ms: rank(0.5),
            p90_ms: rank(0.9),
            mean_ms: ms.iter().sum::<f64>() / ms.len() as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tracing::info_span;
    use tracing_subscriber::layer::SubscriberExt;

    fn busy(d: Duration) {
        let t = Instant::now();
        while t.elapsed() < d {
            std::hint::spin_loop();
        }
    }

    /// The charging rule on a frame shaped like the pipeline's: inner spans without a row count
    /// towards their stage, a stage's ray cast towards Surface, a span outside any frame nowhere.
    #[test]
    fn spans_charge_their_rows_and_sum_to_the_update() {
        let clock = SpanClock::new();
        let subscriber = tracing_subscriber::registry().with(clock.clone());
        tracing::subscriber::with_default(subscriber, || {
            let ms = Duration::from_millis;
            for _ in 0..2 {
                info_span!("outside_any_frame").in_scope(|| busy(ms(2)));
                info_span!("input").in_scope(|| busy(ms(1)));
                let _frame = info_span!("frame").entered();
                info_span!("fusion").in_scope(|| {
                    info_span!("icp").in_scope(|| busy(ms(3)));
                    info_span!("raycast").in_scope(|| busy(ms(2)));
                });
                busy(ms(1));
                info_span!("illumination").in_scope(|| {
                    info_span!("radiance_transfer").in_scope(|| busy(ms(2)));
                    info_span!("light_solve").in_scope(|| busy(ms(1)));
                });
            }
        });
        let frames = clock.frames();
        assert_eq!(frames.len(), 2);
        for f in &frames {
            let at_least = |row, ms| f.row(row) >= Duration::from_millis(ms);
            assert!(at_least(Row::Input, 1), "{f:?}");
            assert!(at_least(Row::Reconstruct, 3), "{f:?}");
            assert!(at_least(Row::Surface, 2), "{f:?}");
            assert!(at_least(Row::RadTransfer, 2), "{f:?}");
            assert!(at_least(Row::LightEst, 1), "{f:?}");
            assert!(at_least(Row::Other, 1), "{f:?}");
            assert_eq!(f.row(Row::DynGeo), Duration::ZERO);
            assert!(!f.spans.contains_key("outside_any_frame"));
            assert!(f.spans["icp"] >= Duration::from_millis(3));
            // The rows partition the frame: every instant charged once, from the same clock
            // readings that open and close the spans.
            assert_eq!(f.rows.iter().sum::<Duration>(), f.update, "{f:?}");
            // The spinning thread's CPU time is charged too (its own rows at least).
            assert!(f.cpu_row(Row::Reconstruct) > Duration::ZERO, "{f:?}");
        }
    }

    #[test]
    fn stats_take_nearest_ranks() {
        let s = RowStats::of((1..=10).map(Duration::from_millis));
        assert_eq!((s.median_ms, s.p90_ms, s.mean_ms), (5.0, 9.0, 5.5));
        assert_eq!(RowStats::of([]).median_ms, 0.0);
    }
}
