//! In-memory hand-off between the nodes one `arlight container` hosts. A G-buffer is ~7 MB:
//! through DDS it is copied into a message, serialised, deserialised and copied out again for
//! every subscriber. Between hosted nodes an [`Outlet`] hands the stage's value itself (an
//! `Arc`) to each hosted subscriber, and converts and publishes on DDS only while a subscriber
//! outside the process listens (or always, for a latched topic, so a late joiner gets the last
//! message). A hosted node subscribes through [`subscribe`]: in memory where a hosted node
//! publishes the topic (by its graph name, [`remap`]), on DDS otherwise. Each topic keeps its DDS
//! publisher either way, so the graph looks the same to `ros2 topic`, recorders and the nodes'
//! own `has_publisher` checks.
//!
//! Which topics travel in memory is decided when a node subscribes, so a container first lets
//! every hosted node create its publishers ([`advertised`]) before any subscribes; a node of
//! its own process never waits there.
pub mod remap;

use crate::sync::Stamped;
use arlight_core::Stamp;
use futures::channel::mpsc::{unbounded, UnboundedSender};
use futures::{Stream, StreamExt};
use std::any::Any;
use std::collections::HashMap;
use std::marker::PhantomData;
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// One message handed over in memory: the stage's value with its header's stamp and frame.
pub struct Local<T> {
    pub stamp: Stamp,
    pub frame_id: String,
    pub value: Arc<T>,
}

impl<T> Clone for Local<T> {
    fn clone(&self) -> Self {
        Self {
            stamp: self.stamp,
            frame_id: self.frame_id.clone(),
            value: Arc::clone(&self.value),
        }
    }
}

impl<T> Stamped for Local<T> {
    fn stamp(&self) -> Stamp {
        self.stamp
    }
}

/// A message from DDS (`M`) or handed over in memory (`T`).
pub enum Inbound<M, T> {
    Dds(M),
    Local(Local<T>),
}

impl<M, T> Inbound<M, T> {
    /// The stage's value: converted from the DDS message by `from_msg`, or the one handed over.
    pub fn value<E>(&self, from_msg: impl FnOnce(&M) -> Result<T, E>) -> Result<Arc<T>, E> {
        match self {
            Inbound::Dds(m) => from_msg(m).map(Arc::new),
            Inbound::Local(l) => Ok(Arc::clone(&l.value)),
        }
    }
}

impl<T> Inbound<r2r::arlight_msgs::msg::GBuffer, T> {
    /// The frame of the G-buffer's header.
    pub fn frame_id(&self) -> &str {
        match self {
            Inbound::Dds(m) => &m.header.frame_id,
            Inbound::Local(l) => &l.frame_id,
        }
    }
}

impl<M: Stamped, T> Stamped for Inbound<M, T> {
    fn stamp(&self) -> Stamp {
        match self {
            Inbound::Dds(m) => m.stamp(),
            Inbound::Local(l) => l.stamp,
        }
    }
}

/// A subscription's messages, whichever way they come.
pub type Inlet<M, T> = Box<dyn Stream<Item = Inbound<M, T>> + Unpin>;

/// A topic's hosted publishers and subscribers.
#[derive(Default)]
struct Topic {
    publishers: usize,
    /// `UnboundedSender<Local<T>>` of each hosted subscriber.
    subscribers: Vec<Box<dyn Any + Send>>,
    /// The last message of a latched topic (a `Local<T>`).
    last: Option<Box<dyn Any + Send>>,
}

fn topics() -> &'static Mutex<HashMap<String, Topic>> {
    static TOPICS: OnceLock<Mutex<HashMap<String, Topic>>> = OnceLock::new();
    TOPICS.get_or_init(Default::default)
}

/// (nodes the container hosts, nodes that have created their publishers).
fn hosting() -> &'static (Mutex<(usize, usize)>, Condvar) {
    static HOSTING: OnceLock<(Mutex<(usize, usize)>, Condvar)> = OnceLock::new();
    HOSTING.get_or_init(Default::default)
}

/// Called by a container before it starts its `nodes` hosted nodes: from now on topics between
/// them travel in memory.
pub fn host(nodes: usize) {
    hosting().0.lock().unwrap_or_else(|e| e.into_inner()).0 = nodes;
}

