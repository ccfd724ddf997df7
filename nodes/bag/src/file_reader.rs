//! One MCAP file read record by record with every check the format carries: each chunk's CRC
//! (over its uncompressed records, where the writer stored a non-zero one), and the data and
//! summary sections' CRCs. The checks are the `mcap` crate's (its linear reader validates a
//! chunk before yielding any record of it, and hashes the sections); this module decides what a
//! failure costs. A chunk is framed by its own length, so one that fails is skipped whole and
//! the chunks after it still read; it is reported as a [`Damage`] naming the file, the chunk's
//! byte offset, its topics and log-time range. Framing that breaks (a length past the end, a
//! file cut short) ends the file with an error, as nothing after it can be located.
use crate::error::BagError;
use mcap::read::ChannelAccumulator;
use mcap::records::{op, Record};
use mcap::sans_io::{
    LinearReadEvent, LinearReader, LinearReaderOptions, SummaryReadEvent, SummaryReader,
    SummaryReaderOptions,
};
use mcap::{Channel, McapError, Message, Summary};
use std::borrow::Cow;
use std::collections::{BTreeSet, HashMap, VecDeque};
use std::fmt;
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Opcode and length in front of every record.
const RECORD_PREFIX: usize = 1 + 8;

/// The most uncompressed bytes a chunk may claim. A zstd chunk can hold far more than the file's
/// length, but no rosbag2 writer closes a chunk past its size (768 KiB by default) plus one
/// message; a damaged size field then costs at most this much memory before it is rejected.
const MAX_CHUNK_BYTES: usize = 1 << 30;

/// A part of an MCAP file that fails its check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Damage {
    pub path: PathBuf,
    pub place: Place,
    /// What the check found, as the `mcap` crate words it.
    pub reason: String,
}

/// Where in the file the damage is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Place {
    /// A chunk record at `offset` bytes into the file. Its topics come from the message indexes
    /// after it, its log-time range from its header (neither is covered by the chunk's CRC).
    Chunk {
        offset: u64,
        topics: Vec<String>,
        start: u64,
        end: u64,
    },
    /// The data section, when every chunk verifies: the damage is in records around them
    /// (chunk headers, message indexes), not in the messages.
    DataSection,
    /// The summary section: the file's own counts and indexes.
    SummarySection,
}

impl Damage {
    /// What is damaged and how, without the file's name or the fix (reindex reports these).
    pub fn what(&self) -> String {
        match &self.place {
            Place::Chunk {
                offset,
                topics,
                start,
                end,
            } => {
                let topics = if topics.is_empty() {
                    "topics unknown: no message index follows it".to_owned()
                } else {
                    topics.join(", ")
                };
                format!(
                    "the chunk at byte {offset} ({topics}; log time {} to {}) fails its check: {}",
                    crate::info::seconds(*start),
                    crate::info::seconds(*end),
                    self.reason
                )
            }
            Place::DataSection => format!(
                "the data section fails its CRC though every chunk verifies, so the damage is in \
                 a chunk header or message index: {}",
                self.reason
            ),
            Place::SummarySection => {
                format!("the summary section fails its CRC: {}", self.reason)
            }
        }
    }
}

impl fmt::Display for Damage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let cost = match self.place {
            Place::Chunk { .. } => "its messages are skipped",
            Place::DataSection | Place::SummarySection => "the messages read are intact",
        };
        write!(
            f,
            "{}: {}; {cost}. `arlight bag reindex {}` rewrites the file with only the messages \
             that verify (the original is kept as .damaged)",
            self.path.display(),
            self.what(),
            dir.display()
        )
    }
}

/// The summary section of a complete file (None when the writer left it out).
pub(crate) fn read_summary(path: &Path) -> Result<Option<Summary>, BagError> {
    let corrupt = |e: McapError| BagError::Corrupt {
        path: path.into(),
        reason: format!("summary section: {e}"),
    };
    let mut file = File::open(path).map_err(BagError::io(path))?;
    let len = file.metadata().map_err(BagError::io(path))?.len();
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(len)
            .with_record_length_limit(record_limit(len)),
    );
    while let Some(event) = reader.next_event() {
        match event.map_err(corrupt)? {
            SummaryReadEvent::ReadRequest(need) => {
                let n = read_some(&mut file, reader.insert(need)).map_err(BagError::io(path))?;
                reader.notify_read(n);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let at = file.seek(to).map_err(BagError::io(path))?;
                reader.notify_seeked(at);
            }
        }
    }
    Ok(reader.finish())
}

/// No record outside a chunk is longer than the file, which also keeps a damaged length field
/// from overflowing inside the mcap crate.
fn record_limit(file_len: u64) -> usize {
    usize::try_from(file_len).unwrap_or(usize::MAX)
}

