//! The ONI file format as OpenNI2's file driver (`Source/Drivers/OniFile/DataRecords.h`) reads
//! it: a 24-byte file header, then records of a 28-byte header (magic `NIR\0`, type, node id,
//! fields size including the header, payload size, undo position) followed by the record's
//! fields and its payload. One place for the byte layout, so the writer and the pure-Rust
//! reader cannot disagree about it; the 16zT depth codec (`XnStreamCompression.cpp`) lives here
//! for the same reason.
use crate::oni::OniError;

/// `NI10`, version 1.0.1.0: the newest layout the player reads (64-bit file positions).
pub const FILE_MAGIC: [u8; 4] = *b"NI10";
pub const FILE_VERSION: [u8; 8] = [1, 0, 1, 0, 0, 0, 0, 0];
pub const FILE_HEADER_SIZE: usize = 24;
/// "NIR\0" read as a little-endian u32.
pub const RECORD_MAGIC: u32 = 0x0052_494E;
pub const RECORD_HEADER_SIZE: usize = 28;

pub const RECORD_INT_PROPERTY: u32 = 0x03;
pub const RECORD_REAL_PROPERTY: u32 = 0x04;
pub const RECORD_STRING_PROPERTY: u32 = 0x05;
pub const RECORD_GENERAL_PROPERTY: u32 = 0x06;
pub const RECORD_NODE_REMOVED: u32 = 0x07;
pub const RECORD_NODE_DATA_BEGIN: u32 = 0x08;
pub const RECORD_NODE_STATE_READY: u32 = 0x09;
pub const RECORD_NEW_DATA: u32 = 0x0A;
pub const RECORD_END: u32 = 0x0B;
pub const RECORD_NODE_ADDED_1_0_0_5: u32 = 0x0C;
pub const RECORD_NODE_ADDED: u32 = 0x0D;
pub const RECORD_SEEK_TABLE: u32 = 0x0E;

/// `XnProductionNodeType` of the streams we read and write.
pub const NODE_TYPE_DEPTH: u32 = 2;
pub const NODE_TYPE_IMAGE: u32 = 3;

/// `XN_CODEC_ID(c1, c2, c3, c4)`: the four characters as a little-endian u32.
pub const fn codec_id(name: &[u8; 4]) -> u32 {
    u32::from_le_bytes(*name)
}
pub const CODEC_NONE: u32 = codec_id(b"NONE");
pub const CODEC_16ZT: u32 = codec_id(b"16zT");
pub const CODEC_JPEG: u32 = codec_id(b"JPEG");

/// A codec's four characters (`16zT`), as the file spells them.
pub fn codec_name(codec: u32) -> String {
    String::from_utf8_lossy(&codec.to_le_bytes()).into_owned()
}

/// `OniPixelFormat` values (OniCTypes.h).
pub const ONI_PIXEL_FORMAT_DEPTH_1_MM: u64 = 100;
pub const ONI_PIXEL_FORMAT_RGB888: u64 = 200;
/// `XnPixelFormat` values of OpenNI 1 (`xnPixelFormat`), which the player maps to the above.
pub const XN_PIXEL_FORMAT_RGB24: u64 = 1;
pub const XN_PIXEL_FORMAT_GRAYSCALE_16_BIT: u64 = 4;

pub const PROP_REQUIRED_FRAME_SIZE: &str = "oniRequiredFrameSize";
pub const PROP_IS_GENERATING: &str = "xnIsGenerating";
pub const PROP_MAX_DEPTH: &str = "xnDeviceMaxDepth";
pub const PROP_MAP_OUTPUT_MODE: &str = "xnMapOutputMode";
pub const PROP_PIXEL_FORMAT: &str = "xnPixelFormat";
pub const PROP_ONI_PIXEL_FORMAT: &str = "oniPixelFormat";
pub const PROP_FOV: &str = "xnFOV";
/// Without this record the player's stream cannot read its cropping property and drops every
/// frame (PlayerStream::OnNewDataCallback), so every stream we write carries one (disabled).
pub const PROP_CROPPING: &str = "xnCropping";
pub const PROP_MIRROR: &str = "xnMirror";
/// Our own record: fx fy cx cy as four f64. The OpenNI2 player ignores names it does not know;
/// with it the camera survives the round trip exactly instead of being rebuilt from the FOV.
pub const PROP_ARLIGHT_INTRINSICS: &str = "arlightIntrinsics";

