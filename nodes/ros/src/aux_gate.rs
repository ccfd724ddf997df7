//! Pairs each frame with fusion's auxiliary buffers of that frame, as the one-process pipeline
//! does. The sets (`fusion/aux_gbuffers`) travel apart from Gr and the light estimate, and a set
//! may arrive after the frame it belongs to: `fusion/status` says per frame whether a set of that
//! stamp is coming (`aux_updated`), so a frame waits for its status and that set while a fusion
//! node runs, then takes the newest set made at or before its stamp. The illumination and
//! compositor nodes both use it, so the light estimate and the AR frame of a frame see the same
//! auxiliary views.
use crate::convert::stamp_from_time;
use crate::local::Inlet;
use crate::qos;
use crate::runner::StageNode;
use crate::sync::Stamped;
use arlight_core::GBuffer;
use arlight_core::Stamp;
use futures::{FutureExt, Stream, StreamExt};
use r2r::arlight_msgs::msg::GBuffer as GBufferMsg;
use r2r::arlight_msgs::msg::{GBufferArray, TrackingStatus};
use serde::{de::DeserializeOwned, Serialize};
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a node that pairs Gr with fusion's auxiliary sets subscribes to, after its publishers
/// ([`StageNode::advertised`]): Gr and the sets (in memory from hosted nodes), and fusion's
/// statuses, keep-all so none is pushed out of a short reader history while the node is busy.
pub struct GrInputs {
    pub gr: Inlet<GBufferMsg, GBuffer>,
    pub aux: Inlet<GBufferArray, Vec<GBuffer>>,
    pub status: Box<dyn Stream<Item = TrackingStatus> + Unpin>,
}

impl GrInputs {
    pub fn subscribe<C: Serialize + DeserializeOwned, S>(
        sn: &mut StageNode<C, S>,
    ) -> Result<Self, r2r::Error> {
        sn.advertised();
        Ok(Self {
            gr: sn.inlet("filter/gbuffer", qos::lossless())?,
            aux: sn.inlet("fusion/aux_gbuffers", qos::latched())?,
            status: Box::new(sn.node.subscribe("fusion/status", qos::lossless())?),
        })
    }
}

/// How long a frame waits for its status and auxiliary set before it goes on with the newest
/// earlier set (a fusion node that stopped, a lost message).
pub const AUX_PATIENCE: Duration = Duration::from_secs(5);

/// Frames waiting for their auxiliary set, in arrival order, and the sets and statuses seen.
pub struct AuxGate<T, A = GBuffer> {
    /// Shared: every frame until the next set is handed the same buffers.
    sets: BTreeMap<Stamp, Arc<Vec<A>>>,
    due: BTreeMap<Stamp, bool>,
    /// Frames whose status said fusion lost the camera.
    lost: BTreeSet<Stamp>,
    waiting: VecDeque<(Instant, Stamp, T)>,
    in_use: Option<Stamp>,
    patience: Duration,
}

impl<T, A: Clone> AuxGate<T, A> {
    pub fn new(patience: Duration) -> Self {
        Self {
            sets: BTreeMap::new(),
            due: BTreeMap::new(),
            lost: BTreeSet::new(),
            waiting: VecDeque::new(),
            in_use: None,
            patience,
        }
    }

    /// Records that frame `stamp`'s status says a set is (`true`) or is not coming, and
    /// whether fusion lost the camera on it.
    pub fn status(&mut self, stamp: Stamp, aux_updated: bool, lost: bool) {
        self.due.insert(stamp, aux_updated);
        if lost {
            self.lost.insert(stamp);
        }
    }

    /// Whether frame `stamp`'s status said fusion lost the camera (false with no status: a
    /// graph without fusion tracks nothing to lose). Ask before [`AuxGate::next`] passes a
    /// later frame, which forgets it.
    pub fn tracking_lost(&self, stamp: Stamp) -> bool {
        self.lost.contains(&stamp)
    }

    /// Stores the auxiliary set made at frame `stamp`.
    pub fn set(&mut self, stamp: Stamp, set: Arc<Vec<A>>) {
        self.sets.insert(stamp, set);
    }

    /// Queues `item` of frame `stamp` until its set is here.
    pub fn push(&mut self, stamp: Stamp, item: T) {
        self.waiting.push_back((Instant::now(), stamp, item));
    }