/// `Read::read`, retried when a signal interrupts it.
fn read_some(source: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match source.read(buf) {
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            other => return other,
        }
    }
}

/// The messages of one MCAP file that verify, in file order. Damage that only costs a chunk is
/// collected ([`FileReader::take_damage`]); the iterator yields an error, and then ends, only
/// where the file cannot be read on.
pub(crate) struct FileReader {
    source: BufReader<File>,
    reader: LinearReader,
    state: State,
}

/// Everything but the byte source and the reader borrowing from it.
struct State {
    path: PathBuf,
    /// Schemas and channels of the data section, from verified records only.
    channels: ChannelAccumulator<'static>,
    /// The summary's copies, for a channel whose record was in a damaged chunk.
    summary_channels: HashMap<u16, Arc<Channel<'static>>>,
    chunk_limit: usize,
    /// Where the next record starts.
    offset: u64,
    past_data_end: bool,
    ready: VecDeque<Message<'static>>,
    /// A damaged chunk waiting for the message indexes after it, which name its channels.
    suspect: Option<Suspect>,
    damage: Vec<Damage>,
    damaged_chunks: bool,
    done: bool,
}

struct Suspect {
    offset: u64,
    start: u64,
    end: u64,
    reason: String,
    channel_ids: BTreeSet<u16>,
}

impl FileReader {
    /// Opens `path`. A file cut short yields its verified messages, then the error.
    pub(crate) fn open(path: &Path) -> Result<Self, BagError> {
        let file = File::open(path).map_err(BagError::io(path))?;
        let len = file.metadata().map_err(BagError::io(path))?.len();
        // A file without a readable summary is read from its own records alone.
        let summary_channels = read_summary(path)
            .ok()
            .flatten()
            .map(|s| s.channels)
            .unwrap_or_default();
        let options = LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(record_limit(len));
        Ok(FileReader {
            source: BufReader::with_capacity(1 << 20, file),
            reader: LinearReader::new_with_options(options),
            state: State {
                path: path.into(),
                channels: ChannelAccumulator::default(),
                summary_channels,
                chunk_limit: record_limit(len).max(MAX_CHUNK_BYTES),
                offset: mcap::MAGIC.len() as u64,
                past_data_end: false,
                ready: VecDeque::new(),
                suspect: None,
                damage: Vec::new(),
                damaged_chunks: false,
                done: false,
            },
        })
    }

    /// The damage found since the last call.
    pub(crate) fn take_damage(&mut self) -> Vec<Damage> {
        std::mem::take(&mut self.state.damage)
    }

    /// Reads one event; Err ends the file.
    fn step(&mut self) -> Result<(), BagError> {
        let s = &mut self.state;
        let event = match self.reader.next_event() {
            None => {
                s.settle_suspect();
                s.done = true;
                return Ok(());
            }
            Some(Ok(event)) => event,
            Some(Err(e)) => {
                s.settle_suspect();
                s.done = true;
                return s.section_error(e);
            }
        };
        match event {
            LinearReadEvent::ReadRequest(need) => {
                let n = read_some(&mut self.source, self.reader.insert(need))
                    .map_err(BagError::io(&s.path))?;
                self.reader.notify_read(n);
                Ok(())
            }
            LinearReadEvent::Record { opcode, data } => {
                let at = s.offset;
                s.offset += (RECORD_PREFIX + data.len()) as u64;
                s.on_record(at, opcode, data)
            }
        }
    }
}

impl Iterator for FileReader {
    type Item = Result<Message<'static>, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(m) = self.state.ready.pop_front() {
                return Some(Ok(m));
            }
            if self.state.done {
                return None;
            }
            if let Err(e) = self.step() {
                self.state.done = true;
                return Some(Err(e));
            }
        }
    }
}

impl State {
    fn corrupt(&self, reason: String) -> BagError {
        BagError::Corrupt {
            path: self.path.clone(),
            reason,
        }
    }

    /// A section CRC that fails costs no message; any other error of the reader is framing
    /// that broke.
    fn section_error(&mut self, e: McapError) -> Result<(), BagError> {
        let place = match e {
            // A damaged chunk fails the data section's CRC too; it is reported already.
            McapError::BadDataCrc { .. } if self.damaged_chunks => return Ok(()),
            McapError::BadDataCrc { .. } => Place::DataSection,
            McapError::BadSummaryCrc { .. } => Place::SummarySection,
            e => return Err(self.corrupt(format!("{e} (at byte {})", self.offset))),
        };
        self.damage.push(Damage {
            path: self.path.clone(),
            place,
            reason: e.to_string(),
        });
        Ok(())
    }

