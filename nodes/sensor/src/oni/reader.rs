//! A pure-Rust .oni player, so recordings play where OpenNI2 is not installed. It reads the
//! 64-bit record layout (file version 1.0.1.0, every OpenNI2 recording), uncompressed and 16zT
//! depth, uncompressed and JPEG color. Every read is bounds-checked: a damaged or cut file ends
//! in one error naming the byte offset, after the frames before it were delivered.
use crate::oni::format::*;
use crate::oni::OniError;
use arlight_core::Intrinsics;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// What the file says about one stream.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StreamInfo {
    pub node_id: u32,
    pub name: String,
    pub node_type: u32,
    pub codec: u32,
    pub width: u32,
    pub height: u32,
    pub fps: u32,
    /// Frames in the stream, where the recording was closed properly.
    pub frames: Option<u32>,
    /// Horizontal and vertical field of view in radians (`xnFOV`).
    pub fov: Option<(f64, f64)>,
    /// fx, fy, cx, cy from our own `arlightIntrinsics` record.
    pub intrinsics: Option<[f64; 4]>,
}

impl StreamInfo {
    /// The camera: our exact record, else pinhole from the FOV with the centre as principal
    /// point (what OpenNI2 itself assumes), else `None`.
    pub fn camera(&self) -> Option<Intrinsics> {
        let (w, h) = (self.width, self.height);
        let [fx, fy, cx, cy] = match (self.intrinsics, self.fov) {
            (Some(k), _) => k,
            (None, Some((hfov, vfov))) => {
                let fx = w as f64 / 2.0 / (hfov / 2.0).tan();
                let fy = h as f64 / 2.0 / (vfov / 2.0).tan();
                [fx, fy, w as f64 / 2.0, h as f64 / 2.0]
            }
            (None, None) => return None,
        };
        let k = [fx, fy, cx, cy].map(|v| v as f32);
        k.iter().all(|v| v.is_finite()).then_some(Intrinsics {
            width: w,
            height: h,
            fx: k[0],
            fy: k[1],
            cx: k[2],
            cy: k[3],
        })
    }
}

/// One decoded image of a stream.
enum Image {
    Depth(Vec<u16>),
    Color(Vec<[u8; 3]>),
}

/// Reads records of an .oni file in order.
pub struct OniReader {
    file: BufReader<File>,
    path: PathBuf,
    pos: u64,
    data_start: u64,
    pub depth: StreamInfo,
    pub color: StreamInfo,
    /// File length at open: no record may claim more bytes than are left (a damaged size field
    /// must be an error, not a multi-gigabyte allocation).
    len: u64,
    done: bool,
    pending_depth: Option<(u64, Vec<u16>)>,
    pending_color: Option<(u64, Vec<[u8; 3]>)>,
}

impl OniReader {
    /// Opens `path` and reads the stream descriptions up to the first image; an error where
    /// the Rust reader cannot decode a stream (see [`OniReader::undecodable`]).
    pub fn open(path: &Path) -> Result<Self, OniError> {
        let r = Self::open_streams(path)?;
        match r.undecodable() {
            None => Ok(r),
            Some(reason) => Err(OniError::Unsupported {
                path: path.to_path_buf(),
                reason: format!("{reason}: set `sensor.oni_reader: openni2`"),
            }),
        }
    }

