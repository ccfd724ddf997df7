//! Writes RGB-D frames as an .oni recording that OpenNI2's player reads: the records its own
//! recorder (`Source/Core/OniRecorder.cpp`) emits — per stream a node-added record, its
//! properties (video mode, pixel format, FOV, cropping, mirroring) and state-ready; then a
//! data-begin per stream; one new-data record per image; an end record. Frame counts and the largest
//! timestamp are patched in at [`OniWriter::finish`]; until then they read "unknown", as in a
//! recording cut short, so a file whose writer died still plays up to the break.
use crate::frame::RgbdFrame;
use crate::oni::format::*;
use crate::oni::OniError;
use arlight_core::Intrinsics;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// How depth images are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DepthCodec {
    /// Raw 16-bit millimetres (codec `NONE`).
    #[default]
    Uncompressed,
    /// OpenNI's lossless 16zT, what its own recorder writes for depth (about 4× smaller).
    Z16T,
}

/// How color images are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorCodec {
    /// Raw RGB888 (codec `NONE`), bit-exact.
    #[default]
    Uncompressed,
    /// JPEG at this quality (1–100), what OpenNI2's recorder writes when lossy compression is
    /// allowed; decoders may differ by a few codes per channel.
    Jpeg(u8),
}

/// Options of [`OniWriter::create`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OniWriterOptions {
    /// Frame rate written into the video mode (players pace by timestamps, not by this).
    pub fps: u32,
    pub depth_codec: DepthCodec,
    pub color_codec: ColorCodec,
}

impl Default for OniWriterOptions {
    fn default() -> Self {
        Self {
            fps: 30,
            depth_codec: DepthCodec::Uncompressed,
            color_codec: ColorCodec::Uncompressed,
        }
    }
}

const DEPTH_NODE: u32 = 1;
const COLOR_NODE: u32 = 2;
const DEPTH_NAME: &str = "Depth";
const COLOR_NAME: &str = "Image";

/// Where a stream's patchable records sit, and its last new-data record (the undo chain).
#[derive(Debug, Default, Clone, Copy)]
struct NodeState {
    added_pos: u64,
    data_begin_pos: u64,
    last_data_pos: u64,
}

/// An .oni file being written: depth in 1 mm steps (`DEPTH_1_MM`, what the devices deliver) and
/// color as RGB888, one depth and one color record per frame with the same frame number and
/// timestamp (the frame's stamp in microseconds).
pub struct OniWriter {
    out: BufWriter<File>,
    path: PathBuf,
    camera: Intrinsics,
    options: OniWriterOptions,
    pos: u64,
    frames: u32,
    max_timestamp: u64,
    nodes: [NodeState; 2],
}

