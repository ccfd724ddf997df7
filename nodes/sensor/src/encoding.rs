//! The sensor topics' pixel encodings, as plain bytes, so the ROS node only copies fields into
//! `sensor_msgs/Image` and `sensor_msgs/CameraInfo`:
//!
//! - color: `rgb8`, 3 bytes per pixel, row-major, no padding.
//! - depth: `16UC1` in millimetres with 0 = no measurement (the OpenNI/`openni2_camera`
//!   convention), and `32FC1` in metres with NaN = no measurement, both per REP 118. 16UC1 rounds
//!   to the nearest millimetre and cannot hold depths beyond 65.535 m, which become 0; 32FC1 carries
//!   our in-memory depth unchanged except that anything not a positive finite depth becomes NaN.
//! - byte order: little-endian, written explicitly, with `is_bigendian = false`, so the bytes are
//!   the same whatever host publishes them. The decoder accepts either order.
use arlight_core::{ColorImage, DepthImage, Intrinsics};

pub const RGB8: &str = "rgb8";
pub const DEPTH_16UC1: &str = "16UC1";
pub const DEPTH_32FC1: &str = "32FC1";
/// 16UC1 units per metre.
pub const MM_PER_M: f32 = 1000.0;

/// The payload of a `sensor_msgs/Image` (everything but the header).
#[derive(Debug, Clone, PartialEq)]
pub struct ImagePayload {
    pub width: u32,
    pub height: u32,
    pub encoding: &'static str,
    pub is_bigendian: bool,
    /// Bytes per row.
    pub step: u32,
    pub data: Vec<u8>,
}

/// Why an image payload does not decode to depth.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EncodingError {
    #[error(
        "depth encoding `{0}` is not supported: publish 16UC1 (millimetres) or 32FC1 (metres)"
    )]
    Unsupported(String),
    #[error(
        "{encoding} image {width}x{height} with step {step} needs {needed} bytes but holds {got}"
    )]
    Size {
        encoding: String,
        width: u32,
        height: u32,
        step: u32,
        needed: usize,
        got: usize,
    },
}

/// `rgb8` bytes of a color image.
pub fn color_rgb8(img: &ColorImage) -> ImagePayload {
    ImagePayload {
        width: img.width(),
        height: img.height(),
        encoding: RGB8,
        is_bigendian: false,
        step: 3 * img.width(),
        data: img.as_slice().iter().flatten().copied().collect(),
    }
}

/// `16UC1` millimetres; NaN, non-positive and > 65.535 m depths become 0 ("no measurement").
pub fn depth_16uc1_mm(depth: &DepthImage) -> ImagePayload {
    ImagePayload {
        width: depth.width(),
        height: depth.height(),
        encoding: DEPTH_16UC1,
        is_bigendian: false,
        step: 2 * depth.width(),
        data: depth
            .to_u16(MM_PER_M)
            .into_iter()
            .flat_map(u16::to_le_bytes)
            .collect(),
    }
}

/// `32FC1` metres; anything not a positive finite depth becomes NaN.
pub fn depth_32fc1_m(depth: &DepthImage) -> ImagePayload {
    ImagePayload {
        width: depth.width(),
        height: depth.height(),
        encoding: DEPTH_32FC1,
        is_bigendian: false,
        step: 4 * depth.width(),
        data: depth
            .as_slice()
            .iter()
            .map(|&z| {
                if z.is_finite() && z > 0.0 {
                    z
                } else {
                    f32::NAN
                }
            })
            .flat_map(f32::to_le_bytes)
            .collect(),
    }
}

/// Decodes a 16UC1 or 32FC1 payload back to metres with NaN for "no measurement" (the inverse
/// of [`depth_16uc1_mm`] to the millimetre and of [`depth_32fc1_m`] exactly); rows may be padded.
pub fn depth_from_payload(p: &ImagePayload) -> Result<DepthImage, EncodingError> {
    let bytes = match p.encoding {
        DEPTH_16UC1 => 2,
        DEPTH_32FC1 => 4,
        other => return Err(EncodingError::Unsupported(other.into())),
    };
    let row = bytes * p.width as usize;
    let needed = p.step as usize * p.height.saturating_sub(1) as usize + row;
    if (p.step as usize) < row || (p.height > 0 && p.data.len() < needed) {
        return Err(EncodingError::Size {
            encoding: p.encoding.into(),
            width: p.width,
            height: p.height,
            step: p.step,
            needed,
            got: p.data.len(),
        });
    }
    let mut out = Vec::with_capacity(p.width as usize * p.height as usize);
    for r in 0..p.height as usize {
        let line = &p.data[r * p.step as usize..][..row];
        for px in line.chunks_exact(bytes) {
            out.push(match (bytes, p.is_bigendian) {
                (2, big) => {
                    let b = [px[0], px[1]];
                    let mm = if big {
                        u16::from_be_bytes(b)
                    } else {
                        u16::from_le_bytes(b)
                    };
                    if mm == 0 {
                        f32::NAN
                    } else {
                        mm as f32 / MM_PER_M
                    }
                }
                (_, big) => {
                    let b = [px[0], px[1], px[2], px[3]];
                    if big {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    }
                }
            });
        }
    }
    DepthImage::from_vec(p.width, p.height, out).map_err(|_| EncodingError::Size {
        encoding: p.encoding.into(),
        width: p.width,
        height: p.height,
        step: p.step,
        needed,
        got: p.data.len(),
    })
}

