//! What every node reports on `/diagnostics` (diagnostic_msgs/DiagnosticArray, once per
//! [`PERIOD`]), as diagnostic_updater's frequency and timestamp statuses do for rclcpp nodes, so
//! rqt_robot_monitor, a diagnostic aggregator or any subscriber sees the graph's health. Each
//! status is named `<node>: <what>` after the node's name (`fusion: frequency`), with the camera
//! frame as hardware_id once the node has seen one.
//!
//! `<node>: frequency` is the same for every node: input and output rate over [`WINDOW`], the
//! latency from a frame's first input to its output, malformed and dropped inputs. Its level:
//! - ERROR while a malformed input came in the last [`WINDOW`] (the node's log says what was wrong
//!   with it; the node drops it and goes on);
//! - WARN, while the input is live (a publisher of it exists; for the sensor, the recording plays
//!   at its pace to listening subscribers), when no input came for [`STALL`] or the input rate
//!   fell below [`MIN_RATE_FRACTION`] of the expected rate ([`EXPECTED_WINDOW`]);
//! - OK otherwise.
//!
//! Each node adds its stage's health ([`Monitor::state`], [`Monitor::tally`]).
mod events;

use arlight_core::Stamp;
use events::Events;
use r2r::diagnostic_msgs::msg::{DiagnosticStatus, KeyValue};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// How often a node publishes its statuses (diagnostic_updater's default period).
pub const PERIOD: Duration = Duration::from_secs(1);
/// Rates, latency and malformed inputs are measured over this window: at the graph's 1–5
/// frames/s one second holds zero to five frames and its rate jumps; five seconds hold enough.
pub const WINDOW: Duration = Duration::from_secs(5);
/// The expected rate is the node's own input rate over this longer window. ROS tells a
/// subscriber nothing of its publisher's nominal rate, and in this graph the rate is set by the
/// slowest stage (`sensor.pace_on`), so the recent past is the reference: a stage that slows to
/// less than [`MIN_RATE_FRACTION`] of what it did is reported, a graph that is slow throughout is
/// not.
pub const EXPECTED_WINDOW: Duration = Duration::from_secs(30);
/// The fraction of the expected rate under which the input rate is a WARN.
pub const MIN_RATE_FRACTION: f64 = 0.5;
/// No input for longer than this while the input is live is a WARN.
pub const STALL: Duration = Duration::from_secs(5);
/// Frames whose first input is remembered until their output, for the latency; a frame that
/// never gives an output is forgotten once this many newer ones came.
const PENDING_FRAMES: usize = 64;

/// A status level, as diagnostic_msgs/DiagnosticStatus numbers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Ok = 0,
    Warn = 1,
    Error = 2,
}

/// One stage status a node keeps up to date.
enum Stage {
    /// Set by the node per frame ([`Monitor::state`]).
    State {
        level: Level,
        message: String,
        values: Vec<(String, String)>,
    },
    /// Counts, WARN while `warn_on` grew in the last [`WINDOW`] ([`Monitor::tally`]).
    Tally {
        counts: Vec<(String, u64)>,
        warn_on: String,
        growth: Events,
    },
}

/// The input the node waits for, by name, and since when it is live.
#[derive(Default)]
struct Input {
    name: String,
    live_since: Option<Instant>,
}

/// Everything a node counts for its statuses; [`crate::runner::StageNode`] publishes
/// [`Monitor::report`] once per [`PERIOD`].
pub struct Monitor {
    node: String,
    hardware_id: String,
    input: Input,
    inputs: Events,
    outputs: Events,
    malformed: BTreeMap<String, Events>,
    dropped: u64,
    first_input: BTreeMap<Stamp, Instant>,
    latencies: Vec<(Instant, Duration)>,
    stages: Vec<(String, Stage)>,
}

impl Monitor {
    /// The statuses of node `node` (its name, as `<node>: …` starts each status name).
    pub fn new(node: &str) -> Self {
        Self {
            node: node.to_owned(),
            hardware_id: String::new(),
            input: Input::default(),
            inputs: Events::default(),
            outputs: Events::default(),
            malformed: BTreeMap::new(),
            dropped: 0,
            first_input: BTreeMap::new(),
            latencies: Vec::new(),
            stages: Vec::new(),
        }
    }

    /// The camera frame the node's inputs come from, as hardware_id of every status.
    pub fn hardware_id(&mut self, frame_id: &str) {
        frame_id.clone_into(&mut self.hardware_id);
    }

    /// The node waits for input `name` (a topic, or what the sensor reads), which is `live`
    /// while some node publishes it (for the sensor: while the recording plays at its pace).
    pub fn expect(&mut self, name: &str, live: bool) {
        self.expect_at(name, live, Instant::now());
    }

