//! Writing a bag folder: MCAP files with the ros2 profile (one schema per type with its full
//! definition, one channel per topic with the offered QoS, CDR messages), chunked and
//! optionally zstd-compressed, split by size or duration, and `metadata.yaml` at the end —
//! what `rosbag2_storage_mcap` writes. Every file is complete on its own (its own schemas,
//! channels and summary), so one split file opens without the others.
use crate::definitions::MessageDefinition;
use crate::error::BagError;
use crate::metadata::{
    BagMetadata, FileInformation, Nanoseconds, TimePoint, TopicInformation, TopicMetadata, CDR,
};
use crate::qos::{profiles_to_yaml, QosProfile};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// How a bag is written.
#[derive(Debug, Clone)]
pub struct WriterOptions {
    /// Compress each chunk with zstd (rosbag2's `zstd_fast` preset).
    pub zstd: bool,
    /// Uncompressed bytes after which a chunk is closed (rosbag2/mcap-cpp default: 768 KiB).
    pub chunk_size: u64,
    /// Start a new file once the current one is this big (bytes on disk).
    pub max_file_size: Option<u64>,
    /// Start a new file once the current one spans this many ns of log time.
    pub max_file_duration_ns: Option<u64>,
    /// Written into metadata.yaml (`ros_distro`).
    pub ros_distro: String,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            zstd: false,
            chunk_size: 768 * 1024,
            max_file_size: None,
            max_file_duration_ns: None,
            ros_distro: std::env::var("ROS_DISTRO").unwrap_or_else(|_| "jazzy".into()),
        }
    }
}

/// A topic to record: what metadata.yaml and the MCAP channel say about it.
#[derive(Debug, Clone)]
pub struct TopicSpec {
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    pub offered_qos_profiles: Vec<QosProfile>,
    pub definition: MessageDefinition,
}

/// The stream under the MCAP writer, counting how far the file reaches, for size splits.
struct Tracked {
    inner: BufWriter<File>,
    pos: u64,
    /// Shared with [`OpenFile::end`]: the writer owns the stream while the bag reads this.
    end: Arc<AtomicU64>,
}

impl Write for Tracked {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.pos += n as u64;
        self.end.fetch_max(self.pos, Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl Seek for Tracked {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.pos = self.inner.seek(to)?;
        Ok(self.pos)
    }
}

struct OpenFile {
    writer: mcap::Writer<Tracked>,
    path: PathBuf,
    info: FileInformation,
    /// Topic index → channel id in this file.
    channels: HashMap<usize, u16>,
    /// Type name → schema id in this file.
    schemas: HashMap<String, u16>,
    /// Bytes written to the file so far. The chunk being filled is not counted, so a size
    /// split happens at most one chunk after the limit.
    end: Arc<AtomicU64>,
}

/// Writes one bag folder. Dropping it without [`BagWriter::finish`] still finishes the MCAP
/// file (the mcap writer does on drop) but leaves no metadata.yaml; `arlight bag reindex`
/// rebuilds that.
pub struct BagWriter {
    dir: PathBuf,
    base: String,
    options: WriterOptions,
    metadata: BagMetadata,
    topics: Vec<TopicSpec>,
    by_name: HashMap<String, usize>,
    current: Option<OpenFile>,
    next_index: usize,
    /// Messages in the files as of the last flush or finished file: what survives a failure.
    flushed: u64,
}

impl BagWriter {
    /// Creates the bag folder `dir` (which must not exist, or be empty). Files are named after
    /// the folder (`<name>_0.mcap`, `<name>_1.mcap`, …) like rosbag2's.
    pub fn create(dir: &Path, options: WriterOptions) -> Result<Self, BagError> {
        if dir.exists() {
            let empty = std::fs::read_dir(dir)
                .map_err(BagError::io(dir))?
                .next()
                .is_none();
            if !empty {
                return Err(BagError::OutputExists { dir: dir.into() });
            }
        }
        std::fs::create_dir_all(dir).map_err(BagError::io(dir))?;
        let base = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && n != "..")
            .unwrap_or_else(|| "bag".into());
        Ok(BagWriter {
            dir: dir.into(),
            base,
            metadata: BagMetadata::new_mcap(&options.ros_distro),
            options,
            topics: Vec::new(),
            by_name: HashMap::new(),
            current: None,
            next_index: 0,
            flushed: 0,
        })
    }