/// The payload of a `sensor_msgs/CameraInfo` (everything but the header, binning and ROI).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfoPayload {
    pub width: u32,
    pub height: u32,
    pub distortion_model: &'static str,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    /// Identity: a monocular camera has no rectification rotation.
    pub r: [f64; 9],
    /// K with a zero fourth column (no stereo baseline).
    pub p: [f64; 12],
}

/// CameraInfo of a pinhole camera with plumb_bob distortion (k1, k2, t1, t2, k3). Color and
/// depth publish the same one, since depth is registered to color.
pub fn camera_info(k: &Intrinsics, distortion: [f64; 5]) -> CameraInfoPayload {
    let m = k.k_matrix();
    CameraInfoPayload {
        width: k.width,
        height: k.height,
        distortion_model: "plumb_bob",
        d: distortion.to_vec(),
        k: m,
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            m[0], m[1], m[2], 0.0, m[3], m[4], m[5], 0.0, m[6], m[7], m[8], 0.0,
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth() -> DepthImage {
        // NaN, 0, negative, 1 mm, 1.2345 m (rounds to 1235 mm), max, too far, +inf.
        DepthImage::from_vec(
            4,
            2,
            vec![
                f32::NAN,
                0.0,
                -1.0,
                0.001,
                1.2345,
                65.535,
                70.0,
                f32::INFINITY,
            ],
        )
        .unwrap()
    }

    fn u16s(p: &ImagePayload) -> Vec<u16> {
        p.data
            .chunks_exact(2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
            .collect()
    }

    #[test]
    fn millimetres_round_and_invalid_is_zero() {
        let p = depth_16uc1_mm(&depth());
        assert_eq!((p.encoding, p.step, p.is_bigendian), ("16UC1", 8, false));
        assert_eq!(u16s(&p), vec![0, 0, 0, 1, 1235, 65535, 0, 0]);
    }

    #[test]
    fn metres_keep_values_and_invalid_is_nan() {
        let p = depth_32fc1_m(&depth());
        assert_eq!((p.encoding, p.step), ("32FC1", 16));
        let back = depth_from_payload(&p).unwrap();
        let got = back.as_slice();
        assert!(got[0].is_nan() && got[1].is_nan() && got[2].is_nan() && got[7].is_nan());
        assert_eq!(&got[3..7], &[0.001, 1.2345, 65.535, 70.0]);
    }

    #[test]
    fn sixteen_bit_decodes_to_metres_with_nan() {
        let back = depth_from_payload(&depth_16uc1_mm(&depth())).unwrap();
        assert!(back.get(0, 0).is_nan() && back.get(2, 1).is_nan());
        assert_eq!(*back.get(0, 1), 1.235);
        // Padded rows and big-endian data from another publisher.
        let p = ImagePayload {
            width: 1,
            height: 2,
            encoding: DEPTH_16UC1,
            is_bigendian: true,
            step: 4,
            data: vec![0x03, 0xE8, 0xFF, 0xFF, 0x00, 0x00],
        };
        let d = depth_from_payload(&p).unwrap();
        assert_eq!(*d.get(0, 0), 1.0);
        assert!(d.get(0, 1).is_nan());
    }

    #[test]
    fn bad_payloads_are_refused() {
        let mut p = depth_16uc1_mm(&depth());
        p.data.pop();
        assert!(matches!(
            depth_from_payload(&p),
            Err(EncodingError::Size {
                needed: 16,
                got: 15,
                ..
            })
        ));
        p.encoding = RGB8;
        assert!(depth_from_payload(&p)
            .unwrap_err()
            .to_string()
            .contains("16UC1"));
    }

    #[test]
    fn color_is_packed_rgb() {
        let c = ColorImage::from_fn(2, 1, |u, _| [u as u8, 10, 20]);
        let p = color_rgb8(&c);
        assert_eq!((p.encoding, p.step), ("rgb8", 6));
        assert_eq!(p.data, vec![0, 10, 20, 1, 10, 20]);
    }

    #[test]
    fn camera_info_holds_k_and_p() {
        let k = Intrinsics::kinect_vga();
        let info = camera_info(&k, [0.1, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(
            info.k,
            [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0]
        );
        assert_eq!(info.p[2], 319.5);
        assert_eq!(info.p[3], 0.0);
        assert_eq!(info.p[10], 1.0);
        assert_eq!(info.d, vec![0.1, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(info.distortion_model, "plumb_bob");
    }
}