    /// The oldest waiting frame whose set is here, or for which none is coming, with the newest
    /// set at or before its stamp (empty before the first). While no fusion node runs
    /// (`fusion_up` false) nothing is awaited; a frame that waited longer than the patience goes
    /// on with what there is, with a warning. Frames leave in the order they came.
    pub fn next(&mut self, fusion_up: bool) -> Option<(Stamp, T, Arc<Vec<A>>)> {
        let &(since, stamp, _) = self.waiting.front()?;
        let ready = !fusion_up
            || match self.due.get(&stamp) {
                Some(&coming) => !coming || self.sets.contains_key(&stamp),
                None => false,
            };
        if !ready {
            if since.elapsed() < self.patience {
                return None;
            }
            tracing::warn!(
                "frame {stamp}: its auxiliary buffers did not arrive within {:?}; using the newest earlier set",
                self.patience
            );
        }
        let (_, stamp, item) = self.waiting.pop_front()?;
        self.due = self.due.split_off(&stamp);
        self.lost = self.lost.split_off(&stamp);
        let (key, set) = self.newest_at_or_before(stamp);
        if key != self.in_use {
            let from = key.map_or_else(|| "none".to_owned(), |k| k.to_string());
            tracing::info!("frame {stamp} and later: auxiliary buffers of {from}");
            self.in_use = key;
        }
        Some((stamp, item, set))
    }

    /// The newest set made at or before `stamp`, forgetting the older ones no later frame can
    /// want.
    fn newest_at_or_before(&mut self, stamp: Stamp) -> (Option<Stamp>, Arc<Vec<A>>) {
        let Some(&key) = self.sets.range(..=stamp).next_back().map(|(k, _)| k) else {
            return (None, Arc::default());
        };
        self.sets = self.sets.split_off(&key);
        (Some(key), Arc::clone(&self.sets[&key]))
    }
}

impl<T> AuxGate<T> {
    /// Takes in every auxiliary set and status the subscriptions have ready; a malformed set is
    /// logged and dropped. Returns how many sets were malformed.
    pub fn drain(&mut self, inputs: &mut GrInputs) -> usize {
        let (sets, statuses) = (&mut inputs.aux, &mut inputs.status);
        let mut malformed = 0;
        while let Some(Some(m)) = sets.next().now_or_never() {
            match m.value(|m| crate::convert::gbuffer_array_from_msg(m).map(|(b, _)| b)) {
                Ok(buffers) => self.set(m.stamp(), buffers),
                Err(e) => {
                    malformed += 1;
                    tracing::warn!("ignoring malformed auxiliary buffers: {e}");
                }
            }
        }
        while let Some(Some(m)) = statuses.next().now_or_never() {
            let lost = m.status == TrackingStatus::LOST as u8;
            self.status(stamp_from_time(&m.header.stamp), m.aux_updated, lost);
        }
        malformed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(nanos: i64) -> Stamp {
        Stamp::from_nanos(nanos)
    }

    fn set(n: usize) -> Vec<usize> {
        vec![n; n]
    }

    #[test]
    fn a_frame_takes_the_newest_set_at_or_before_its_stamp() {
        let mut g: AuxGate<&str, usize> = AuxGate::new(Duration::from_secs(60));
        for (stamp, n) in [(10, 1), (20, 2), (30, 3)] {
            g.set(t(stamp), set(n).into());
        }
        for (stamp, item) in [(5, "a"), (25, "b"), (30, "c"), (31, "d")] {
            g.push(t(stamp), item);
        }
        assert_eq!(g.next(false), Some((t(5), "a", Default::default())));
        assert_eq!(g.next(false), Some((t(25), "b", set(2).into())));
        assert_eq!(g.sets.keys().copied().collect::<Vec<_>>(), [t(20), t(30)]);
        assert_eq!(g.next(false), Some((t(30), "c", set(3).into())));
        assert_eq!(g.next(false), Some((t(31), "d", set(3).into())));
        assert_eq!(g.next(false), None);
    }

    #[test]
    fn while_fusion_runs_a_frame_waits_for_its_own_set() {
        let mut g: AuxGate<&str, usize> = AuxGate::new(Duration::from_secs(60));
        g.set(t(10), set(1).into());
        g.push(t(20), "gr@20");
        assert_eq!(g.next(true), None, "no status for frame 20 yet");
        g.status(t(20), true, false);
        assert_eq!(g.next(true), None, "its set is announced but not here");
        g.set(t(20), set(2).into());
        assert_eq!(g.next(true), Some((t(20), "gr@20", set(2).into())));
        g.push(t(30), "gr@30");
        g.status(t(30), false, true);
        assert!(g.tracking_lost(t(30)) && !g.tracking_lost(t(20)));
        assert_eq!(
            g.next(true),
            Some((t(30), "gr@30", set(2).into())),
            "no set is coming"
        );
    }

    #[test]
    fn a_frame_whose_set_is_lost_goes_on_after_the_patience() {
        let mut g: AuxGate<&str, usize> = AuxGate::new(Duration::ZERO);
        g.set(t(10), set(1).into());
        g.push(t(20), "gr@20");
        g.status(t(20), true, false);
        assert_eq!(g.next(true), Some((t(20), "gr@20", set(1).into())));
    }
}
