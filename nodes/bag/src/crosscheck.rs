//! metadata.yaml against the `.mcap` files it lists. rosbag2 writes both, but only the files
//! hold the messages, and metadata.yaml is plain text anyone can edit: where the two disagree,
//! the files (their summaries' channels, schemas and statistics) win. Per topic the name, type,
//! serialization format and message count are compared, then the bag's and each file's message
//! counts. Every disagreement is a [`Disagreement`], a warning naming metadata.yaml, the topic
//! and both values. A type that differs is an error instead: the bytes are the files' type, and
//! `ros2 bag play` or any other reader going by metadata.yaml would publish them as the other.
use crate::error::BagError;
use crate::metadata::{BagMetadata, TopicInformation};
use crate::reindex::topic_metadata;
use mcap::{Channel, Summary};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One way metadata.yaml differs from the files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Disagreement {
    /// The metadata.yaml.
    pub path: PathBuf,
    pub mismatch: Mismatch,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Mismatch {
    /// A value both sides have; `subject` is `topic /x`, `the bag` or `file x_0.mcap`.
    Value {
        subject: String,
        field: &'static str,
        metadata: String,
        files: String,
    },
    /// A topic metadata.yaml lists that no file has a channel for: it is left out.
    OnlyInMetadata { topic: String, messages: u64 },
    /// A topic the files hold messages of that metadata.yaml does not list: it is added.
    OnlyInFiles { topic: String, messages: u64 },
}

impl fmt::Display for Disagreement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = self.path.display();
        match &self.mismatch {
            Mismatch::Value {
                subject,
                field,
                metadata,
                files,
            } => write!(
                f,
                "{path}: {subject}: {field} is {metadata} there but {files} in the .mcap files; \
                 using {files}"
            )?,
            Mismatch::OnlyInMetadata { topic, messages } => write!(
                f,
                "{path}: topic {topic} ({messages} messages there) is in no .mcap file; it is \
                 left out"
            )?,
            Mismatch::OnlyInFiles { topic, messages } => write!(
                f,
                "{path}: topic {topic} is not listed there but the .mcap files hold {messages} \
                 of its messages; it is played from the files"
            )?,
        }
        let dir = self.path.parent().unwrap_or(Path::new("."));
        write!(
            f,
            ". `arlight bag reindex {}` rewrites metadata.yaml from the files",
            dir.display()
        )
    }
}

/// A topic as the files have it.
struct FileTopic {
    channel: Arc<Channel<'static>>,
    /// Messages over every file; None when a file has no statistics.
    messages: Option<u64>,
}

/// `metadata` (read from `path`) with what `summaries` (one per file, named as metadata.yaml
/// names them) say instead where they differ, and each difference. Nothing is compared when a
/// file has no summary: what it holds is then unknown.
pub(crate) fn reconcile(
    metadata: &BagMetadata,
    path: &Path,
    summaries: &[(String, Option<Summary>)],
) -> Result<(BagMetadata, Vec<Disagreement>), BagError> {
    let Some(summaries) = summaries
        .iter()
        .map(|(name, s)| s.as_ref().map(|s| (name, s)))
        .collect::<Option<Vec<_>>>()
    else {
        return Ok((metadata.clone(), Vec::new()));
    };
    let topics = file_topics(&summaries);
    let mut out = metadata.clone();
    let mut found = Vec::new();
    out.topics_with_message_count.clear();
    for t in &metadata.topics_with_message_count {
        let m = &t.topic_metadata;
        let Some(file) = topics.iter().find(|f| f.channel.topic == m.name) else {
            found.push(Mismatch::OnlyInMetadata {
                topic: m.name.clone(),
                messages: t.message_count,
            });
            continue;
        };
        let from_files = topic_metadata(&file.channel);
        if file.channel.schema.is_some() && from_files.type_name != m.type_name {
            return Err(BagError::TopicTypeMismatch {
                path: path.into(),
                topic: m.name.clone(),
                metadata: m.type_name.clone(),
                files: from_files.type_name,
            });
        }
        let subject = format!("topic {}", m.name);
        let messages = file.messages.unwrap_or(t.message_count);
        found.extend(differs(
            &subject,
            "serialization_format",
            &m.serialization_format,
            &from_files.serialization_format,
        ));
        found.extend(differs(
            &subject,
            "message_count",
            t.message_count,
            messages,
        ));
        let mut topic_metadata = m.clone();
        topic_metadata.serialization_format = from_files.serialization_format;
        out.topics_with_message_count.push(TopicInformation {
            topic_metadata,
            message_count: messages,
        });
    }
    for file in &topics {
        let listed = metadata.topic(&file.channel.topic).is_some();
        // An empty channel that metadata.yaml leaves out plays nothing either way.
        if listed || file.messages == Some(0) {
            continue;
        }
        let messages = file.messages.unwrap_or_default();
        found.push(Mismatch::OnlyInFiles {
            topic: file.channel.topic.clone(),
            messages,
        });
        out.topics_with_message_count.push(TopicInformation {
            topic_metadata: topic_metadata(&file.channel),
            message_count: messages,
        });
    }
    let counts: Option<Vec<u64>> = summaries
        .iter()
        .map(|(_, s)| s.stats.as_ref().map(|s| s.message_count))
        .collect();
    if let Some(counts) = counts {
        let total = counts.iter().sum();
        found.extend(differs(
            "the bag",
            "message_count",
            metadata.message_count,
            total,
        ));
        out.message_count = total;
        for ((name, _), count) in summaries.iter().zip(counts) {
            let Some(info) = out.files.iter_mut().find(|f| f.path == **name) else {
                continue;
            };
            found.extend(differs(
                &format!("file {name}"),
                "message_count",
                info.message_count,
                count,
            ));
            info.message_count = count;
        }
    }
    let found = found
        .into_iter()
        .map(|mismatch| Disagreement {
            path: path.into(),
            mismatch,
        })
        .collect();
    Ok((out, found))
}

/// The mismatch of `field` when metadata.yaml's value is not the files'.
fn differs<T: PartialEq + ToString>(
    subject: &str,
    field: &'static str,
    metadata: T,
    files: T,
) -> Option<Mismatch> {
    (metadata != files).then(|| Mismatch::Value {
        subject: subject.into(),
        field,
        metadata: metadata.to_string(),
        files: files.to_string(),
    })
}

/// Every topic of the files, in the order they first appear (file, then channel id).
fn file_topics(summaries: &[(&String, &Summary)]) -> Vec<FileTopic> {
    let mut topics: Vec<FileTopic> = Vec::new();
    for (_, summary) in summaries {
        let mut channels: Vec<&Arc<Channel>> = summary.channels.values().collect();
        channels.sort_by_key(|c| c.id);
        for channel in channels {
            let count = summary.stats.as_ref().map(|s| {
                s.channel_message_counts
                    .get(&channel.id)
                    .copied()
                    .unwrap_or(0)
            });
            match topics.iter_mut().find(|t| t.channel.topic == channel.topic) {
                Some(t) => t.messages = t.messages.zip(count).map(|(a, b)| a + b),
                None => topics.push(FileTopic {
                    channel: channel.clone(),
                    messages: count,
                }),
            }
        }
    }
    topics
}
