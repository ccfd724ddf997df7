//! When the sensor node may publish the next frame, besides the source's own pace: once the
//! expected subscribers listen ([`ListenerGate`], `sensor.wait_for_subscribers`) and while the
//! graph keeps up ([`PaceGate`], `sensor.pace_on`).
use std::time::{Duration, Instant};

/// Decides when the expected subscribers listen (`wait_for_subscribers`): once some camera topic
/// has that many subscribers and no camera topic's count changed for [`SETTLE`] — a node creates
/// its subscriptions together, so the settle time lets its other topics match too (a frame whose
/// depth found no subscriber yet would be lost to it).
pub struct ListenerGate {
    wanted: usize,
    last: [usize; 5],
    since: Instant,
}

/// 2 s, not 0.5 s: with 0.5 s a CI rehearsal with several graphs starting at once had a 30-frame
/// graph test fall short on one topic, most likely a node's later camera subscription matching
/// more than 0.5 s after its first (the frame published in between is lost to that node).
const SETTLE: Duration = Duration::from_secs(2);

impl ListenerGate {
    pub fn new(wanted: usize) -> Self {
        Self {
            wanted,
            last: [0; 5],
            since: Instant::now(),
        }
    }

    pub fn open(&mut self, counts: [usize; 5]) -> bool {
        if self.wanted == 0 {
            return true;
        }
        if counts != self.last {
            self.last = counts;
            self.since = Instant::now();
        }
        counts.iter().max().copied().unwrap_or(0) >= self.wanted && self.since.elapsed() >= SETTLE
    }
}

/// Back-pressure from a topic at the end of the graph (`sensor.pace_on`): a frame may go out
/// while fewer than `max_in_flight` published frames have had no message on that topic. A frame
/// the graph makes nothing of (no light estimate) would hold the source for good, so after
/// `timeout` without progress the oldest frame in flight is given up on.
#[derive(Debug)]
pub struct PaceGate {
    max_in_flight: u64,
    timeout: Duration,
    published: u64,
    answered: u64,
    progress: Instant,
    /// Frames given up on after `timeout`.
    pub timed_out: u64,
}

impl PaceGate {
    pub fn new(max_in_flight: u32, timeout: Duration) -> Self {
        Self {
            max_in_flight: max_in_flight.max(1) as u64,
            timeout,
            published: 0,
            answered: 0,
            progress: Instant::now(),
            timed_out: 0,
        }
    }

    /// A frame went out.
    pub fn published(&mut self, now: Instant) {
        self.published += 1;
        self.progress = now;
    }

    /// The pace topic delivered a message: one frame made it through the graph.
    pub fn answered(&mut self, now: Instant) {
        self.answered = (self.answered + 1).min(self.published);
        self.progress = now;
    }

    /// Frames out without an answer.
    pub fn in_flight(&self) -> u64 {
        self.published - self.answered
    }

    /// Whether the next frame may go out at `now`.
    pub fn open(&mut self, now: Instant) -> bool {
        if self.in_flight() < self.max_in_flight {
            return true;
        }
        if now.saturating_duration_since(self.progress) >= self.timeout {
            self.answered += 1;
            self.timed_out += 1;
            self.progress = now;
            tracing::warn!(
                "no message on the pace topic for {:?}: giving up on one frame in flight",
                self.timeout
            );
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pace_gate_bounds_frames_in_flight_and_times_out() {
        let t0 = Instant::now();
        let mut g = PaceGate::new(2, Duration::from_secs(10));
        assert!(g.open(t0));
        g.published(t0);
        assert!(g.open(t0));
        g.published(t0);
        assert!(!g.open(t0), "two frames in flight");
        g.answered(t0 + Duration::from_secs(1));
        assert!(g.open(t0 + Duration::from_secs(1)));
        g.published(t0 + Duration::from_secs(1));
        assert_eq!(g.in_flight(), 2);
        assert!(!g.open(t0 + Duration::from_secs(5)));
        // Ten seconds without progress: the oldest frame is given up on.
        assert!(g.open(t0 + Duration::from_secs(11)));
        assert_eq!((g.in_flight(), g.timed_out), (1, 1));
        // Answers never exceed what was published.
        for _ in 0..5 {
            g.answered(t0 + Duration::from_secs(12));
        }
        assert_eq!(g.in_flight(), 0);
    }

    #[test]
    fn listener_gate_waits_for_settled_counts() {
        let mut g = ListenerGate::new(2);
        assert!(!g.open([1, 1, 1, 1, 1]));
        assert!(!g.open([2, 2, 2, 2, 2]), "counts just changed");
        assert!(ListenerGate::new(0).open([0; 5]));
    }
}
