//! The recorder node (`arlight record`): subscribes to topics raw, with a QoS that matches
//! their publishers ([`crate::qos::matching`], as rosbag2's recorder adapts), and hands every
//! message to a writer thread, so compressing and writing a chunk never delays taking the next
//! message from DDS. Topics named on the command line are subscribed when they appear; with
//! `all`, every topic that appears on the graph (polled, like rosbag2's discovery) is. SIGINT
//! finishes the bag; the open chunk is pushed to disk every `flush_interval`, so a killed
//! recorder leaves all but the last moments readable through `arlight bag reindex`.
use super::{absolute, now_ns, qos_to_bag, BagNodeError};
use arlight_bag::{BagMetadata, BagWriter, DefinitionSource, TopicSpec, WriterOptions};
use futures::{FutureExt, Stream, StreamExt};
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Bytes received but not yet written above which the recorder warns: the writer thread queues
/// without limit rather than drop, so a slow disk shows as memory.
const BACKLOG_WARNING: u64 = 1 << 30;

/// What to record and how.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Topics to record (relative names resolve in the node's namespace).
    pub topics: Vec<String>,
    /// Record every topic on the graph, including ones that appear later.
    pub all: bool,
    /// With `all`: also topics with a hidden (`_`-prefixed) name component.
    pub include_hidden: bool,
    /// The bag folder to create.
    pub output: PathBuf,
    pub writer: WriterOptions,
    /// How often the graph is searched for new topics and publishers.
    pub discovery_interval: Duration,
    /// How often the open chunk is pushed to disk.
    pub flush_interval: Duration,
}

impl RecordOptions {
    pub fn new(output: PathBuf) -> Self {
        RecordOptions {
            topics: Vec::new(),
            all: false,
            include_hidden: false,
            output,
            writer: WriterOptions::default(),
            discovery_interval: Duration::from_millis(100),
            flush_interval: Duration::from_secs(1),
        }
    }
}

/// Counts while recording (for a progress line) and at the end.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordStats {
    /// Topics subscribed.
    pub topics: usize,
    /// Messages taken from DDS.
    pub received: u64,
    /// Bytes of those messages.
    pub bytes: u64,
}

enum Command {
    Topic(Box<TopicSpec>),
    Message {
        topic: String,
        log_time: u64,
        data: Vec<u8>,
    },
    Flush,
}

type RawStream = Box<dyn Stream<Item = Vec<u8>> + Unpin + Send>;

struct Subscription {
    topic: String,
    stream: RawStream,
    /// The QoS subscribed with, chosen from the publishers seen first.
    qos: r2r::QosProfile,
    /// Publishers already checked against `qos` (by endpoint gid).
    checked: HashSet<Vec<u8>>,
}