    fn expect_at(&mut self, name: &str, live: bool, now: Instant) {
        name.clone_into(&mut self.input.name);
        match (live, self.input.live_since) {
            (true, None) => self.input.live_since = Some(now),
            (false, Some(_)) => self.input.live_since = None,
            _ => {}
        }
    }

    /// An input of frame `stamp` arrived; the first one of each frame counts toward the input
    /// rate and starts its latency.
    pub fn input(&mut self, stamp: Stamp) {
        self.input_at(stamp, Instant::now());
    }

    fn input_at(&mut self, stamp: Stamp, now: Instant) {
        if self.first_input.contains_key(&stamp) {
            return;
        }
        self.first_input.insert(stamp, now);
        while self.first_input.len() > PENDING_FRAMES {
            self.first_input.pop_first();
        }
        self.inputs.record(now, 1);
    }

    /// The output of frame `stamp` was published.
    pub fn output(&mut self, stamp: Stamp) {
        self.output_at(stamp, Instant::now());
    }

    fn output_at(&mut self, stamp: Stamp, now: Instant) {
        self.outputs.record(now, 1);
        if let Some(t) = self.first_input.remove(&stamp) {
            self.latencies.push((now, now.saturating_duration_since(t)));
        }
        self.latencies
            .retain(|&(t, _)| now.saturating_duration_since(t) <= WINDOW);
    }

    /// `n` malformed messages on `topic` were dropped.
    pub fn malformed(&mut self, topic: &str, n: usize) {
        self.malformed_at(topic, n, Instant::now());
    }

    fn malformed_at(&mut self, topic: &str, n: usize, now: Instant) {
        if n > 0 {
            self.malformed
                .entry(topic.to_owned())
                .or_default()
                .record(now, n);
        }
    }

    /// What one [`crate::sync::ExactSync::drain`] took from `topic`: its frames' inputs and its
    /// malformed messages. Returns the malformed count, for the node's own counts.
    pub fn took(&mut self, topic: &str, drained: &crate::sync::Drained) -> usize {
        for &stamp in &drained.stamps {
            self.input(stamp);
        }
        self.malformed(topic, drained.malformed);
        drained.malformed
    }

    /// Incomplete input sets dropped so far (the synchroniser's count).
    pub fn dropped(&mut self, total: usize) {
        self.dropped = total as u64;
    }

    /// Stage status `<node>: what` is now `level` with `message` and `values`.
    pub fn state(&mut self, what: &str, level: Level, message: String, values: &[(&str, String)]) {
        let values = values
            .iter()
            .map(|(k, v)| ((*k).to_owned(), v.clone()))
            .collect();
        let state = Stage::State {
            level,
            message,
            values,
        };
        match self.stages.iter_mut().find(|(w, _)| w == what) {
            Some((_, stage)) => *stage = state,
            None => self.stages.push((what.to_owned(), state)),
        }
    }

    /// Stage status `<node>: what` shows `counts` (totals since start), and is a WARN while the
    /// count named `warn_on` grew in the last [`WINDOW`].
    pub fn tally(&mut self, what: &str, warn_on: &str, counts: &[(&str, u64)]) {
        self.tally_at(what, warn_on, counts, Instant::now());
    }

    fn tally_at(&mut self, what: &str, warn_on: &str, counts: &[(&str, u64)], now: Instant) {
        let new = |k: &str| counts.iter().find(|(n, _)| *n == k).map_or(0, |&(_, v)| v);
        let i = match self.stages.iter().position(|(w, _)| w == what) {
            Some(i) => i,
            None => {
                let tally = Stage::Tally {
                    counts: Vec::new(),
                    warn_on: warn_on.to_owned(),
                    growth: Events::default(),
                };
                self.stages.push((what.to_owned(), tally));
                self.stages.len() - 1
            }
        };
        if let Stage::Tally {
            counts: old,
            warn_on,
            growth,
        } = &mut self.stages[i].1
        {
            let before = old
                .iter()
                .find(|(n, _)| n == warn_on)
                .map_or(0, |&(_, v)| v);
            let grown = new(warn_on).saturating_sub(before);
            growth.record(now, grown as usize);
            *old = counts.iter().map(|&(k, v)| (k.to_owned(), v)).collect();
        }
    }

