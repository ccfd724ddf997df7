//! The loop every stage node runs ([`drive`]), so start-up aside a node is only what is its own:
//! it subscribes and advertises in its `run`, then supplies its inputs, the frames they complete
//! and what it publishes for each ([`StageLoop`]). Serving ROS events, taking the stage rebuilt
//! for a parameter set at run time, dropping frames while a managed node is not active and
//! stopping on shutdown are the driver's, and so the same in every node (nvblox_ros's node:
//! initialise, subscribe, advertise, tick).
use crate::runner::{NodeError, StageNode};
use futures::Stream;
use serde::{de::DeserializeOwned, Serialize};
use std::time::Duration;

/// A subscription a node keeps beside its stage: r2r's stream, boxed so it can be a field.
pub type Subscription<M> = Box<dyn Stream<Item = M> + Unpin>;

/// What a stage node does in [`drive`]'s loop, each tick: take in what its subscriptions have
/// ready, hand over the frames that completed one by one, process each, record its counts.
pub trait StageLoop: Sized {
    /// The stage section of the parameter file.
    type Config: Serialize + DeserializeOwned;
    /// What a parameter change at run time rebuilds ([`StageNode::accept_live_changes`]); `()`
    /// for a node whose parameters are read-only.
    type Stage;
    /// One complete input set.
    type Frame;
    /// What `run` returns once the node stopped.
    type Output;

    /// How long each tick first serves ROS events (it returns early when one arrives). A source
    /// that serves while it waits for its frames' time (the sensor) spins in
    /// [`StageLoop::next_frame`] instead.
    const SPIN: Duration = Duration::from_millis(50);

    /// Takes in what the subscriptions have ready, also while a managed node is not active.
    fn take_inputs(
        &mut self,
        _sn: &mut StageNode<Self::Config, Self::Stage>,
        _stage: &mut Self::Stage,
    ) -> Result<(), NodeError> {
        Ok(())
    }

    /// The next frame this tick's inputs completed; `None` ends the tick.
    fn next_frame(
        &mut self,
        sn: &mut StageNode<Self::Config, Self::Stage>,
    ) -> Result<Option<Self::Frame>, NodeError>;

    /// Runs the stage on `frame` and publishes what came of it.
    fn process(
        &mut self,
        sn: &mut StageNode<Self::Config, Self::Stage>,
        stage: &mut Self::Stage,
        frame: Self::Frame,
    ) -> Result<(), NodeError>;

    /// A parameter change rebuilt the stage, now in force: the node logs what starts over (from
    /// its own module, the log target people filter on).
    fn rebuilt(&mut self) {}

    /// Records the node's counts for its statuses, after each tick.
    fn tally(&mut self, _sn: &mut StageNode<Self::Config, Self::Stage>) {}

    /// Logs what the node did; its result is `run`'s.
    fn stopped(self) -> Self::Output;
}

/// Runs `node` with its started `sn` and `stage` until shutdown. Whether a managed node is
/// active is read once a tick, after its inputs are in, so the frames of a tick are all
/// processed or all dropped, also where processing serves events that change the state (fusion
/// waiting for a light estimate). A node that is not active takes its inputs in and drops them,
/// so it holds no backlog for when it is activated again.
pub fn drive<L: StageLoop>(
    mut sn: StageNode<L::Config, L::Stage>,
    mut stage: L::Stage,
    mut node: L,
) -> Result<L::Output, NodeError> {
    while !sn.shutting_down() {
        sn.spin(L::SPIN);
        if let Some(rebuilt) = sn.take_rebuilt() {
            stage = rebuilt;
            node.rebuilt();
        }
        node.take_inputs(&mut sn, &mut stage)?;
        let active = sn.active();
        while let Some(frame) = node.next_frame(&mut sn)? {
            if active {
                node.process(&mut sn, &mut stage, frame)?;
            }
        }
        node.tally(&mut sn);
    }
    sn.linger_if_finalized();
    Ok(node.stopped())
}
