//! `arlight bag reindex`: rebuilds metadata.yaml from the `.mcap` files of a folder (like
//! `ros2 bag reindex`) and repairs files a killed recorder left without their end, or with a
//! chunk or section that fails its CRC: the messages of every complete chunk that verifies are
//! copied into a finished file, the damaged original is kept beside it as `<name>.damaged`.
//! Topics, types, offered QoS and type hashes come from the files' channels and schemas, which
//! carry everything metadata.yaml says.
use crate::error::BagError;
use crate::file_reader::{Damage, FileReader};
use crate::metadata::{
    BagMetadata, FileInformation, Nanoseconds, TimePoint, TopicInformation, TopicMetadata,
};
use crate::qos::profiles_from_yaml;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// What reindexing found and did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReindexReport {
    pub metadata: BagMetadata,
    /// Files that had to be repaired, with the messages recovered from each and why it was
    /// damaged.
    pub repaired: Vec<(PathBuf, u64, String)>,
}

/// Rebuilds `dir/metadata.yaml`, repairing truncated files first.
pub fn reindex(dir: &Path) -> Result<ReindexReport, BagError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(BagError::io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    if files.is_empty() {
        return Err(BagError::NothingToReindex { dir: dir.into() });
    }
    // rosbag2 numbers split files `<name>_<index>.mcap`: order by index, not by text.
    files.sort_by_key(|p| (split_index(p), p.clone()));

    let mut metadata =
        BagMetadata::new_mcap(&std::env::var("ROS_DISTRO").unwrap_or_else(|_| "jazzy".into()));
    let mut repaired = Vec::new();
    for path in &files {
        let mut scanned = scan(path)?;
        if let Some(reason) = scanned.problem.take() {
            let recovered = repair(path)?;
            repaired.push((path.clone(), recovered, reason));
            scanned = scan(path)?;
        }
        merge(&mut metadata, scanned);
    }
    metadata.write(dir)?;
    Ok(ReindexReport { metadata, repaired })
}

/// What one file holds.
struct Scanned {
    info: FileInformation,
    /// Topics in order of first message, with their message counts.
    topics: Vec<TopicInformation>,
    /// Why the file is not complete, if it is not.
    problem: Option<String>,
}

fn merge(metadata: &mut BagMetadata, scanned: Scanned) {
    let info = scanned.info;
    for t in scanned.topics {
        match metadata
            .topics_with_message_count
            .iter_mut()
            .find(|m| m.topic_metadata.name == t.topic_metadata.name)
        {
            Some(m) => m.message_count += t.message_count,
            None => metadata.topics_with_message_count.push(t),
        }
    }
    metadata.relative_file_paths.push(info.path.clone());
    if info.message_count > 0 {
        let start = info.starting_time.nanoseconds_since_epoch;
        let end = start + info.duration.nanoseconds;
        let (begin, finish) = if metadata.message_count == 0 {
            (start, end)
        } else {
            (
                metadata.starting_time.nanoseconds_since_epoch.min(start),
                metadata.end_time().max(end),
            )
        };
        metadata.starting_time.nanoseconds_since_epoch = begin;
        metadata.duration.nanoseconds = finish - begin;
    }
    metadata.message_count += info.message_count;
    metadata.files.push(info);
}

fn split_index(p: &Path) -> u64 {
    p.file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.rsplit('_').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(u64::MAX)
}

/// What metadata.yaml says of a topic, from its MCAP channel: rosbag2 stores the offered QoS and
/// type hash in the channel's metadata, the type as the schema's name.
pub(crate) fn topic_metadata(channel: &mcap::Channel) -> TopicMetadata {
    let qos = channel
        .metadata
        .get("offered_qos_profiles")
        .map(|t| profiles_from_yaml(t).unwrap_or_default())
        .unwrap_or_default();
    TopicMetadata {
        name: channel.topic.clone(),
        type_name: channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default(),
        serialization_format: channel.message_encoding.clone(),
        offered_qos_profiles: qos,
        type_description_hash: channel
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
    }
}

