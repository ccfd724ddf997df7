//! One tick's intake of a node that pairs its inputs by stamp: each subscription is drained into
//! the node's [`ExactSync`] and what it took is recorded in the node's [`Monitor`] in the same
//! call, so every input of every synchronised node counts its frames and its malformed messages
//! by one rule.
use crate::diagnostics::Monitor;
use crate::sync::{ExactSync, Stamped};
use arlight_core::Stamp;

/// A set of parts that completed, at its stamp.
pub type Set<T, const N: usize> = (Stamp, [Option<T>; N]);

/// The sets completed while draining a node's subscriptions once.
pub struct Intake<'a, T, const N: usize> {
    sync: &'a mut ExactSync<T, N>,
    diag: &'a mut Monitor,
    ready: Vec<Set<T, N>>,
}

impl<'a, T, const N: usize> Intake<'a, T, N> {
    /// Starts a tick's intake into `sync`, recorded in `diag`.
    pub fn new(sync: &'a mut ExactSync<T, N>, diag: &'a mut Monitor) -> Self {
        Self {
            sync,
            diag,
            ready: Vec::new(),
        }
    }

    /// Drains every message `stream` has ready into part `slot`, converted by `conv`
    /// ([`ExactSync::drain`]), and records them as inputs and malformed messages on `topic`
    /// ([`Monitor::took`]). Returns how many were malformed, for the node's rejected count.
    pub fn take<M: Stamped, E: std::fmt::Display>(
        &mut self,
        topic: &str,
        stream: &mut (impl futures::Stream<Item = M> + Unpin),
        slot: usize,
        conv: impl Fn(&M) -> Result<T, E>,
    ) -> usize {
        let drained = self.sync.drain(stream, slot, conv, &mut self.ready);
        self.diag.took(topic, &drained)
    }

    /// The sets completed this tick, oldest completion first; records how many incomplete sets
    /// the synchroniser has dropped so far.
    pub fn finish(self) -> Vec<Set<T, N>> {
        self.diag.dropped(self.sync.dropped());
        self.ready
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convert;
    use arlight_core::DepthImage;
    use std::time::Instant;

    fn depth_msg(stamp: Stamp, metres: f32) -> r2r::sensor_msgs::msg::Image {
        convert::depth_mm_msg(&DepthImage::filled(4, 3, metres), stamp, "cam")
    }

    #[test]
    fn a_malformed_message_is_counted_and_the_good_one_reaches_the_sync() {
        let good = depth_msg(Stamp::from_nanos(1_000_000_000), 1.5);
        let mut bad = depth_msg(Stamp::from_nanos(2_000_000_000), 2.0);
        bad.data.truncate(5); // fewer bytes than height × step
        let mut stream = futures::stream::iter(vec![good, bad]);
        // Depth required, a second part optional: the good frame completes its set alone.
        let mut sync: ExactSync<DepthImage, 2> = ExactSync::new([true, false], 10);
        let mut diag = Monitor::new("test");
        let mut rejected = 0;

        let mut intake = Intake::new(&mut sync, &mut diag);
        rejected += intake.take(
            "camera/depth/image",
            &mut stream,
            0,
            convert::depth_from_msg,
        );
        let ready = intake.finish();

        assert_eq!(
            rejected, 1,
            "the malformed message is the caller's rejected count"
        );
        assert_eq!(ready.len(), 1, "only the good message completes a set");
        let (stamp, [depth, other]) = &ready[0];
        assert_eq!(*stamp, Stamp::from_nanos(1_000_000_000));
        assert!(other.is_none());
        let depth = depth.as_ref().expect("the good depth frame");
        assert_eq!((depth.width(), depth.height()), (4, 3));
        assert_eq!(*depth.get(3, 2), 1.5);

        let s = &diag.report(Instant::now())[0];
        let value = |key: &str| {
            s.values
                .iter()
                .find(|kv| kv.key == key)
                .map(|kv| kv.value.clone())
        };
        assert_eq!(value("inputs_total").as_deref(), Some("1"), "{s:?}");
        assert_eq!(value("malformed_total").as_deref(), Some("1"), "{s:?}");
        assert!(
            s.message.contains("1 on camera/depth/image"),
            "the status names the topic: {}",
            s.message
        );
    }
}
