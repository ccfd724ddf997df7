//! sensor_msgs/CompressedImage ↔ colour pictures. Out: an rgb8 picture as image_transport's
//! `compressed` publisher plugin sends it ([`compressed_from_color`]). In, as image_transport's
//! subscriber plugins decode what robots record: `compressed` (JPEG or PNG; format `"<encoding>; jpeg compressed
//! <encoding>"`, or just `"jpeg"` / `"png"` from older publishers) and `compressedDepth`
//! (format `"<encoding>; compressedDepth png|rvl"`): a 12-byte header (the quantisation
//! format, then A and B as f32), and a 16-bit PNG or an RVL stream (cols, rows as u32, then
//! Wilson's run-length/variable-length code of the pixels). `16UC1` carries millimetres as they
//! were; `32FC1` carries quantised inverse depth q, depth = A / (q − B) and q = 0 for no
//! measurement. The result goes through the same checks as a raw image ([`super::image`]).
use super::ConvertError;
use arlight_core::ColorImage;
use r2r::sensor_msgs::msg::{CompressedImage, Image as ImageMsg};

const TYPE: &str = "sensor_msgs/CompressedImage";

/// compressedDepth's header: the quantisation format (i32) and its two parameters (f32).
const DEPTH_HEADER: usize = 12;

/// The largest side an RVL image may claim.
const MAX_SIDE: u32 = 16384;

/// JPEG quality of published pictures: compressed_image_transport's `jpeg_quality` default.
pub const JPEG_QUALITY: u8 = 95;

/// `image` as image_transport's `compressed` plugin publishes an rgb8 frame: a JPEG at
/// [`JPEG_QUALITY`] with format `"rgb8; jpeg compressed bgr8"` (the plugin's name for a colour
/// JPEG; the bytes are a standard JPEG any decoder reads), in `frame_id`, stamp left 0. A
/// picture JPEG cannot hold (a side of 0 or over 65535 pixels) is an error naming its size.
pub fn compressed_from_color(
    image: &ColorImage,
    frame_id: &str,
) -> Result<CompressedImage, ConvertError> {
    let (w, h) = (image.width(), image.height());
    let raw: Vec<u8> = image.as_slice().iter().flatten().copied().collect();
    let mut data = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut data, JPEG_QUALITY)
        .encode(&raw, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| ConvertError::Value {
            topic_type: TYPE,
            field: "width x height",
            value: format!("{w}x{h} ({e})"),
            fix: "a JPEG holds 1 to 65535 pixels a side: subscribe to the raw image instead",
        })?;
    Ok(CompressedImage {
        header: r2r::std_msgs::msg::Header {
            frame_id: frame_id.to_owned(),
            ..Default::default()
        },
        format: "rgb8; jpeg compressed bgr8".into(),
        data,
    })
}

/// The raw image a compressed message stands for.
pub fn image_from_compressed(m: &CompressedImage) -> Result<ImageMsg, ConvertError> {
    let (encoding, transport) = match m.format.split_once(';') {
        Some((e, t)) => (e.trim(), t.trim()),
        None => ("", m.format.trim()),
    };
    let fail = |reason: String| ConvertError::Decode {
        topic_type: TYPE,
        format: m.format.clone(),
        reason,
    };
    let (width, height, encoding, data) = if transport.starts_with("compressedDepth") {
        depth(encoding, transport, &m.data).map_err(fail)?
    } else {
        picture(encoding, &m.data).map_err(fail)?
    };
    let step = data.len() as u32 / height.max(1);
    Ok(ImageMsg {
        header: m.header.clone(),
        height,
        width,
        encoding,
        is_bigendian: 0,
        step,
        data,
    })
}

type Decoded = (u32, u32, String, Vec<u8>);

/// `compressed`: a JPEG or PNG picture, 8-bit colour or grey, or 16-bit grey.
fn picture(encoding: &str, data: &[u8]) -> Result<Decoded, String> {
    let img = image::load_from_memory(data).map_err(|e| format!("not a JPEG or PNG: {e}"))?;
    let (w, h) = (img.width(), img.height());
    Ok(match img {
        image::DynamicImage::ImageLuma8(g) => (w, h, "mono8".into(), g.into_raw()),
        image::DynamicImage::ImageLuma16(g) => {
            let name = if encoding == "16UC1" {
                "16UC1"
            } else {
                "mono16"
            };
            (w, h, name.into(), le_bytes(&g.into_raw()))
        }
        other => (w, h, "rgb8".into(), other.to_rgb8().into_raw()),
    })
}