/// One record header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordHeader {
    pub kind: u32,
    pub node_id: u32,
    /// Header plus fields, in bytes.
    pub fields_size: u32,
    pub payload_size: u32,
    pub undo_pos: u64,
}

impl RecordHeader {
    pub fn encode(&self) -> [u8; RECORD_HEADER_SIZE] {
        let mut out = [0u8; RECORD_HEADER_SIZE];
        out[0..4].copy_from_slice(&RECORD_MAGIC.to_le_bytes());
        out[4..8].copy_from_slice(&self.kind.to_le_bytes());
        out[8..12].copy_from_slice(&self.node_id.to_le_bytes());
        out[12..16].copy_from_slice(&self.fields_size.to_le_bytes());
        out[16..20].copy_from_slice(&self.payload_size.to_le_bytes());
        out[20..28].copy_from_slice(&self.undo_pos.to_le_bytes());
        out
    }

    /// Parses a header; `at` (file offset) only names the place in the error.
    pub fn decode(bytes: &[u8; RECORD_HEADER_SIZE], at: u64) -> Result<Self, OniError> {
        let u32_at =
            |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        if u32_at(0) != RECORD_MAGIC {
            return Err(OniError::corrupt(at, "record magic is not NIR"));
        }
        let mut undo = [0u8; 8];
        undo.copy_from_slice(&bytes[20..28]);
        let header = Self {
            kind: u32_at(4),
            node_id: u32_at(8),
            fields_size: u32_at(12),
            payload_size: u32_at(16),
            undo_pos: u64::from_le_bytes(undo),
        };
        if (header.fields_size as usize) < RECORD_HEADER_SIZE {
            return Err(OniError::corrupt(
                at,
                "record fields size is below the header size",
            ));
        }
        Ok(header)
    }
}

/// Builds the fields of a record after its header.
#[derive(Debug, Default)]
pub struct Fields(pub Vec<u8>);

impl Fields {
    pub fn u32(mut self, v: u32) -> Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u64(mut self, v: u64) -> Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn bytes(mut self, v: &[u8]) -> Self {
        self.0.extend_from_slice(v);
        self
    }
    /// `Record::WriteString`: u32 length including the terminating NUL, then the bytes.
    pub fn string(self, s: &str) -> Self {
        let with_nul = [s.as_bytes(), &[0]].concat();
        self.u32(with_nul.len() as u32).bytes(&with_nul)
    }
}

/// Reads the fields of one record; every read is bounds-checked, so a damaged record is an
/// error naming its offset, never a panic.
pub struct FieldReader<'a> {
    buf: &'a [u8],
    pos: usize,
    at: u64,
}

impl<'a> FieldReader<'a> {
    /// `buf` holds the fields after the header; `at` is the record's file offset.
    pub fn new(buf: &'a [u8], at: u64) -> Self {
        Self { buf, pos: 0, at }
    }
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], OniError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        let end = end.ok_or_else(|| OniError::corrupt(self.at, "record fields end early"))?;
        let out = &self.buf[self.pos..end];
        self.pos = end;
        Ok(out)
    }
    pub fn u32(&mut self) -> Result<u32, OniError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    pub fn u64(&mut self) -> Result<u64, OniError> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    pub fn string(&mut self) -> Result<String, OniError> {
        let n = self.u32()? as usize;
        let b = self.take(n)?;
        let text = b.split(|&c| c == 0).next().unwrap_or_default();
        Ok(String::from_utf8_lossy(text).into_owned())
    }
    /// A property record's name and value bytes (`GeneralPropRecord::Decode`).
    pub fn property(&mut self) -> Result<(String, &'a [u8]), OniError> {
        let name = self.string()?;
        let size = self.u32()? as usize;
        Ok((name, self.take(size)?))
    }
}