/// Reads the messages of one file that verify, noting what does not and where it stops.
fn scan(path: &Path) -> Result<Scanned, BagError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut info = FileInformation {
        path: name,
        starting_time: TimePoint::default(),
        duration: Nanoseconds::default(),
        message_count: 0,
    };
    let (mut first, mut last) = (u64::MAX, 0u64);
    let mut topics: Vec<TopicInformation> = Vec::new();
    let mut topic_index: HashMap<String, usize> = HashMap::new();
    let mut reader = FileReader::open(path)?;
    let mut broken = None;
    for m in reader.by_ref() {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                broken = Some(match e {
                    BagError::Corrupt { reason, .. } => reason,
                    e => e.to_string(),
                });
                break;
            }
        };
        let i = match topic_index.get(&m.channel.topic) {
            Some(&i) => i,
            None => {
                topics.push(TopicInformation {
                    topic_metadata: topic_metadata(&m.channel),
                    message_count: 0,
                });
                topic_index.insert(m.channel.topic.clone(), topics.len() - 1);
                topics.len() - 1
            }
        };
        topics[i].message_count += 1;
        info.message_count += 1;
        first = first.min(m.log_time);
        last = last.max(m.log_time);
    }
    if info.message_count > 0 {
        info.starting_time.nanoseconds_since_epoch = first;
        info.duration.nanoseconds = last - first;
    }
    let mut problems: Vec<String> = reader.take_damage().iter().map(Damage::what).collect();
    problems.extend(broken);
    if problems.is_empty() {
        // Messages all read, yet the end may still be missing (killed between chunks).
        if let Err(BagError::Corrupt { reason, .. }) = crate::reader::check_complete(path) {
            problems.push(reason);
        }
    }
    let problem = (!problems.is_empty()).then(|| problems.join("; "));
    Ok(Scanned {
        info,
        topics,
        problem,
    })
}

/// Copies the messages of `path` that verify (every chunk that passes its CRC, up to where the
/// file stops) into a finished file in its place; the original is renamed `<name>.damaged`.
/// Returns how many messages were recovered.
fn repair(path: &Path) -> Result<u64, BagError> {
    let tmp = path.with_extension("mcap.repairing");
    let damaged = path.with_extension("mcap.damaged");
    let input = FileReader::open(path)?;
    let output = File::create(&tmp).map_err(BagError::io(&tmp))?;
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(Some(mcap::Compression::Zstd))
        .create(BufWriter::new(output))
        .map_err(BagError::mcap(&tmp))?;
    let mut channels: HashMap<u16, u16> = HashMap::new();
    let mut recovered = 0u64;
    for m in input {
        let Ok(m) = m else { break };
        let id = match channels.get(&m.channel.id) {
            Some(&id) => id,
            None => {
                let schema_id = match &m.channel.schema {
                    Some(s) => writer
                        .add_schema(&s.name, &s.encoding, &s.data)
                        .map_err(BagError::mcap(&tmp))?,
                    None => 0,
                };
                let meta: BTreeMap<String, String> = m.channel.metadata.clone();
                let id = writer
                    .add_channel(
                        schema_id,
                        &m.channel.topic,
                        &m.channel.message_encoding,
                        &meta,
                    )
                    .map_err(BagError::mcap(&tmp))?;
                channels.insert(m.channel.id, id);
                id
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        writer
            .write_to_known_channel(&header, &m.data)
            .map_err(BagError::mcap(&tmp))?;
        recovered += 1;
    }
    writer.finish().map_err(BagError::mcap(&tmp))?;
    writer.into_inner().flush().map_err(BagError::io(&tmp))?;
    std::fs::rename(path, &damaged).map_err(BagError::io(&damaged))?;
    std::fs::rename(&tmp, path).map_err(BagError::io(path))?;
    Ok(recovered)
}