    /// The bag folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Adds a topic (again with the same type: no-op). Its channel goes into the current file
    /// now and into every later split file.
    pub fn add_topic(&mut self, spec: TopicSpec) -> Result<(), BagError> {
        if let Some(&i) = self.by_name.get(&spec.name) {
            let existing = &self.topics[i].type_name;
            if *existing != spec.type_name {
                return Err(BagError::TopicTypeClash {
                    topic: spec.name,
                    existing: existing.clone(),
                    new: spec.type_name,
                });
            }
            return Ok(());
        }
        let index = self.topics.len();
        self.metadata
            .topics_with_message_count
            .push(TopicInformation {
                topic_metadata: TopicMetadata {
                    name: spec.name.clone(),
                    type_name: spec.type_name.clone(),
                    serialization_format: CDR.into(),
                    offered_qos_profiles: spec.offered_qos_profiles.clone(),
                    type_description_hash: spec.definition.type_hash.clone(),
                },
                message_count: 0,
            });
        self.by_name.insert(spec.name.clone(), index);
        self.topics.push(spec);
        if let Some(file) = self.current.as_mut() {
            add_channel(file, index, &self.topics[index])?;
        }
        Ok(())
    }

    /// Writes one serialized (CDR) message of `topic`, received at `log_time` and sent at
    /// `publish_time` (ns since the epoch).
    pub fn write(
        &mut self,
        topic: &str,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        self.write_message(topic, log_time, publish_time, data)
            .map_err(|e| self.disk_full(e))
    }