impl OniWriter {
    /// Creates (truncates) `path` and writes the stream descriptions for `camera`.
    pub fn create(
        path: &Path,
        camera: Intrinsics,
        options: OniWriterOptions,
    ) -> Result<Self, OniError> {
        let file = File::create(path).map_err(|e| OniError::io(path, e))?;
        let mut w = Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            camera,
            options,
            pos: 0,
            frames: 0,
            max_timestamp: 0,
            nodes: [NodeState::default(); 2],
        };
        w.put(&file_header(u64::MAX))?;
        for node in [DEPTH_NODE, COLOR_NODE] {
            w.describe(node)?;
        }
        for node in [DEPTH_NODE, COLOR_NODE] {
            w.begin_data(node)?;
        }
        Ok(w)
    }

    /// Appends one frame. Its stamp must not be negative nor earlier than the previous one, and
    /// its images must have the camera's size.
    pub fn write_frame(&mut self, frame: &RgbdFrame) -> Result<(), OniError> {
        let (w, h) = (self.camera.width, self.camera.height);
        for (what, fw, fh) in [
            ("color", frame.color.width(), frame.color.height()),
            ("depth", frame.depth.width(), frame.depth.height()),
        ] {
            if (fw, fh) != (w, h) {
                return Err(self.refuse(format!(
                    "frame at {} s: {what} is {fw}x{fh}, the recording is {w}x{h}",
                    frame.stamp
                )));
            }
        }
        let stamp_us = (frame.stamp.nanos() + 500).div_euclid(1000);
        if stamp_us < 0 {
            return Err(self.refuse(format!(
                "stamp {} s cannot be an .oni timestamp (microseconds ≥ 0)",
                frame.stamp
            )));
        }
        let ts = stamp_us as u64;
        if self.frames > 0 && ts < self.max_timestamp {
            return Err(self.refuse(format!(
                "stamp {} s is earlier than the previous frame's",
                frame.stamp
            )));
        }
        let depth = frame.depth.to_u16(1000.0);
        let depth_bytes = match self.options.depth_codec {
            DepthCodec::Uncompressed => depth.iter().flat_map(|d| d.to_le_bytes()).collect(),
            DepthCodec::Z16T => compress_16zt(&depth).ok_or_else(|| {
                self.refuse(format!(
                    "frame at {} s has more than 32768 distinct depths, which 16zT cannot index: write it with DepthCodec::Uncompressed",
                    frame.stamp
                ))
            })?,
        };
        let mut color: Vec<u8> = frame.color.as_slice().iter().flatten().copied().collect();
        if let ColorCodec::Jpeg(quality) = self.options.color_codec {
            let mut jpeg = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, quality.clamp(1, 100))
                .encode(&color, w, h, image::ExtendedColorType::Rgb8)
                .map_err(|e| {
                    self.refuse(format!(
                        "frame at {} s: JPEG encoding failed: {e}",
                        frame.stamp
                    ))
                })?;
            color = jpeg;
        }
        self.frames += 1;
        self.max_timestamp = ts;
        self.new_data(DEPTH_NODE, ts, &depth_bytes)?;
        self.new_data(COLOR_NODE, ts, &color)
    }

    /// Writes the end record, patches frame counts and the largest timestamp in and leaves the
    /// side-car digest ([`crate::oni::digest`]); returns the number of frames written.
    pub fn finish(mut self) -> Result<u32, OniError> {
        self.record(RECORD_END, 0, 0, Fields::default(), &[])?;
        self.out.flush().map_err(|e| OniError::io(&self.path, e))?;
        let (frames, max_ts, nodes) = (self.frames, self.max_timestamp, self.nodes);
        let file = self.out.get_mut();
        let mut patch = |at: u64, bytes: &[u8]| {
            file.seek(SeekFrom::Start(at))?;
            file.write_all(bytes)
        };
        let result = (|| {
            patch(0, &file_header(max_ts))?;
            for (i, node) in nodes.iter().enumerate() {
                let name = if i == 0 { DEPTH_NAME } else { COLOR_NAME };
                // Node added: header, name string, type, codec, then frames and timestamps.
                let counts_at =
                    node.added_pos + (RECORD_HEADER_SIZE + 4 + name.len() + 1 + 8) as u64;
                patch(
                    counts_at,
                    &Fields::default().u32(frames).u64(0).u64(max_ts).0,
                )?;
                let begin_at = node.data_begin_pos + RECORD_HEADER_SIZE as u64;
                patch(begin_at, &Fields::default().u32(frames).u64(max_ts).0)?;
            }
            Ok::<(), std::io::Error>(())
        })();
        let result = result.and_then(|()| self.out.get_ref().sync_all());
        result.map_err(|e| OniError::io(&self.path, e))?;
        crate::oni::digest::write(&self.path)?;
        Ok(frames)
    }

    fn refuse(&self, reason: String) -> OniError {
        OniError::Write {
            path: self.path.clone(),
            reason,
        }
    }

    fn put(&mut self, bytes: &[u8]) -> Result<(), OniError> {
        self.out
            .write_all(bytes)
            .map_err(|e| OniError::io(&self.path, e))?;
        self.pos += bytes.len() as u64;
        Ok(())
    }

    /// Writes one record; returns its file offset.
    fn record(
        &mut self,
        kind: u32,
        node_id: u32,
        undo_pos: u64,
        fields: Fields,
        payload: &[u8],
    ) -> Result<u64, OniError> {
        let at = self.pos;
        let header = RecordHeader {
            kind,
            node_id,
            fields_size: (RECORD_HEADER_SIZE + fields.0.len()) as u32,
            payload_size: payload.len() as u32,
            undo_pos,
        };
        self.put(&header.encode())?;
        self.put(&fields.0)?;
        self.put(payload)?;
        Ok(at)
    }

    fn property(&mut self, kind: u32, node: u32, name: &str, value: &[u8]) -> Result<(), OniError> {
        let fields = Fields::default()
            .string(name)
            .u32(value.len() as u32)
            .bytes(value);
        self.record(kind, node, 0, fields, &[]).map(|_| ())
    }

    fn int_property(&mut self, node: u32, name: &str, value: u64) -> Result<(), OniError> {
        self.property(RECORD_INT_PROPERTY, node, name, &value.to_le_bytes())
    }

    /// The records that make a stream: the order is the recorder's, and the player needs each
    /// node's state-ready record before the next node is added.
    fn describe(&mut self, node: u32) -> Result<(), OniError> {
        let k = self.camera;
        let depth = node == DEPTH_NODE;
        let (name, node_type, bytes_per_pixel) = if depth {
            (DEPTH_NAME, NODE_TYPE_DEPTH, 2)
        } else {
            (COLOR_NAME, NODE_TYPE_IMAGE, 3)
        };
        let codec = match (depth, self.options.depth_codec, self.options.color_codec) {
            (true, DepthCodec::Z16T, _) => CODEC_16ZT,
            (false, _, ColorCodec::Jpeg(_)) => CODEC_JPEG,
            _ => CODEC_NONE,
        };
        let added = Fields::default()
            .string(name)
            .u32(node_type)
            .u32(codec)
            .u32(u32::MAX)
            .u64(0)
            .u64(u64::MAX)
            .u64(0);
        let added_pos = self.record(RECORD_NODE_ADDED, node, 0, added, &[])?;
        let frame_size = (k.width as u64) * (k.height as u64) * bytes_per_pixel;
        self.int_property(node, PROP_REQUIRED_FRAME_SIZE, frame_size)?;
        self.int_property(node, PROP_IS_GENERATING, 1)?;
        if depth {
            self.int_property(node, PROP_MAX_DEPTH, u16::MAX as u64)?;
        }
        let mode = Fields::default()
            .u32(k.width)
            .u32(k.height)
            .u32(self.options.fps);
        self.property(RECORD_GENERAL_PROPERTY, node, PROP_MAP_OUTPUT_MODE, &mode.0)?;
        let (xn_format, oni_format) = if depth {
            (
                XN_PIXEL_FORMAT_GRAYSCALE_16_BIT,
                ONI_PIXEL_FORMAT_DEPTH_1_MM,
            )
        } else {
            (XN_PIXEL_FORMAT_RGB24, ONI_PIXEL_FORMAT_RGB888)
        };
        self.int_property(node, PROP_PIXEL_FORMAT, xn_format)?;
        self.int_property(node, PROP_ONI_PIXEL_FORMAT, oni_format)?;
        let hfov = 2.0 * (k.width as f64 / (2.0 * k.fx as f64)).atan();
        let vfov = 2.0 * (k.height as f64 / (2.0 * k.fy as f64)).atan();
        let fov = Fields::default().u64(hfov.to_bits()).u64(vfov.to_bits());
        self.property(RECORD_GENERAL_PROPERTY, node, PROP_FOV, &fov.0)?;
        // XnCropping: XnBool enabled (4 bytes), x, y offsets and sizes (u16 each): disabled.
        let cropping = Fields::default().u32(0).bytes(&[0u8; 8]);
        self.property(RECORD_GENERAL_PROPERTY, node, PROP_CROPPING, &cropping.0)?;
        self.int_property(node, PROP_MIRROR, 0)?;
        let camera = [k.fx, k.fy, k.cx, k.cy].map(|v| (v as f64).to_bits());
        let camera = camera.iter().fold(Fields::default(), |f, &b| f.u64(b));
        self.property(
            RECORD_GENERAL_PROPERTY,
            node,
            PROP_ARLIGHT_INTRINSICS,
            &camera.0,
        )?;
        self.record(RECORD_NODE_STATE_READY, node, 0, Fields::default(), &[])?;
        self.nodes[(node - 1) as usize].added_pos = added_pos;
        Ok(())
    }

    /// Data-begin records come after every stream is described: the player stops reading the
    /// file's head at the first one, so a stream described after it would not exist.
    fn begin_data(&mut self, node: u32) -> Result<(), OniError> {
        let begin = Fields::default().u32(u32::MAX).u64(u64::MAX);
        let at = self.record(RECORD_NODE_DATA_BEGIN, node, 0, begin, &[])?;
        self.nodes[(node - 1) as usize].data_begin_pos = at;
        Ok(())
    }

    fn new_data(&mut self, node: u32, ts: u64, payload: &[u8]) -> Result<(), OniError> {
        let state = self.nodes[(node - 1) as usize];
        let fields = Fields::default().u64(ts).u32(self.frames);
        let at = self.record(RECORD_NEW_DATA, node, state.last_data_pos, fields, payload)?;
        self.nodes[(node - 1) as usize].last_data_pos = at;
        Ok(())
    }
}

/// Magic, version, largest timestamp, largest node id.
fn file_header(max_timestamp: u64) -> Vec<u8> {
    Fields::default()
        .bytes(&FILE_MAGIC)
        .bytes(&FILE_VERSION)
        .u64(max_timestamp)
        .u32(COLOR_NODE)
        .0
}

/// Writes every frame of `source` to `path` (a TUM folder or a synthetic scene → .oni); frames
/// the source cannot read are logged and skipped, as the node does. Returns the frames written.
pub fn record(
    source: &mut dyn crate::frame::FrameSource,
    path: &Path,
    options: OniWriterOptions,
) -> Result<u32, crate::SourceError> {
    let mut writer = OniWriter::create(path, source.intrinsics(), options)?;
    loop {
        match source.next_frame() {
            Ok(Some(frame)) => writer.write_frame(&frame)?,
            Ok(None) => break,
            Err(e) => tracing::warn!(reason = e.reason(), "frame skipped: {e}"),
        }
    }
    Ok(writer.finish()?)
}