/// Records until SIGINT/SIGTERM (or until `stop` returns true, checked every spin); returns the
/// finished bag's metadata and the counts. `progress` is called about ten times a second.
pub fn record(
    options: RecordOptions,
    mut stop: impl FnMut(&RecordStats) -> bool,
    mut progress: impl FnMut(&RecordStats),
) -> Result<(BagMetadata, RecordStats), BagNodeError> {
    if options.topics.is_empty() && !options.all {
        return Err(BagNodeError::Invalid(
            "nothing to record: name topics or pass --all".into(),
        ));
    }
    let shutdown = crate::runner::shutdown_flag();
    let writer = BagWriter::create(&options.output, options.writer.clone())?;
    let ctx = r2r::Context::create()?;
    let mut node = r2r::Node::create(ctx, "arlight_recorder", "")?;
    let namespace = node.namespace().unwrap_or_else(|_| "/".into());
    let wanted: HashSet<String> = options
        .topics
        .iter()
        .map(|t| resolve(&namespace, t))
        .collect();

    let (tx, rx) = mpsc::channel::<Command>();
    let backlog = Arc::new(AtomicU64::new(0));
    let thread = spawn_writer(writer, rx, backlog.clone());
    let mut backlog_warned = false;
    let mut definitions = DefinitionSource::from_env();
    let mut subs: Vec<Subscription> = Vec::new();
    let mut known: HashSet<String> = HashSet::new();
    let mut stats = RecordStats::default();
    let (mut last_discovery, mut last_flush, mut last_progress) =
        (None::<Instant>, Instant::now(), Instant::now());
    let send = |tx: &mpsc::Sender<Command>, c: Command| tx.send(c).map_err(|_| writer_ended());
    let mut waiting_logged = false;
    // Everything that takes messages, so that however it ends the writer thread is joined:
    // it finishes the bag, or its error (a full disk) is the one reported.
    let mut take = || -> Result<(), BagNodeError> {
        while !shutdown.load(Ordering::SeqCst) && !stop(&stats) {
            if last_discovery.is_none_or(|t| t.elapsed() >= options.discovery_interval) {
                last_discovery = Some(Instant::now());
                for (spec, stream, qos) in
                    discover(&mut node, &options, &wanted, &mut known, &mut definitions)
                {
                    tracing::info!(
                        "recording {} [{}], offered QoS {:?}",
                        spec.name,
                        spec.type_name,
                        spec.offered_qos_profiles
                            .first()
                            .map(|q| (q.reliability, q.durability))
                    );
                    subs.push(Subscription {
                        topic: spec.name.clone(),
                        stream,
                        qos,
                        checked: HashSet::new(),
                    });
                    send(&tx, Command::Topic(Box::new(spec)))?;
                    stats.topics = subs.len();
                }
                if !waiting_logged && subs.len() < wanted.len() {
                    let missing: Vec<&String> =
                        wanted.iter().filter(|t| !known.contains(*t)).collect();
                    tracing::info!("waiting for publishers of {missing:?}");
                    waiting_logged = true;
                }
            }
            if subs.is_empty() {
                // rcl_wait on an empty wait set fails and leaves rcutils' error state set.
                std::thread::sleep(Duration::from_millis(5));
            } else {
                node.spin_once(Duration::from_millis(5));
            }
            drain(&mut subs, &tx, &mut stats, &backlog)?;
            let queued = backlog.load(Ordering::Relaxed);
            if queued > BACKLOG_WARNING && !backlog_warned {
                tracing::warn!(
                "{} received but not yet written: the disk (or zstd) is slower than the topics; \
                 nothing is dropped, memory grows until it catches up",
                arlight_bag::info::format_size(queued)
            );
            }
            backlog_warned = queued > BACKLOG_WARNING;
            if last_flush.elapsed() >= options.flush_interval {
                check_late_publishers(&node, &mut subs);
                send(&tx, Command::Flush)?;
                last_flush = Instant::now();
            }
            if last_progress.elapsed() >= Duration::from_millis(100) {
                progress(&stats);
                last_progress = Instant::now();
            }
        }
        // Take what DDS already delivered before closing: spin without waiting until dry.
        for _ in 0..if subs.is_empty() { 0 } else { 1000 } {
            node.spin_once(Duration::ZERO);
            if drain(&mut subs, &tx, &mut stats, &backlog)? == 0 {
                break;
            }
        }
        progress(&stats);
        Ok(())
    };
    let taken = take();
    drop(tx);
    let written = thread
        .join()
        .map_err(|_| BagNodeError::WriterGone("it panicked".into()))?;
    // A send fails only because the writer thread ended, on the error it returns.
    let metadata = written?;
    taken?;
    Ok((metadata, stats))
}

/// What a send reports when the writer thread has ended; the thread's own error supersedes it.
fn writer_ended() -> BagNodeError {
    BagNodeError::WriterGone("it ended before the recording did".into())
}

/// Takes every message the last spin delivered; r2r queues at most one per subscription per
/// spin in a channel of ten, so draining after each spin loses nothing.
fn drain(
    subs: &mut [Subscription],
    tx: &mpsc::Sender<Command>,
    stats: &mut RecordStats,
    backlog: &AtomicU64,
) -> Result<usize, BagNodeError> {
    let mut n = 0;
    for s in subs.iter_mut() {
        while let Some(Some(data)) = s.stream.next().now_or_never() {
            stats.received += 1;
            stats.bytes += data.len() as u64;
            backlog.fetch_add(data.len() as u64, Ordering::Relaxed);
            n += 1;
            tx.send(Command::Message {
                topic: s.topic.clone(),
                log_time: now_ns(),
                data,
            })
            .map_err(|_| writer_ended())?;
        }
    }
    Ok(n)
}

/// New topics to record: wanted (or, with `all`, any) topics that now have a publisher.
fn discover(
    node: &mut r2r::Node,
    options: &RecordOptions,
    wanted: &HashSet<String>,
    known: &mut HashSet<String>,
    definitions: &mut DefinitionSource,
) -> Vec<(TopicSpec, RawStream, r2r::QosProfile)> {
    let Ok(graph) = node.get_topic_names_and_types() else {
        return Vec::new();
    };
    let mut names: Vec<(&String, &Vec<String>)> = graph.iter().collect();
    names.sort();
    let mut found = Vec::new();
    for (name, types) in names {
        let take =
            wanted.contains(name) || (options.all && (options.include_hidden || !is_hidden(name)));
        if !take || known.contains(name) {
            continue;
        }
        let Some(type_name) = types.first() else {
            continue;
        };
        let publishers = match node.get_publishers_info_by_topic(name, false) {
            Ok(p) if !p.is_empty() => p,
            _ => continue, // only subscribers so far: wait for a publisher and its QoS
        };
        known.insert(name.clone());
        if types.len() > 1 {
            tracing::warn!("{name} has several types {types:?}: recording {type_name}");
        }
        let offered: Vec<&r2r::QosProfile> = publishers.iter().map(|p| &p.qos_profile).collect();
        let qos = crate::qos::matching(&offered);
        let stream = match node.subscribe_raw(name, type_name, qos.clone()) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!(
                    "not recording {name}: cannot subscribe to type {type_name} ({e}); is its \
                     package in the prefix this program was built against?"
                );
                continue;
            }
        };
        let spec = TopicSpec {
            name: name.clone(),
            type_name: type_name.clone(),
            offered_qos_profiles: offered.iter().map(|q| qos_to_bag(q)).collect(),
            definition: definitions.full_text(type_name),
        };
        found.push((spec, Box::new(stream) as RawStream, qos));
    }
    found
}