    fn write_message(
        &mut self,
        topic: &str,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        let index = *self
            .by_name
            .get(topic)
            .ok_or_else(|| BagError::UnknownTopic {
                topic: topic.into(),
            })?;
        if self.split_due(log_time) {
            self.close_file()?;
        }
        if self.current.is_none() {
            self.open_file(log_time)?;
        }
        let Some(file) = self.current.as_mut() else {
            unreachable!("open_file sets the current file");
        };
        let channel_id = file.channels[&index];
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.metadata.topics_with_message_count[index].message_count as u32,
            log_time,
            publish_time,
        };
        file.writer
            .write_to_known_channel(&header, data)
            .map_err(BagError::mcap(&file.path))?;
        update_span(
            &mut file.info.starting_time,
            &mut file.info.duration,
            file.info.message_count,
            log_time,
        );
        file.info.message_count += 1;
        update_span(
            &mut self.metadata.starting_time,
            &mut self.metadata.duration,
            self.metadata.message_count,
            log_time,
        );
        self.metadata.message_count += 1;
        self.metadata.topics_with_message_count[index].message_count += 1;
        Ok(())
    }

    /// Closes the open chunk and pushes it to the file, so a recorder killed later loses
    /// nothing written before this call (`arlight bag reindex` recovers it).
    pub fn flush(&mut self) -> Result<(), BagError> {
        if let Some(file) = self.current.as_mut() {
            let flushed = file.writer.flush().map_err(BagError::mcap(&file.path));
            flushed.map_err(|e| self.disk_full(e))?;
        }
        self.flushed = self.metadata.message_count;
        Ok(())
    }

    /// A write that failed for want of space, as the error that says so, how many messages
    /// were taken and how many the file held at the last flush (what `reindex` recovers).
    fn disk_full(&self, e: BagError) -> BagError {
        match e {
            BagError::Io { path, source } if source.kind() == std::io::ErrorKind::StorageFull => {
                BagError::DiskFull {
                    path,
                    written: self.metadata.message_count,
                    flushed: self.flushed,
                }
            }
            e => e,
        }
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.metadata.message_count
    }

    /// Finishes the last file and writes metadata.yaml; returns what it says.
    pub fn finish(mut self) -> Result<BagMetadata, BagError> {
        let finished = self
            .close_file()
            .and_then(|()| self.metadata.write(&self.dir));
        finished.map_err(|e| self.disk_full(e))?;
        Ok(self.metadata.clone())
    }

    fn split_due(&self, log_time: u64) -> bool {
        let Some(file) = self.current.as_ref() else {
            return false;
        };
        if file.info.message_count == 0 {
            return false;
        }
        let too_big = self
            .options
            .max_file_size
            .is_some_and(|max| file.end.load(Ordering::Relaxed) >= max);
        let too_long = self.options.max_file_duration_ns.is_some_and(|max| {
            log_time.saturating_sub(file.info.starting_time.nanoseconds_since_epoch) >= max
        });
        too_big || too_long
    }

    fn open_file(&mut self, start: u64) -> Result<(), BagError> {
        let name = format!("{}_{}.mcap", self.base, self.next_index);
        let path = self.dir.join(&name);
        let f = File::create(&path).map_err(BagError::io(&path))?;
        let end = Arc::new(AtomicU64::new(0));
        let tracked = Tracked {
            inner: BufWriter::with_capacity(1 << 20, f),
            pos: 0,
            end: end.clone(),
        };
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("arlight-bag ", env!("CARGO_PKG_VERSION")))
            .compression(self.options.zstd.then_some(mcap::Compression::Zstd))
            .chunk_size(Some(self.options.chunk_size))
            .create(tracked)
            .map_err(BagError::mcap(&path))?;
        let mut file = OpenFile {
            writer,
            path,
            info: FileInformation {
                path: name.clone(),
                starting_time: TimePoint {
                    nanoseconds_since_epoch: start,
                },
                duration: Nanoseconds::default(),
                message_count: 0,
            },
            channels: HashMap::new(),
            schemas: HashMap::new(),
            end,
        };
        for (i, t) in self.topics.iter().enumerate() {
            add_channel(&mut file, i, t)?;
        }
        self.next_index += 1;
        self.metadata.relative_file_paths.push(name);
        self.current = Some(file);
        Ok(())
    }

    fn close_file(&mut self) -> Result<(), BagError> {
        let Some(mut file) = self.current.take() else {
            return Ok(());
        };
        let info = file.info.clone();
        self.metadata.files.push(info);
        // Like rosbag2_storage_mcap's update_metadata: the bag's metadata inside each file.
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("serialized_metadata".into(), self.metadata.to_yaml())]),
        };
        file.writer
            .write_metadata(&record)
            .map_err(BagError::mcap(&file.path))?;
        file.writer.finish().map_err(BagError::mcap(&file.path))?;
        let mut tracked = file.writer.into_inner();
        tracked.flush().map_err(BagError::io(&file.path))?;
        self.flushed = self.metadata.message_count;
        Ok(())
    }
}

fn add_channel(file: &mut OpenFile, index: usize, t: &TopicSpec) -> Result<(), BagError> {
    let schema_id = match file.schemas.get(&t.type_name) {
        Some(&id) => id,
        None => {
            let id = file
                .writer
                .add_schema(
                    &t.type_name,
                    &t.definition.encoding,
                    t.definition.text.as_bytes(),
                )
                .map_err(BagError::mcap(&file.path))?;
            file.schemas.insert(t.type_name.clone(), id);
            id
        }
    };
    let metadata = BTreeMap::from([
        (
            "offered_qos_profiles".to_owned(),
            profiles_to_yaml(&t.offered_qos_profiles),
        ),
        ("topic_type_hash".to_owned(), t.definition.type_hash.clone()),
    ]);
    let id = file
        .writer
        .add_channel(schema_id, &t.name, CDR, &metadata)
        .map_err(BagError::mcap(&file.path))?;
    file.channels.insert(index, id);
    Ok(())
}

/// Extends a (start, duration) span by one message at `t`.
fn update_span(start: &mut TimePoint, duration: &mut Nanoseconds, count: u64, t: u64) {
    if count == 0 {
        start.nanoseconds_since_epoch = t;
        duration.nanoseconds = 0;
        return;
    }
    let end = (start.nanoseconds_since_epoch + duration.nanoseconds).max(t);
    let begin = start.nanoseconds_since_epoch.min(t);
    start.nanoseconds_since_epoch = begin;
    duration.nanoseconds = end - begin;
}
