//! Reading a bag folder: metadata.yaml, then the messages of every file it lists, in order,
//! streamed (memory holds one chunk, not the bag). A file that is missing, cut short or
//! damaged is an error naming it and the fix before anything is played where that can be
//! known up front (both MCAP magics), else at the first bad record. Every chunk is checked
//! against its CRC as it is read ([`crate::file_reader`]): one that fails is skipped.
use crate::crosscheck::{reconcile, Disagreement};
use crate::error::BagError;
use crate::file_reader::{read_summary, Damage, FileReader};
use crate::metadata::BagMetadata;
use std::collections::HashSet;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// One recorded message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMessage {
    pub topic: String,
    /// When the recorder received it, ns since the epoch (what playback timing follows).
    pub log_time: u64,
    /// When it was sent, ns since the epoch (the receive time where the sender's is unknown).
    pub publish_time: u64,
    /// The CDR bytes as they crossed the wire.
    pub data: Vec<u8>,
}

/// An opened bag folder.
#[derive(Debug, Clone)]
pub struct BagReader {
    dir: PathBuf,
    metadata: BagMetadata,
    files: Vec<PathBuf>,
    disagreements: Vec<Disagreement>,
}

impl BagReader {
    /// Opens bag folder `dir`: reads metadata.yaml, checks every listed file is there and is
    /// a complete MCAP file (magic at both ends), and checks metadata.yaml against the files'
    /// summaries ([`crate::crosscheck`]): [`BagReader::metadata`] is what the files say, each
    /// difference is logged as a warning and kept in [`BagReader::disagreements`].
    pub fn open(dir: &Path) -> Result<Self, BagError> {
        let listed = BagMetadata::read(dir)?;
        let mut files = Vec::new();
        let mut summaries = Vec::new();
        for rel in &listed.relative_file_paths {
            // rosbag2 and rosbags resolve the names inside the folder, whatever path prefix
            // the writer recorded.
            let name = Path::new(rel).file_name().unwrap_or(rel.as_ref());
            let path = dir.join(name);
            if !path.is_file() {
                return Err(BagError::MissingFile { path });
            }
            check_complete(&path)?;
            summaries.push((rel.clone(), read_summary(&path)?));
            files.push(path);
        }
        let (metadata, disagreements) = reconcile(&listed, &BagMetadata::path_in(dir), &summaries)?;
        for d in &disagreements {
            tracing::warn!("{d}");
        }
        Ok(BagReader {
            dir: dir.into(),
            metadata,
            files,
            disagreements,
        })
    }

    /// Where metadata.yaml differs from the files (which [`BagReader::metadata`] follows).
    pub fn disagreements(&self) -> &[Disagreement] {
        &self.disagreements
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// metadata.yaml, with the files' topics, types, formats and counts where they differ.
    pub fn metadata(&self) -> &BagMetadata {
        &self.metadata
    }

    /// The storage files in recording order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Every message (of `topics` only, when given) across all files, in recording order.
    pub fn messages(&self, topics: Option<HashSet<String>>) -> Messages {
        Messages {
            pending: self.files.iter().rev().cloned().collect(),
            current: None,
            topics,
            damage: Vec::new(),
        }
    }
}

/// The MCAP magic both ends of a complete file carry.
pub(crate) fn check_complete(path: &Path) -> Result<(), BagError> {
    let corrupt = |reason: &str| BagError::Corrupt {
        path: path.into(),
        reason: reason.into(),
    };
    let mut f = File::open(path).map_err(BagError::io(path))?;
    let len = f.metadata().map_err(BagError::io(path))?.len();
    let magic = mcap::MAGIC;
    if len < 2 * magic.len() as u64 {
        return Err(corrupt("shorter than an empty MCAP file"));
    }
    let mut head = vec![0u8; magic.len()];
    f.read_exact(&mut head).map_err(BagError::io(path))?;
    if head != magic {
        return Err(corrupt(
            "does not start with the MCAP magic: not an MCAP file",
        ));
    }
    f.seek(SeekFrom::End(-(magic.len() as i64)))
        .map_err(BagError::io(path))?;
    let mut tail = vec![0u8; magic.len()];
    f.read_exact(&mut tail).map_err(BagError::io(path))?;
    if tail != magic {
        return Err(corrupt(
            "no MCAP footer: the writer stopped before finishing the file",
        ));
    }
    Ok(())
}

/// The stream of [`BagMessage`]s of a bag, of the messages that verify. A damaged chunk is
/// skipped, logged as an error and kept in [`Messages::damage`]: the rest of the bag still
/// plays. The stream ends after the first error, where a file cannot be read on.
pub struct Messages {
    /// Files still to read, last first.
    pending: Vec<PathBuf>,
    /// The file being read and how many messages it gave.
    current: Option<(FileReader, u64)>,
    topics: Option<HashSet<String>>,
    damage: Vec<Damage>,
}

impl Messages {
    /// What was skipped so far, in the order it was found.
    pub fn damage(&self) -> &[Damage] {
        &self.damage
    }
}

impl Iterator for Messages {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if self.current.is_none() {
                let path = self.pending.pop()?;
                match FileReader::open(&path) {
                    Ok(reader) => self.current = Some((reader, 0)),
                    Err(e) => {
                        self.pending.clear();
                        return Some(Err(e));
                    }
                }
            }
            let (reader, count) = self.current.as_mut()?;
            let next = reader.next();
            for d in reader.take_damage() {
                tracing::error!("{d}");
                self.damage.push(d);
            }
            match next {
                None => self.current = None,
                Some(Err(e)) => {
                    let e = match e {
                        BagError::Corrupt { path, reason } => BagError::Corrupt {
                            path,
                            reason: format!("{reason}, after {count} readable messages"),
                        },
                        e => e,
                    };
                    self.current = None;
                    self.pending.clear();
                    return Some(Err(e));
                }
                Some(Ok(m)) => {
                    *count += 1;
                    if self
                        .topics
                        .as_ref()
                        .is_some_and(|t| !t.contains(&m.channel.topic))
                    {
                        continue;
                    }
                    return Some(Ok(BagMessage {
                        topic: m.channel.topic.clone(),
                        log_time: m.log_time,
                        publish_time: m.publish_time,
                        data: m.data.into_owned(),
                    }));
                }
            }
        }
    }
}