/// Warns about publishers that appeared after a topic was subscribed and whose QoS does not
/// match the subscription (DDS silently delivers nothing from them): the recorder picks a
/// topic's QoS once, from the publishers it sees first, as rosbag2's does.
fn check_late_publishers(node: &r2r::Node, subs: &mut [Subscription]) {
    for s in subs.iter_mut() {
        let Ok(publishers) = node.get_publishers_info_by_topic(&s.topic, false) else {
            continue;
        };
        for p in publishers {
            if !s.checked.insert(p.endpoint_gid.to_vec()) {
                continue;
            }
            if let Some(why) = incompatible(&s.qos, &p.qos_profile) {
                tracing::warn!(
                    "{}: publisher {}/{} offers {why}; its messages are not recorded. Restart \
                     the recording to pick a QoS that matches every publisher",
                    s.topic,
                    p.node_namespace.trim_end_matches('/'),
                    p.node_name
                );
            }
        }
    }
}

/// Why a publisher offering `offered` cannot deliver to a subscription with `sub`.
fn incompatible(sub: &r2r::QosProfile, offered: &r2r::QosProfile) -> Option<&'static str> {
    use r2r::qos::{DurabilityPolicy, ReliabilityPolicy};
    if sub.reliability == ReliabilityPolicy::Reliable
        && offered.reliability == ReliabilityPolicy::BestEffort
    {
        Some("best effort to this reliable subscription")
    } else if sub.durability == DurabilityPolicy::TransientLocal
        && offered.durability == DurabilityPolicy::Volatile
    {
        Some("volatile to this transient-local subscription")
    } else {
        None
    }
}

/// A name with a component starting with `_` (ROS's hidden topics).
fn is_hidden(name: &str) -> bool {
    name.split('/').any(|c| c.starts_with('_'))
}

fn resolve(namespace: &str, topic: &str) -> String {
    if topic.starts_with('/') || namespace == "/" || namespace.is_empty() {
        absolute(topic)
    } else {
        format!("{namespace}/{topic}")
    }
}

/// The writer thread: the bag's only owner, so a slow disk or zstd never blocks the spinning.
fn spawn_writer(
    mut writer: BagWriter,
    rx: mpsc::Receiver<Command>,
    backlog: Arc<AtomicU64>,
) -> JoinHandle<Result<BagMetadata, BagNodeError>> {
    std::thread::spawn(move || {
        for command in rx {
            match command {
                Command::Topic(spec) => writer.add_topic(*spec)?,
                Command::Message {
                    topic,
                    log_time,
                    data,
                } => {
                    // r2r's raw take drops the sender's stamp: receive time stands for both.
                    writer.write(&topic, log_time, log_time, &data)?;
                    backlog.fetch_sub(data.len() as u64, Ordering::Relaxed);
                }
                Command::Flush => writer.flush()?,
            }
        }
        Ok(writer.finish()?)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_resolve_like_rcl_and_hidden_ones_are_recognised() {
        assert_eq!(resolve("/", "camera/image"), "/camera/image");
        assert_eq!(resolve("/robot1", "camera/image"), "/robot1/camera/image");
        assert_eq!(resolve("/robot1", "/tf"), "/tf");
        assert!(is_hidden("/_internal/x"));
        assert!(is_hidden("/a/_b"));
        assert!(!is_hidden("/camera/color/image_raw"));
    }

    #[test]
    fn late_publishers_that_cannot_deliver_are_recognised() {
        use crate::qos::{lossless, sensor_data, stage_output};
        let reliable = crate::qos::matching(&[&lossless()]);
        assert!(incompatible(&reliable, &sensor_data()).is_some());
        assert!(incompatible(&reliable, &lossless()).is_none());
        let latched = crate::qos::matching(&[&stage_output()]);
        assert!(incompatible(&latched, &lossless()).is_some());
        let best_effort = crate::qos::matching(&[&sensor_data()]);
        assert!(incompatible(&best_effort, &stage_output()).is_none());
    }
}