/// `compressedDepth`: millimetres (`16UC1`) or quantised inverse depth (`32FC1`).
fn depth(encoding: &str, transport: &str, data: &[u8]) -> Result<Decoded, String> {
    if data.len() <= DEPTH_HEADER {
        return Err(format!(
            "{} bytes, no room for the {DEPTH_HEADER}-byte header and an image",
            data.len()
        ));
    }
    let f32_at = |i: usize| f32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]);
    let (a, b) = (f32_at(4), f32_at(8));
    let body = &data[DEPTH_HEADER..];
    let (w, h, q) = match transport {
        "compressedDepth" | "compressedDepth png" => png16(body)?,
        "compressedDepth rvl" => rvl(body)?,
        other => return Err(format!("`{other}`: expected compressedDepth png or rvl")),
    };
    match encoding {
        "16UC1" | "mono16" => Ok((w, h, "16UC1".into(), le_bytes(&q))),
        "32FC1" => {
            let metres: Vec<u8> = q
                .iter()
                .map(|&q| if q == 0 { f32::NAN } else { a / (q as f32 - b) })
                .flat_map(f32::to_le_bytes)
                .collect();
            Ok((w, h, "32FC1".into(), metres))
        }
        other => Err(format!(
            "depth encoding `{other}`: compressedDepth carries 16UC1 or 32FC1"
        )),
    }
}

/// A 16-bit grey PNG.
fn png16(data: &[u8]) -> Result<(u32, u32, Vec<u16>), String> {
    let img = image::load_from_memory_with_format(data, image::ImageFormat::Png)
        .map_err(|e| format!("not a PNG: {e}"))?;
    match img {
        image::DynamicImage::ImageLuma16(g) => Ok((g.width(), g.height(), g.into_raw())),
        other => Err(format!("a {:?} PNG, expected 16-bit grey", other.color())),
    }
}

/// An RVL stream: cols and rows (u32), then 32-bit words of 4-bit nibbles, most significant
/// first; each value is 3 bits a nibble with the high bit saying more follow. Runs alternate:
/// a count of zeros, a count of non-zeros, then each non-zero as the zigzag code of its change
/// from the previous non-zero pixel.
fn rvl(data: &[u8]) -> Result<(u32, u32, Vec<u16>), String> {
    if data.len() < 8 {
        return Err("RVL: no room for its size".into());
    }
    let u32_at = |i: usize| u32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]);
    let (w, h) = (u32_at(0), u32_at(4));
    let pixels = w as u64 * h as u64;
    // A run of zeros costs a few nibbles however long, so the data's length bounds nothing;
    // a size no depth camera has says the field is corrupt (and would exhaust memory).
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(format!(
            "RVL: a {w}x{h} image: the size field is damaged (a side is 1 to {MAX_SIDE})"
        ));
    }
    let mut nibbles = Nibbles {
        words: data[8..].chunks_exact(4),
        word: 0,
        left: 0,
    };
    let mut out = Vec::with_capacity(pixels as usize);
    let mut previous: u16 = 0;
    let short = || "RVL: the stream ends before the image does".to_owned();
    while (out.len() as u64) < pixels {
        let zeros = nibbles.value().ok_or_else(short)?;
        let nonzeros = nibbles.value().ok_or_else(short)?;
        if out.len() as u64 + zeros as u64 + nonzeros as u64 > pixels {
            return Err(format!("RVL: runs overrun the {w}x{h} image"));
        }
        out.resize(out.len() + zeros as usize, 0);
        for _ in 0..nonzeros {
            let zigzag = nibbles.value().ok_or_else(short)?;
            let delta = (zigzag >> 1) as i32 ^ -((zigzag & 1) as i32);
            previous = (previous as i32).wrapping_add(delta) as u16;
            out.push(previous);
        }
    }
    Ok((w, h, out))
}

/// RVL's nibble reader.
struct Nibbles<'a> {
    words: std::slice::ChunksExact<'a, u8>,
    word: u32,
    left: u32,
}

impl Nibbles<'_> {
    /// The next variable-length value; `None` at the end of the data.
    fn value(&mut self) -> Option<u32> {
        let (mut value, mut shift) = (0u32, 0u32);
        loop {
            if self.left == 0 {
                let w = self.words.next()?;
                self.word = u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
                self.left = 8;
            }
            let nibble = self.word >> 28;
            self.word <<= 4;
            self.left -= 1;
            value |= (nibble & 0x7).checked_shl(shift)?;
            shift += 3;
            if nibble & 0x8 == 0 || shift > 30 {
                return Some(value);
            }
        }
    }
}