    fn on_record(&mut self, at: u64, opcode: u8, data: &[u8]) -> Result<(), BagError> {
        if opcode == op::MESSAGE_INDEX {
            // Only names a damaged chunk's channels; one that does not parse names none.
            if let (Some(s), Ok(Record::MessageIndex(index))) =
                (self.suspect.as_mut(), mcap::parse_record(opcode, data))
            {
                s.channel_ids.insert(index.channel_id);
            }
            return Ok(());
        }
        self.settle_suspect();
        // The summary repeats schemas and channels; the data section's are the ones used.
        if self.past_data_end {
            return Ok(());
        }
        if opcode == op::CHUNK {
            return self.on_chunk(at, data);
        }
        let record = mcap::parse_record(opcode, data)
            .map_err(|e| self.corrupt(format!("record at byte {at}: {e}")))?;
        let mut messages = Vec::new();
        self.apply(record.into_owned(), &mut messages)
            .map_err(|e| self.corrupt(format!("record at byte {at}: {e}")))?;
        self.ready.extend(messages);
        Ok(())
    }

    fn on_chunk(&mut self, at: u64, data: &[u8]) -> Result<(), BagError> {
        let header = mcap::parse_record(op::CHUNK, data);
        let (start, end) = match &header {
            Ok(Record::Chunk { header, .. }) => {
                (header.message_start_time, header.message_end_time)
            }
            _ => (0, 0),
        };
        let verified = header.and_then(|_| chunk_records(data, self.chunk_limit));
        let mut messages = Vec::new();
        let result = verified.and_then(|records| {
            records
                .into_iter()
                .try_for_each(|r| self.apply(r, &mut messages))
        });
        match result {
            Ok(()) => self.ready.extend(messages),
            // Without its decompressor no chunk of the file reads: that is no damage.
            Err(e @ McapError::UnsupportedCompression(_)) => {
                return Err(BagError::Mcap {
                    path: self.path.clone(),
                    reason: e.to_string(),
                })
            }
            Err(e) => {
                self.damaged_chunks = true;
                self.suspect = Some(Suspect {
                    offset: at,
                    start,
                    end,
                    reason: e.to_string(),
                    channel_ids: BTreeSet::new(),
                });
            }
        }
        Ok(())
    }

    /// Takes in one verified record: schemas and channels are kept, messages linked to theirs.
    fn apply(
        &mut self,
        record: Record<'static>,
        messages: &mut Vec<Message<'static>>,
    ) -> Result<(), McapError> {
        match record {
            Record::Schema { header, data } => self.channels.add_schema(header, data),
            Record::Channel(channel) => self.channels.add_channel(channel),
            Record::Message { header, data } => {
                let channel = self
                    .channel(header.channel_id)
                    .ok_or(McapError::UnknownChannel(
                        header.sequence,
                        header.channel_id,
                    ))?;
                messages.push(Message {
                    channel,
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data: Cow::Owned(data.into_owned()),
                });
                Ok(())
            }
            Record::DataEnd(_) => {
                self.past_data_end = true;
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn channel(&self, id: u16) -> Option<Arc<Channel<'static>>> {
        self.channels
            .get(id)
            .or_else(|| self.summary_channels.get(&id).cloned())
    }

    /// Reports the damaged chunk once the message indexes after it are read.
    fn settle_suspect(&mut self) {
        let Some(s) = self.suspect.take() else {
            return;
        };
        let topics: BTreeSet<String> = s
            .channel_ids
            .iter()
            .map(|&id| match self.channel(id) {
                Some(c) => c.topic.clone(),
                None => format!("channel {id}"),
            })
            .collect();
        self.damage.push(Damage {
            path: self.path.clone(),
            place: Place::Chunk {
                offset: s.offset,
                topics: topics.into_iter().collect(),
                start: s.start,
                end: s.end,
            },
            reason: s.reason,
        });
    }
}

/// The records of one chunk (`body`: the chunk record after its opcode and length). The mcap
/// reader decompresses the whole chunk and checks its CRC before parsing any record of it, so a
/// damaged length inside cannot be trusted; `limit` bounds what a damaged size may allocate.
fn chunk_records(body: &[u8], limit: usize) -> Result<Vec<Record<'static>>, McapError> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(limit),
    );
    let mut prefix = [0u8; RECORD_PREFIX];
    prefix[0] = op::CHUNK;
    prefix[1..].copy_from_slice(&(body.len() as u64).to_le_bytes());
    let mut source = (&prefix[..]).chain(body);
    let mut records = Vec::new();
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(need) => {
                let n = read_some(&mut source, reader.insert(need))?;
                reader.notify_read(n);
            }
            LinearReadEvent::Record { opcode, data } => {
                records.push(mcap::parse_record(opcode, data)?.into_owned());
            }
        }
    }
    Ok(records)
}
