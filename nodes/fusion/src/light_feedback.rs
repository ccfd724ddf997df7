//! Which light estimate places the light-view auxiliary buffer (Section 5.1: occluders between
//! the scene and the light, y2 of Fig. 5a). The estimate comes back from the illumination stage,
//! the one edge of the graph that points upstream, so it arrives a few frames late and at a time
//! that depends on load. To make the light view — and every estimate made with it — the same
//! whatever the timing, the view of frame k uses the trusted estimate of frame k − `lag` (or the
//! newest trusted one before it), never "whatever has arrived". The fusion node waits for that
//! estimate when it is late; the one-process pipeline always has it.
use arlight_core::Stamp;
use glam::DVec3;
use std::collections::{BTreeMap, VecDeque};

#[derive(Debug, Clone)]
pub struct LightFeedback {
    lag: usize,
    /// Stamps of the last `lag` frames fused, oldest first.
    fused: VecDeque<Stamp>,
    /// Estimates that came back, by frame: `Some` toward the light (world), `None` untrusted.
    estimates: BTreeMap<Stamp, Option<DVec3>>,
}

impl LightFeedback {
    /// `lag` ≥ 1 frames between an estimate's frame and the light view it places.
    pub fn new(lag: u32) -> Self {
        Self {
            lag: lag.max(1) as usize,
            fused: VecDeque::new(),
            estimates: BTreeMap::new(),
        }
    }

    /// The frame whose estimate the next fused frame wants, once `lag` frames have been fused.
    fn wanted(&self) -> Option<Stamp> {
        (self.fused.len() == self.lag).then(|| self.fused[0])
    }

    /// The estimate of frame `stamp` came back; `direction` is `None` when it is not to be
    /// trusted (confidence 0).
    pub fn offer(&mut self, stamp: Stamp, direction: Option<DVec3>) {
        self.estimates.insert(stamp, direction);
    }

    /// Whether the next frame's wanted estimate is in (or none is wanted yet): a node that is
    /// about to build a light view waits while this is false.
    pub fn has_wanted(&self) -> bool {
        self.wanted()
            .is_none_or(|w| self.estimates.range(w..).next().is_some())
    }

    /// The direction for the light view of frame `stamp`, which is fused now: the newest
    /// trusted estimate at or before the wanted frame, with the stamp of its frame.
    pub fn next_frame(&mut self, stamp: Stamp) -> Option<(Stamp, DVec3)> {
        let direction = self.wanted().and_then(|w| {
            self.estimates
                .range(..=w)
                .rev()
                .find_map(|(k, d)| d.map(|d| (*k, d)))
        });
        // Forget what no later frame can want: estimates before the newest trusted one at or
        // before the wanted frame.
        if let Some(w) = self.wanted() {
            if let Some((&k, _)) = self.estimates.range(..=w).rev().find(|(_, d)| d.is_some()) {
                self.estimates = self.estimates.split_off(&k);
            }
        }
        self.fused.push_back(stamp);
        if self.fused.len() > self.lag {
            self.fused.pop_front();
        }
        direction
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_view_of_frame_k_uses_the_estimate_of_frame_k_minus_lag() {
        let mut f = LightFeedback::new(2);
        let d = |i: u32| Some(DVec3::new(i as f64, 0.0, 1.0));
        let t = Stamp::from_secs_f64;
        let next = |f: &mut LightFeedback, s: f64| f.next_frame(t(s)).map(|(_, d)| d);
        // Frames 0 and 1: nothing wanted yet.
        assert!(f.has_wanted());
        assert_eq!(next(&mut f, 0.0), None);
        f.offer(t(0.0), d(0));
        assert_eq!(next(&mut f, 1.0), None);
        // Frame 2 wants frame 0's estimate, even though frame 1's has come back as well.
        f.offer(t(1.0), d(1));
        assert!(f.has_wanted());
        assert_eq!(next(&mut f, 2.0), d(0));
        // Frame 3 wants frame 1's: there.
        assert_eq!(next(&mut f, 3.0), d(1));
        // Frame 4 wants frame 2's, which is late: the node waits; fused anyway, it falls back
        // to the newest trusted one before it.
        assert!(!f.has_wanted());
        assert_eq!(next(&mut f, 4.0), d(1));
        // Frame 3's estimate was untrusted: frame 5 falls back to frame 1's.
        f.offer(t(2.0), None);
        f.offer(t(3.0), None);
        assert!(
            f.has_wanted(),
            "an untrusted estimate still counts as arrived"
        );
        assert_eq!(next(&mut f, 5.0), d(1));
    }
}