/// Encodes depth with the 16zT codec (`XnStreamCompressDepth16ZWithEmbTable`): a table of the
/// distinct values, then the table indices as nibble-packed differences with zero runs.
/// `None` when the frame has more than 32768 distinct values: the codec marks a full index by a
/// clear top bit, so larger indices cannot be written (the caller stores the frame uncompressed).
pub fn compress_16zt(input: &[u16]) -> Option<Vec<u8>> {
    let mut used = vec![false; 1 << 16];
    for &v in input {
        used[v as usize] = true;
    }
    let mut index = vec![0u16; 1 << 16];
    let mut table = Vec::new();
    for (value, _) in used.iter().enumerate().filter(|(_, &u)| u) {
        index[value] = table.len() as u16;
        table.push(value as u16);
    }
    if table.len() > 1 << 15 {
        return None;
    }
    let mut out = Vec::with_capacity(input.len());
    out.extend_from_slice(&(table.len() as u16).to_le_bytes());
    for v in &table {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let Some((&first, rest)) = input.split_first() else {
        return Some(out);
    };
    let mut last = index[first as usize];
    out.extend_from_slice(&last.to_le_bytes());
    let (mut stage, mut ch, mut zeros) = (false, 0u8, 0u8);
    for &v in rest {
        let cur = index[v as usize];
        let diff = last as i32 - cur as i32;
        if diff.abs() <= 6 {
            let nibble = (diff + 6) as u8;
            if !stage {
                ch = nibble << 4;
                stage = true;
            } else {
                ch += nibble;
                if ch == 0x66 {
                    zeros += 1;
                    if zeros == 15 {
                        out.push(0xEF);
                        zeros = 0;
                    }
                } else {
                    if zeros != 0 {
                        out.push(0xE0 + zeros);
                        zeros = 0;
                    }
                    out.push(ch);
                }
                stage = false;
            }
        } else {
            if zeros != 0 {
                out.push(0xE0 + zeros);
                zeros = 0;
            }
            out.push(if stage { ch + 0x0F } else { 0xFF });
            stage = false;
            if diff.abs() <= 63 {
                out.push((diff + 192) as u8);
            } else {
                out.extend_from_slice(&cur.to_be_bytes());
            }
        }
        last = cur;
    }
    // OpenNI's encoder writes the pending half byte before the pending run of unchanged pairs,
    // which its own decoder then applies in the wrong order (the last pixels of a frame come out
    // one step off); the run goes first here, which both decoders read correctly.
    if zeros != 0 {
        out.push(0xE0 + zeros);
    }
    if stage {
        out.push(ch + 0x0D);
    }
    Some(out)
}

/// Decodes 16zT (`XnStreamUncompressDepth16ZWithEmbTable`) into exactly `pixels` values.
/// `Err` says what is wrong with the data (table index out of range, too many or too few pixels).
pub fn decompress_16zt(input: &[u8], pixels: usize) -> Result<Vec<u16>, String> {
    let short = || "16zT data ends early".to_string();
    let byte = |i: usize| input.get(i).copied().ok_or_else(short);
    let word = |i: usize| Ok::<u16, String>(u16::from_le_bytes([byte(i)?, byte(i + 1)?]));
    let count = word(0)? as usize;
    let table: Vec<u16> = (0..count)
        .map(|i| word(2 + 2 * i))
        .collect::<Result<_, _>>()?;
    let mut out = Vec::with_capacity(pixels);
    let push = |out: &mut Vec<u16>, idx: u16| -> Result<(), String> {
        let v = table
            .get(idx as usize)
            .ok_or_else(|| format!("16zT table index {idx} outside its {count} entries"))?;
        if out.len() == pixels {
            return Err(format!("16zT data holds more than {pixels} pixels"));
        }
        out.push(*v);
        Ok(())
    };
    let mut p = 2 + 2 * count;
    let mut last = word(p)?;
    push(&mut out, last)?;
    p += 2;
    while p < input.len() {
        let c = input[p];
        if c < 0xE0 {
            last = last.wrapping_sub(((c >> 4) as u16).wrapping_sub(6));
            push(&mut out, last)?;
            let low = c & 0x0F;
            if low != 0x0F {
                if low != 0x0D {
                    last = last.wrapping_sub((low as u16).wrapping_sub(6));
                    push(&mut out, last)?;
                }
                p += 1;
                continue;
            }
            p += 1;
        } else if c != 0xFF {
            for _ in 0..(c - 0xE0) {
                push(&mut out, last)?;
                push(&mut out, last)?;
            }
            p += 1;
            continue;
        } else {
            p += 1;
        }
        // A full or large-difference value follows (after a 0xF nibble or a 0xFF byte).
        let d = byte(p)?;
        if d & 0x80 != 0 {
            last = last.wrapping_sub((d as u16).wrapping_sub(192));
            p += 1;
        } else {
            last = ((d as u16) << 8) | byte(p + 1)? as u16;
            p += 2;
        }
        push(&mut out, last)?;
    }
    if out.len() != pixels {
        return Err(format!(
            "16zT data holds {} pixels, the stream needs {pixels}",
            out.len()
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trips_and_rejects_bad_magic() {
        let h = RecordHeader {
            kind: RECORD_NEW_DATA,
            node_id: 2,
            fields_size: 40,
            payload_size: 7,
            undo_pos: 99,
        };
        let bytes = h.encode();
        assert_eq!(&bytes[0..4], b"NIR\0");
        assert_eq!(RecordHeader::decode(&bytes, 0).unwrap(), h);
        let mut bad = bytes;
        bad[0] = b'X';
        let err = RecordHeader::decode(&bad, 1234).unwrap_err().to_string();
        assert!(err.contains("1234") && err.contains("magic"), "{err}");
    }

    #[test]
    fn codec_ids_read_as_their_characters() {
        assert_eq!(&CODEC_16ZT.to_le_bytes(), b"16zT");
        assert_eq!(CODEC_NONE, 0x454E_4F4E);
    }

    #[test]
    fn z16t_round_trips_runs_small_and_large_steps() {
        let mut depth: Vec<u16> = vec![0; 40];
        depth.extend((0..50).map(|i| 1000 + i));
        depth.extend([1000, 5000, 5003, 60000, 0, 0, 1, 65535, 65535]);
        depth.extend(std::iter::repeat_n(777, 301));
        // Ends in a run of unchanged pairs with one half byte pending (the order OpenNI gets wrong).
        depth.extend([776, 776, 776, 776, 775]);
        for len in [1, 2, 3, depth.len() - 1, depth.len()] {
            let packed = compress_16zt(&depth[..len]).unwrap();
            assert_eq!(
                decompress_16zt(&packed, len).unwrap(),
                depth[..len].to_vec(),
                "len {len}"
            );
        }
        let packed = compress_16zt(&depth).unwrap();
        assert!(
            packed.len() < depth.len(),
            "runs compress: {} bytes",
            packed.len()
        );
        let err = decompress_16zt(&packed, depth.len() + 1).unwrap_err();
        assert!(err.contains("pixels"), "{err}");
        let err = decompress_16zt(&packed[..packed.len() / 2], depth.len()).unwrap_err();
        assert!(err.contains("pixels") || err.contains("early"), "{err}");
        let all: Vec<u16> = (0..=u16::MAX).collect();
        assert!(
            compress_16zt(&all).is_none(),
            "65536 distinct values cannot be indexed"
        );
    }
}