    /// Like [`OniReader::open`], but also for streams in codecs the Rust reader does not decode:
    /// what the file says about its streams (OpenNI2's player and `oni_reader: auto` read it).
    pub fn open_streams(path: &Path) -> Result<Self, OniError> {
        let file = File::open(path).map_err(|e| OniError::io(path, e))?;
        let len = file.metadata().map_err(|e| OniError::io(path, e))?.len();
        let mut r = Self {
            file: BufReader::new(file),
            path: path.to_path_buf(),
            len,
            pos: 0,
            data_start: 0,
            depth: StreamInfo::default(),
            color: StreamInfo::default(),
            done: false,
            pending_depth: None,
            pending_color: None,
        };
        let not_oni = |reason: String| OniError::NotOni {
            path: path.to_path_buf(),
            reason,
        };
        let mut header = [0u8; FILE_HEADER_SIZE];
        r.file
            .read_exact(&mut header)
            .map_err(|_| not_oni("shorter than the 24-byte file header".into()))?;
        r.pos = FILE_HEADER_SIZE as u64;
        if header[0..4] != FILE_MAGIC {
            return Err(not_oni(format!(
                "it starts with {:?}, not NI10",
                &header[0..4]
            )));
        }
        if header[4..12] != FILE_VERSION {
            let v = &header[4..8];
            return Err(OniError::Unsupported {
                path: path.to_path_buf(),
                reason: format!(
                    "file format {}.{}.{} is the old 32-bit layout of OpenNI 1; re-record it with OpenNI2 (NiViewer) or set `sensor.oni_reader: openni2`",
                    v[0], v[1], v[2]
                ),
            });
        }
        let mut nodes: Vec<StreamInfo> = Vec::new();
        loop {
            let at = r.pos;
            let (h, fields) = r.read_head().map_err(|e| e.at_path(path))?;
            if h.kind == RECORD_NEW_DATA || h.kind == RECORD_END {
                r.seek(at)?;
                r.data_start = at;
                break;
            }
            r.skip(h.payload_size as u64)?;
            Self::describe(&mut nodes, &h, &fields, at).map_err(|e| e.at_path(path))?;
        }
        let pick = |t: u32, what: &str| {
            nodes
                .iter()
                .find(|n| n.node_type == t)
                .cloned()
                .ok_or_else(|| OniError::Unsupported {
                    path: path.to_path_buf(),
                    reason: format!(
                        "the recording has no {what} stream; arlight needs depth and color"
                    ),
                })
        };
        r.depth = pick(NODE_TYPE_DEPTH, "depth")?;
        r.color = pick(NODE_TYPE_IMAGE, "color")?;
        if (r.depth.width, r.depth.height) != (r.color.width, r.color.height) {
            return Err(OniError::Unsupported {
                path: path.to_path_buf(),
                reason: format!(
                    "depth is {}x{} but color is {}x{}; arlight needs depth registered to color (record with registration on)",
                    r.depth.width, r.depth.height, r.color.width, r.color.height
                ),
            });
        }
        Ok(r)
    }

    /// Why the Rust reader cannot decode this file's depth or color stream, or `None` where it
    /// can (uncompressed or 16zT depth, uncompressed or JPEG color).
    pub fn undecodable(&self) -> Option<String> {
        let (depth, color) = (&self.depth, &self.color);
        let lacking = [(depth, CODEC_16ZT), (color, CODEC_JPEG)]
            .into_iter()
            .find(|(s, other)| s.codec != CODEC_NONE && s.codec != *other)?
            .0;
        Some(format!(
            "stream `{}` uses codec `{}`, which the Rust reader does not decode (it reads NONE, 16zT depth, JPEG color)",
            lacking.name,
            codec_name(lacking.codec)
        ))
    }

    /// Frames of the recording where it says (depth and color pair one to one).
    pub fn frames(&self) -> Option<u32> {
        match (self.depth.frames, self.color.frames) {
            (Some(d), Some(c)) => Some(d.min(c)),
            _ => None,
        }
    }

    /// Starts again at the first image.
    pub fn rewind(&mut self) -> Result<(), OniError> {
        self.seek(self.data_start)?;
        self.done = false;
        self.pending_depth = None;
        self.pending_color = None;
        Ok(())
    }

    /// The next depth + color pair: `(timestamp µs of the color image, depth mm, color)`.
    /// A pair forms from the newest depth and color images once both have arrived, whichever
    /// comes first; `Ok(None)` at the end; an error once where the file is damaged, then `None`.
    #[allow(clippy::type_complexity)]
    pub fn next_pair(&mut self) -> Result<Option<(u64, Vec<u16>, Vec<[u8; 3]>)>, OniError> {
        while !self.done {
            match self.next_image() {
                Ok(Some((ts, Image::Depth(d)))) => self.pending_depth = Some((ts, d)),
                Ok(Some((ts, Image::Color(c)))) => self.pending_color = Some((ts, c)),
                Ok(None) => self.done = true,
                Err(e) => {
                    self.done = true;
                    return Err(e.at_path(&self.path));
                }
            }
            if self.pending_depth.is_some() && self.pending_color.is_some() {
                let (_, d) = self.pending_depth.take().unwrap_or_default();
                let (ts, c) = self.pending_color.take().unwrap_or_default();
                return Ok(Some((ts, d, c)));
            }
        }
        Ok(None)
    }

