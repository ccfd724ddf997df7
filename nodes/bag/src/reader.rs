//! Reading a bag folder: metadata.yaml, then the messages of every file it lists, in order,
//! streamed (memory holds one chunk, not the bag). A file that is missing, cut short or
//! damaged is an error naming it and the fix before anything is played where that can be
//! known up front (both MCAP magics), else at the first bad record.
use crate::error::BagError;
use crate::metadata::BagMetadata;
use std::collections::HashSet;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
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
}

impl BagReader {
    /// Opens bag folder `dir`: reads metadata.yaml and checks every listed file is there and is
    /// a complete MCAP file (magic at both ends).
    pub fn open(dir: &Path) -> Result<Self, BagError> {
        let metadata = BagMetadata::read(dir)?;
        let mut files = Vec::new();
        for rel in &metadata.relative_file_paths {
            // rosbag2 and rosbags resolve the names inside the folder, whatever path prefix
            // the writer recorded.
            let name = Path::new(rel).file_name().unwrap_or(rel.as_ref());
            let path = dir.join(name);
            if !path.is_file() {
                return Err(BagError::MissingFile { path });
            }
            check_complete(&path)?;
            files.push(path);
        }
        Ok(BagReader {
            dir: dir.into(),
            metadata,
            files,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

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

/// Reader options for one file: no record can be longer than the file, which also keeps a
/// damaged length field from overflowing inside the mcap crate.
pub(crate) fn read_options(file: &File) -> mcap::sans_io::LinearReaderOptions {
    let len = file.metadata().map(|m| m.len()).unwrap_or(u64::MAX);
    mcap::sans_io::LinearReaderOptions::default()
        .with_record_length_limit(usize::try_from(len).unwrap_or(usize::MAX))
}

type McapFileReader = mcap::io::MessageReader<BufReader<File>>;

/// The stream of [`BagMessage`]s of a bag; ends after the first error.
pub struct Messages {
    /// Files still to read, last first.
    pending: Vec<PathBuf>,
    current: Option<(PathBuf, McapFileReader, u64)>,
    topics: Option<HashSet<String>>,
}

impl Iterator for Messages {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if self.current.is_none() {
                let path = self.pending.pop()?;
                let file = match File::open(&path) {
                    Ok(f) => f,
                    Err(e) => {
                        self.pending.clear();
                        return Some(Err(BagError::io(&path)(e)));
                    }
                };
                let options = read_options(&file);
                let reader = mcap::io::MessageReader::new_with_options(
                    BufReader::with_capacity(1 << 20, file),
                    options,
                );
                self.current = Some((path, reader, 0));
            }
            let (path, reader, count) = self.current.as_mut()?;
            match reader.next() {
                None => self.current = None,
                Some(Err(e)) => {
                    let err = BagError::Corrupt {
                        path: path.clone(),
                        reason: format!("{e}, after {count} readable messages"),
                    };
                    self.current = None;
                    self.pending.clear();
                    return Some(Err(err));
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