fn le_bytes(v: &[u16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(format: &str, data: Vec<u8>) -> CompressedImage {
        CompressedImage {
            format: format.into(),
            data,
            ..Default::default()
        }
    }

    /// compressedDepth's header for 32FC1 with A, B.
    fn header(a: f32, b: f32) -> Vec<u8> {
        let mut h = 0i32.to_le_bytes().to_vec();
        h.extend(a.to_le_bytes());
        h.extend(b.to_le_bytes());
        h
    }

    #[test]
    fn a_frame_jpeg_cannot_hold_is_an_error_naming_its_size() {
        let empty = ColorImage::filled(0, 480, [0; 3]);
        let err = compressed_from_color(&empty, "camera").unwrap_err();
        assert!(err.to_string().contains("0x480"), "{err}");
        let frame = ColorImage::filled(4, 2, [200, 10, 10]);
        let jpeg = compressed_from_color(&frame, "camera").unwrap();
        let back = image_from_compressed(&jpeg).unwrap();
        assert_eq!((back.width, back.height), (4, 2));
    }

    #[test]
    fn rvl_decodes_a_stream_worked_out_by_hand() {
        // Pixels 0 0 5 5 0: runs (2 zeros, 2 non-zeros: +5 → zigzag 10 → nibbles A 1, +0 → 0),
        // (1 zero, 0 non-zeros): nibbles 2 2 A 1 0 1 0, padded into one word 0x22A10100.
        let mut data = 5u32.to_le_bytes().to_vec();
        data.extend(1u32.to_le_bytes());
        data.extend(0x22A1_0100u32.to_le_bytes());
        let mut raw = vec![0u8; DEPTH_HEADER];
        raw.extend(&data);
        let img = image_from_compressed(&message("16UC1; compressedDepth rvl", raw)).unwrap();
        assert_eq!(
            (img.width, img.height, img.encoding.as_str()),
            (5, 1, "16UC1")
        );
        let mm: Vec<u16> = img
            .data
            .chunks(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        assert_eq!(mm, [0, 0, 5, 5, 0]);
        assert_eq!(img.step, 10);
    }

    #[test]
    fn inverse_depth_png_gives_metres_and_nan_where_unmeasured() {
        // A = z0 (z0 + 1), B = 1 − A / max with image_transport's defaults z0 = 100, max 10 m.
        let a = 100.0f32 * 101.0;
        let b = 1.0 - a / 10.0;
        let q = |z: f32| (a / z + b) as u16;
        let png = {
            let img =
                image::ImageBuffer::<image::Luma<u16>, _>::from_raw(3, 1, vec![q(1.0), 0, q(2.5)])
                    .unwrap();
            let mut out = std::io::Cursor::new(Vec::new());
            img.write_to(&mut out, image::ImageFormat::Png).unwrap();
            out.into_inner()
        };
        let mut data = header(a, b);
        data.extend(png);
        let img = image_from_compressed(&message("32FC1; compressedDepth png", data)).unwrap();
        let m: Vec<f32> = img
            .data
            .chunks(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        assert!(
            (m[0] - 1.0).abs() < 1e-3 && (m[2] - 2.5).abs() < 5e-3,
            "{m:?}"
        );
        assert!(m[1].is_nan());
    }

    #[test]
    fn damaged_messages_are_named_errors() {
        let err = |format: &str, data: Vec<u8>| {
            image_from_compressed(&message(format, data))
                .unwrap_err()
                .to_string()
        };
        assert!(err("jpeg", vec![1, 2, 3]).contains("not a JPEG or PNG"));
        assert!(err("16UC1; compressedDepth png", vec![0; 8]).contains("12-byte header"));
        let mut rvl = vec![0; DEPTH_HEADER];
        rvl.extend(640u32.to_le_bytes());
        rvl.extend(480u32.to_le_bytes());
        // One run of 7 zeros, then nothing: the image ends early.
        rvl.extend(0x7000_0000u32.to_le_bytes());
        assert!(err("16UC1; compressedDepth rvl", rvl.clone()).contains("ends before"));
        rvl[DEPTH_HEADER..DEPTH_HEADER + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(err("16UC1; compressedDepth rvl", rvl).contains("size field is damaged"));
        let mut data = vec![0; DEPTH_HEADER];
        data.extend([0; 16]);
        assert!(
            err("8UC3; compressedDepth zstd", data).contains("expected compressedDepth png or rvl")
        );
    }
}