    /// Passes over the next `n` depth + color pairs without decoding them (the pairs
    /// [`OniReader::next_pair`] would return); the number passed, fewer where the file ends.
    /// A damaged record is an error, as in `next_pair`.
    pub fn skip_pairs(&mut self, n: usize) -> Result<usize, OniError> {
        let (mut passed, mut depth, mut color) = (0, false, false);
        while passed < n && !self.done {
            let h = self.pass_record().map_err(|e| {
                self.done = true;
                e.at_path(&self.path)
            })?;
            match h.kind {
                RECORD_END => self.done = true,
                RECORD_NEW_DATA => {
                    depth |= h.node_id == self.depth.node_id;
                    color |= h.node_id == self.color.node_id;
                }
                _ => {}
            }
            if depth && color {
                (passed, depth, color) = (passed + 1, false, false);
            }
        }
        Ok(passed)
    }

    /// Reads one record's header and steps over its payload (checked against the file's end).
    fn pass_record(&mut self) -> Result<RecordHeader, OniError> {
        let at = self.pos;
        let (h, _) = match self.read_head() {
            Err(OniError::Corrupt { reason, .. }) if reason == END_OF_FILE => {
                return Err(OniError::corrupt(
                    at,
                    "the file ends without an end record (cut short?)",
                ));
            }
            other => other?,
        };
        if h.kind != RECORD_END {
            self.check_room(h.payload_size as u64, at)?;
            self.skip(h.payload_size as u64)?;
        }
        Ok(h)
    }

    fn next_image(&mut self) -> Result<Option<(u64, Image)>, OniError> {
        loop {
            let at = self.pos;
            let (h, fields) = match self.read_head() {
                Err(OniError::Corrupt { reason, .. }) if reason == END_OF_FILE => {
                    return Err(OniError::corrupt(
                        at,
                        "the file ends without an end record (cut short?)",
                    ));
                }
                other => other?,
            };
            match h.kind {
                RECORD_END => return Ok(None),
                RECORD_NEW_DATA => {
                    let mut f = FieldReader::new(&fields, at);
                    let ts = f.u64()?;
                    let payload = self.read_payload(h.payload_size, at)?;
                    let image = if h.node_id == self.depth.node_id {
                        Image::Depth(
                            decode_depth(&self.depth, &payload)
                                .map_err(|r| OniError::corrupt(at, &r))?,
                        )
                    } else if h.node_id == self.color.node_id {
                        Image::Color(
                            decode_color(&self.color, &payload)
                                .map_err(|r| OniError::corrupt(at, &r))?,
                        )
                    } else {
                        continue;
                    };
                    return Ok(Some((ts, image)));
                }
                _ => self.skip(h.payload_size as u64)?,
            }
        }
    }

    /// Updates the stream table from one descriptive record.
    fn describe(
        nodes: &mut Vec<StreamInfo>,
        h: &RecordHeader,
        fields: &[u8],
        at: u64,
    ) -> Result<(), OniError> {
        let mut f = FieldReader::new(fields, at);
        if h.kind == RECORD_NODE_ADDED || h.kind == RECORD_NODE_ADDED_1_0_0_5 {
            let name = f.string()?;
            let (node_type, codec, frames) = (f.u32()?, f.u32()?, f.u32()?);
            nodes.retain(|n| n.node_id != h.node_id);
            nodes.push(StreamInfo {
                node_id: h.node_id,
                name,
                node_type,
                codec,
                frames: (frames != u32::MAX).then_some(frames),
                ..Default::default()
            });
            return Ok(());
        }
        let is_property = [
            RECORD_INT_PROPERTY,
            RECORD_REAL_PROPERTY,
            RECORD_STRING_PROPERTY,
            RECORD_GENERAL_PROPERTY,
        ];
        let Some(node) = nodes.iter_mut().find(|n| n.node_id == h.node_id) else {
            return Ok(());
        };
        if !is_property.contains(&h.kind) {
            return Ok(());
        }
        let (name, value) = f.property()?;
        let mut v = FieldReader::new(value, at);
        match name.as_str() {
            PROP_MAP_OUTPUT_MODE => {
                (node.width, node.height, node.fps) = (v.u32()?, v.u32()?, v.u32()?)
            }
            PROP_FOV => node.fov = Some((f64::from_bits(v.u64()?), f64::from_bits(v.u64()?))),
            PROP_ARLIGHT_INTRINSICS => {
                let mut k = [0.0; 4];
                for x in &mut k {
                    *x = f64::from_bits(v.u64()?);
                }
                node.intrinsics = Some(k);
            }
            _ => {}
        }
        Ok(())
    }

