//! Exact-time synchronisation of several topics (message_filters' ExactTime policy): stages
//! downstream of the sensor pair messages by identical header stamps, since every stage stamps
//! its output with the stamp of the depth frame it came from. Incomplete sets older than
//! `max_pending` newer stamps are dropped and counted, so a lost message costs one frame, not
//! memory.
use crate::convert::stamp_from_time;
use arlight_core::Stamp;
use std::collections::BTreeMap;

/// A message that belongs to one frame: the stamp in its header is the stamp of the depth frame
/// it came from, the key [`ExactSync`] pairs parts by.
pub trait Stamped {
    /// The header stamp, exactly ([`stamp_from_time`]).
    fn stamp(&self) -> Stamp;
}

/// [`Stamped`] for message types whose `header` is a `std_msgs/Header`.
macro_rules! stamped_by_header {
    ($($t:ty),+ $(,)?) => {
        $(impl Stamped for $t {
            fn stamp(&self) -> Stamp {
                stamp_from_time(&self.header.stamp)
            }
        })+
    };
}

stamped_by_header!(
    r2r::sensor_msgs::msg::Image,
    r2r::sensor_msgs::msg::CameraInfo,
    r2r::geometry_msgs::msg::PoseStamped,
    r2r::arlight_msgs::msg::GBuffer,
    r2r::arlight_msgs::msg::GBufferArray,
    r2r::arlight_msgs::msg::LightEstimate,
);

/// What [`ExactSync::drain`] took from one subscription.
#[derive(Debug, Default)]
pub struct Drained {
    /// The stamps of the messages taken, in arrival order.
    pub stamps: Vec<Stamp>,
    /// Messages dropped as malformed.
    pub malformed: usize,
}

/// Collects up to `N` parts per stamp; a set is complete when every required part is present.
pub struct ExactSync<T, const N: usize> {
    pending: BTreeMap<Stamp, [Option<T>; N]>,
    required: [bool; N],
    max_pending: usize,
    dropped: usize,
}

impl<T, const N: usize> ExactSync<T, N> {
    /// `required[i]` says whether part i must be present for a set to complete.
    pub fn new(required: [bool; N], max_pending: usize) -> Self {
        Self {
            pending: BTreeMap::new(),
            required,
            max_pending: max_pending.max(1),
            dropped: 0,
        }
    }

    /// Adds part `slot` of the set at `stamp`; returns the complete set when this completed it.
    /// A duplicate part replaces the earlier one (a republished message).
    pub fn add(&mut self, stamp: Stamp, slot: usize, part: T) -> Option<(Stamp, [Option<T>; N])> {
        let entry = self
            .pending
            .entry(stamp)
            .or_insert_with(|| std::array::from_fn(|_| None));
        entry[slot] = Some(part);
        let complete = entry
            .iter()
            .zip(&self.required)
            .all(|(p, &req)| p.is_some() || !req);
        let done = if complete {
            self.pending.remove(&stamp).map(|set| (stamp, set))
        } else {
            None
        };
        while self.pending.len() > self.max_pending {
            self.pending.pop_first();
            self.dropped += 1;
        }
        done
    }

    /// Takes the oldest set that has every required part but lacks optional ones, once `newer`
    /// complete-or-not sets exist after it (the optional producer did not answer in time).
    pub fn take_stale(&mut self, newer: usize) -> Option<(Stamp, [Option<T>; N])> {
        if self.pending.len() <= newer {
            return None;
        }
        let (&stamp, set) = self.pending.iter().next()?;
        let ready = set
            .iter()
            .zip(&self.required)
            .all(|(p, &req)| p.is_some() || !req);
        ready.then(|| (stamp, self.pending.remove(&stamp).expect("key just seen")))
    }

    /// Moves every message `stream` has ready into part `slot` at its header stamp, converting
    /// each with `conv`, and appends the sets this completed to `ready`. Returns the stamps taken
    /// and how many messages were malformed (each logged and dropped: one bad message costs its
    /// frame, not the node).
    pub fn drain<M: Stamped, E: std::fmt::Display>(
        &mut self,
        stream: &mut (impl futures::Stream<Item = M> + Unpin),
        slot: usize,
        conv: impl Fn(&M) -> Result<T, E>,
        ready: &mut Vec<(Stamp, [Option<T>; N])>,
    ) -> Drained {
        use futures::{FutureExt, StreamExt};
        let mut drained = Drained::default();
        while let Some(Some(m)) = stream.next().now_or_never() {
            match conv(&m) {
                Ok(part) => {
                    let t = m.stamp();
                    drained.stamps.push(t);
                    ready.extend(self.add(t, slot, part));
                }
                Err(e) => {
                    drained.malformed += 1;
                    tracing::warn!("dropping a malformed message: {e}");
                }
            }
        }
        drained
    }

    /// Sets dropped incomplete so far.
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    /// Makes part `slot` required or optional (a producer appeared or went away).
    pub fn set_required(&mut self, slot: usize, required: bool) {
        self.required[slot] = required;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(nanos: i64) -> Stamp {
        Stamp::from_nanos(nanos)
    }

    #[test]
    fn pairs_only_identical_stamps() {
        let mut s: ExactSync<&str, 2> = ExactSync::new([true, true], 10);
        assert!(s.add(t(100), 0, "color@100").is_none());
        assert!(s.add(t(101), 1, "depth@101").is_none());
        let (stamp, set) = s.add(t(100), 1, "depth@100").unwrap();
        assert_eq!(stamp, t(100));
        assert_eq!(set, [Some("color@100"), Some("depth@100")]);
    }

    #[test]
    fn old_incomplete_sets_are_dropped_and_counted() {
        let mut s: ExactSync<u32, 2> = ExactSync::new([true, true], 3);
        for n in 0..5 {
            s.add(t(n), 0, n as u32);
        }
        assert_eq!(s.dropped(), 2);
        assert!(
            s.add(t(0), 1, 0).is_none(),
            "stamp 0 was evicted; a late part starts a new set"
        );
        assert!(s.add(t(4), 1, 4).is_some());
    }

    #[test]
    fn optional_part_times_out_as_stale() {
        // color, depth required; Gv optional.
        let mut s: ExactSync<u8, 3> = ExactSync::new([true, true, false], 10);
        s.set_required(2, true);
        assert!(s.add(t(1), 0, 0).is_none());
        assert!(s.add(t(1), 1, 1).is_none(), "Gv required while fusion runs");
        assert!(s.take_stale(2).is_none());
        s.add(t(2), 0, 0);
        s.add(t(3), 0, 0);
        s.set_required(2, false);
        let (stamp, set) = s.take_stale(2).unwrap();
        assert_eq!((stamp, set), (t(1), [Some(0), Some(1), None]));
        let time = r2r::builtin_interfaces::msg::Time { sec: 2, nanosec: 5 };
        assert_eq!(stamp_from_time(&time), t(2_000_000_005));
    }
}
