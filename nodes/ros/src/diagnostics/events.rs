//! The times of one kind of event (a frame in, a frame out, a malformed message) over the longest
//! window the diagnostics look at, and how many there were since the node started.
use super::{EXPECTED_WINDOW, PERIOD};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

#[derive(Debug, Default)]
pub(super) struct Events {
    /// Oldest first; nothing older than [`EXPECTED_WINDOW`] before the newest.
    times: VecDeque<Instant>,
    first: Option<Instant>,
    total: u64,
}

impl Events {
    /// `n` events at `now`.
    pub fn record(&mut self, now: Instant, n: usize) {
        self.first.get_or_insert(now);
        self.times.extend(std::iter::repeat_n(now, n));
        self.total += n as u64;
        while self
            .times
            .front()
            .is_some_and(|&t| now.saturating_duration_since(t) > EXPECTED_WINDOW)
        {
            self.times.pop_front();
        }
    }

    /// Events since the node started.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The newest event.
    pub fn last(&self) -> Option<Instant> {
        self.times.back().copied()
    }

    /// Events less than `window` before `now`.
    pub fn in_window(&self, now: Instant, window: Duration) -> usize {
        self.times
            .iter()
            .rev()
            .take_while(|&&t| now.saturating_duration_since(t) < window)
            .count()
    }

    /// The first event since the node started.
    pub fn first(&self) -> Option<Instant> {
        self.first
    }

    /// Events per second over `window`, or over the time since `since` (the node's first frame)
    /// when that is shorter (but at least [`PERIOD`]), so a node that just started is not
    /// reported slow for the part of the window before its first frame.
    pub fn rate(&self, now: Instant, window: Duration, since: Instant) -> f64 {
        let age = now.saturating_duration_since(since);
        if age < window {
            // Every event kept since `since` is younger than the window.
            let n = self.times.iter().filter(|&&t| t >= since).count();
            n as f64 / age.max(PERIOD).as_secs_f64()
        } else {
            self.in_window(now, window) as f64 / window.as_secs_f64()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_counts_the_window_and_spares_a_young_node() {
        let t0 = Instant::now();
        let mut e = Events::default();
        assert_eq!(e.rate(t0, Duration::from_secs(5), t0), 0.0);
        // Two frames a second for 10 s.
        for i in 0..20 {
            e.record(t0 + Duration::from_millis(500 * i), 1);
        }
        assert_eq!(e.first(), Some(t0));
        let now = t0 + Duration::from_millis(9_750);
        assert_eq!(e.in_window(now, Duration::from_secs(5)), 10);
        assert!((e.rate(now, Duration::from_secs(5), t0) - 2.0).abs() < 1e-9);
        // Over 30 s the node is only 9.75 s old: the rate is over its age, not over 30 s.
        assert!((e.rate(now, EXPECTED_WINDOW, t0) - 20.0 / 9.75).abs() < 1e-9);
        // Counted from a later first frame: the events before it are not in the span.
        let since = t0 + Duration::from_millis(7_750);
        assert!((e.rate(now, EXPECTED_WINDOW, since) - 4.0 / 2.0).abs() < 1e-9);
        // A node 0.2 s old with one frame: over one PERIOD, not 1/0.2 s.
        let mut young = Events::default();
        young.record(t0, 1);
        let soon = t0 + Duration::from_millis(200);
        assert!((young.rate(soon, EXPECTED_WINDOW, t0) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn old_events_are_forgotten_but_counted() {
        let t0 = Instant::now();
        let mut e = Events::default();
        e.record(t0, 3);
        e.record(t0 + EXPECTED_WINDOW + Duration::from_secs(1), 1);
        assert_eq!(e.total(), 4);
        assert_eq!(e.times.len(), 1);
        assert_eq!(
            e.last(),
            Some(t0 + EXPECTED_WINDOW + Duration::from_secs(1))
        );
    }
}