    fn read_head(&mut self) -> Result<(RecordHeader, Vec<u8>), OniError> {
        let at = self.pos;
        let mut raw = [0u8; RECORD_HEADER_SIZE];
        self.read_exact(&mut raw, at)?;
        let h = RecordHeader::decode(&raw, at)?;
        let n = h.fields_size as usize - RECORD_HEADER_SIZE;
        self.check_room(n as u64, at)?;
        let mut fields = vec![0u8; n];
        self.read_exact(&mut fields, at)?;
        Ok((h, fields))
    }

    fn read_payload(&mut self, size: u32, at: u64) -> Result<Vec<u8>, OniError> {
        self.check_room(size as u64, at)?;
        let mut payload = vec![0u8; size as usize];
        self.read_exact(&mut payload, at)?;
        Ok(payload)
    }

    fn check_room(&self, n: u64, at: u64) -> Result<(), OniError> {
        if self.pos.saturating_add(n) > self.len {
            return Err(OniError::corrupt(at, END_OF_FILE));
        }
        Ok(())
    }

    fn read_exact(&mut self, buf: &mut [u8], at: u64) -> Result<(), OniError> {
        match self.file.read_exact(buf) {
            Ok(()) => {
                self.pos += buf.len() as u64;
                Ok(())
            }
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                Err(OniError::corrupt(at, END_OF_FILE))
            }
            Err(e) => Err(OniError::io(&self.path, e)),
        }
    }

    fn skip(&mut self, n: u64) -> Result<(), OniError> {
        self.seek(self.pos + n)
    }

    fn seek(&mut self, to: u64) -> Result<(), OniError> {
        self.file
            .seek(SeekFrom::Start(to))
            .map_err(|e| OniError::io(&self.path, e))?;
        self.pos = to;
        Ok(())
    }
}

const END_OF_FILE: &str = "the file ends inside this record (cut short?)";

fn decode_depth(s: &StreamInfo, payload: &[u8]) -> Result<Vec<u16>, String> {
    let pixels = s.width as usize * s.height as usize;
    if s.codec == CODEC_16ZT {
        return decompress_16zt(payload, pixels);
    }
    if payload.len() != pixels * 2 {
        return Err(format!(
            "depth image holds {} bytes, {}x{} needs {}",
            payload.len(),
            s.width,
            s.height,
            pixels * 2
        ));
    }
    Ok(payload
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect())
}

fn decode_color(s: &StreamInfo, payload: &[u8]) -> Result<Vec<[u8; 3]>, String> {
    let pixels = s.width as usize * s.height as usize;
    let rgb = if s.codec == CODEC_JPEG {
        let img = image::load_from_memory_with_format(payload, image::ImageFormat::Jpeg)
            .map_err(|e| format!("color JPEG does not decode: {e}"))?;
        if (img.width(), img.height()) != (s.width, s.height) {
            return Err(format!(
                "color JPEG is {}x{}, the stream is {}x{}",
                img.width(),
                img.height(),
                s.width,
                s.height
            ));
        }
        img.to_rgb8().into_raw()
    } else {
        payload.to_vec()
    };
    if rgb.len() != pixels * 3 {
        return Err(format!(
            "color image holds {} bytes, {}x{} RGB needs {}",
            rgb.len(),
            s.width,
            s.height,
            pixels * 3
        ));
    }
    Ok(rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect())
}