    /// The node's statuses at `now`: frequency first, then the stage's in the order added.
    pub fn report(&self, now: Instant) -> Vec<DiagnosticStatus> {
        let mut out = vec![self.frequency(now)];
        for (what, stage) in &self.stages {
            let (level, message, values) = match stage {
                Stage::State {
                    level,
                    message,
                    values,
                } => (*level, message.clone(), values.clone()),
                Stage::Tally {
                    counts,
                    warn_on,
                    growth,
                } => {
                    let grown = growth.in_window(now, WINDOW);
                    let listed: Vec<String> =
                        counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
                    let (level, message) = if grown > 0 {
                        (
                            Level::Warn,
                            format!(
                                "{warn_on} {grown} in the last {} s (the node's log says why); {}",
                                WINDOW.as_secs(),
                                listed.join(", ")
                            ),
                        )
                    } else {
                        (Level::Ok, listed.join(", "))
                    };
                    let values = counts
                        .iter()
                        .map(|(k, v)| (k.clone(), v.to_string()))
                        .collect();
                    (level, message, values)
                }
            };
            out.push(self.status(what, level, message, values));
        }
        out
    }

    /// `<node>: frequency`: the rules are in the module docs.
    fn frequency(&self, now: Instant) -> DiagnosticStatus {
        // Both rates over the same span, from the first frame in.
        let since = self.inputs.first().unwrap_or(now);
        let rate_in = self.inputs.rate(now, WINDOW, since);
        let rate_out = self.outputs.rate(now, WINDOW, since);
        let expected = self.inputs.rate(now, EXPECTED_WINDOW, since);
        let window_s = WINDOW.as_secs();
        let malformed: Vec<String> = self
            .malformed
            .iter()
            .filter_map(|(topic, e)| {
                let n = e.in_window(now, WINDOW);
                (n > 0).then(|| format!("{n} on {topic}"))
            })
            .collect();
        let live = self.input.live_since.is_some();
        // Quiet since the newer of the last input and the input going live.
        let quiet = self.input.live_since.map(|since| {
            let from = self.inputs.last().map_or(since, |last| last.max(since));
            now.saturating_duration_since(from)
        });
        let latency: Vec<f64> = self
            .latencies
            .iter()
            .filter(|&&(t, _)| now.saturating_duration_since(t) <= WINDOW)
            .map(|(_, d)| d.as_secs_f64() * 1e3)
            .collect();
        let latency_mean =
            (!latency.is_empty()).then(|| latency.iter().sum::<f64>() / latency.len() as f64);
        let input = &self.input.name;
        let (level, message) = if !malformed.is_empty() {
            (
                Level::Error,
                format!(
                    "malformed input in the last {window_s} s: {} (dropped; the node's log says what is wrong with each)",
                    malformed.join(", ")
                ),
            )
        } else if let Some(q) = quiet.filter(|&q| q > STALL) {
            (
                Level::Warn,
                format!("no input from {input} for {:.1} s", q.as_secs_f64()),
            )
        } else if live && rate_in < MIN_RATE_FRACTION * expected {
            (
                Level::Warn,
                format!(
                    "input at {rate_in:.2} Hz, under {MIN_RATE_FRACTION} of its {expected:.2} Hz over the last {} s",
                    EXPECTED_WINDOW.as_secs()
                ),
            )
        } else if self.inputs.total() == 0 {
            (Level::Ok, format!("waiting for input from {input}"))
        } else {
            let lat = latency_mean.map_or(String::new(), |m| format!(", latency {m:.0} ms"));
            (
                Level::Ok,
                format!("{rate_in:.2} Hz in, {rate_out:.2} Hz out{lat}"),
            )
        };
        let mut values = vec![
            ("input".to_owned(), input.clone()),
            ("input_rate_hz".to_owned(), format!("{rate_in:.3}")),
            ("output_rate_hz".to_owned(), format!("{rate_out:.3}")),
            ("expected_rate_hz".to_owned(), format!("{expected:.3}")),
            ("inputs_total".to_owned(), self.inputs.total().to_string()),
            ("outputs_total".to_owned(), self.outputs.total().to_string()),
            (
                "malformed_total".to_owned(),
                self.malformed
                    .values()
                    .map(Events::total)
                    .sum::<u64>()
                    .to_string(),
            ),
            ("dropped_total".to_owned(), self.dropped.to_string()),
        ];
        if let Some(mean) = latency_mean {
            let max = latency.iter().copied().fold(0.0, f64::max);
            values.push(("latency_mean_ms".to_owned(), format!("{mean:.1}")));
            values.push(("latency_max_ms".to_owned(), format!("{max:.1}")));
        }
        if let Some(last) = self.inputs.last() {
            let since = now.saturating_duration_since(last).as_secs_f64();
            values.push(("since_last_input_s".to_owned(), format!("{since:.1}")));
        }
        self.status("frequency", level, message, values)
    }

    fn status(
        &self,
        what: &str,
        level: Level,
        message: String,
        values: Vec<(String, String)>,
    ) -> DiagnosticStatus {
        DiagnosticStatus {
            level: level as u8,
            name: format!("{}: {what}", self.node),
            message,
            hardware_id: self.hardware_id.clone(),
            values: values
                .into_iter()
                .map(|(key, value)| KeyValue { key, value })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests;