/// True in a container process.
pub fn hosted() -> bool {
    hosting().0.lock().unwrap_or_else(|e| e.into_inner()).0 > 0
}

/// A hosted node has created its publishers: wait (at most `patience`, or until `stop` says
/// the process is stopping) for every hosted node to have, so subscriptions see them all.
pub fn advertised(patience: Duration, stop: impl Fn() -> bool) {
    let (lock, cv) = hosting();
    let mut state = lock.lock().unwrap_or_else(|e| e.into_inner());
    if state.0 == 0 {
        return;
    }
    state.1 += 1;
    cv.notify_all();
    let deadline = Instant::now() + patience;
    while state.1 < state.0 && !stop() {
        let now = Instant::now();
        if now >= deadline {
            tracing::warn!(
                "{} of {} hosted nodes have made their publishers after {patience:?}; subscribing now (topics of the others go through DDS)",
                state.1,
                state.0
            );
            return;
        }
        let wait = (deadline - now).min(Duration::from_millis(100));
        state = cv
            .wait_timeout(state, wait)
            .unwrap_or_else(|e| e.into_inner())
            .0;
    }
}

/// A topic's publisher: in memory to hosted subscribers, on DDS to the rest.
pub struct Outlet<T, M>
where
    M: r2r::WrappedTypesupport,
{
    dds: r2r::Publisher<M>,
    /// The graph name, when hosted (`None`: a node of its own process, DDS only).
    name: Option<String>,
    latched: bool,
    _value: PhantomData<fn(T)>,
}

impl<T: Send + Sync + 'static, M: r2r::WrappedTypesupport + 'static> Outlet<T, M> {
    /// Publishes `topic` (graph name `name`) with `dds` beside the in-memory hand-off.
    pub fn new(dds: r2r::Publisher<M>, name: String, latched: bool) -> Self {
        let name = hosted().then(|| {
            let mut topics = topics().lock().unwrap_or_else(|e| e.into_inner());
            topics.entry(name.clone()).or_default().publishers += 1;
            name
        });
        Self {
            dds,
            name,
            latched,
            _value: PhantomData,
        }
    }

    /// Hands `value` to the hosted subscribers and, where someone outside listens (always when
    /// latched), publishes `to_msg(value)` on DDS.
    pub fn publish(&self, value: Local<T>, to_msg: impl FnOnce(&Local<T>) -> M) -> r2r::Result<()> {
        if let Some(name) = &self.name {
            let mut topics = topics().lock().unwrap_or_else(|e| e.into_inner());
            if let Some(topic) = topics.get_mut(name) {
                // A subscriber whose receiver is gone (its node stopped) is dropped.
                topic.subscribers.retain(|s| {
                    s.downcast_ref::<UnboundedSender<Local<T>>>()
                        .is_none_or(|s| s.unbounded_send(value.clone()).is_ok())
                });
                if self.latched {
                    topic.last = Some(Box::new(value.clone()));
                }
            }
        }
        if self.latched || self.dds.get_inter_process_subscription_count()? > 0 {
            self.dds.publish(&to_msg(&value))?;
        }
        Ok(())
    }
}

/// Subscribes node `n` to `topic` (graph name `name`): in memory when a hosted node publishes
/// it, else on DDS with `qos`. A latched topic hands a new hosted subscriber its last message.
pub fn subscribe<M, T>(
    n: &mut r2r::Node,
    topic: &str,
    name: &str,
    qos: r2r::QosProfile,
) -> r2r::Result<Inlet<M, T>>
where
    M: r2r::WrappedTypesupport + Send + 'static,
    T: Send + Sync + 'static,
{
    if hosted() {
        let mut topics = topics().lock().unwrap_or_else(|e| e.into_inner());
        if let Some(t) = topics.get_mut(name).filter(|t| t.publishers > 0) {
            let (tx, rx) = unbounded::<Local<T>>();
            if let Some(last) = t.last.as_ref().and_then(|l| l.downcast_ref::<Local<T>>()) {
                let _ = tx.unbounded_send(last.clone());
            }
            t.subscribers.push(Box::new(tx));
            tracing::info!("{name}: in memory from the hosted publisher");
            return Ok(Box::new(rx.map(Inbound::Local)));
        }
    }
    Ok(Box::new(n.subscribe::<M>(topic, qos)?.map(Inbound::Dds)))
}
