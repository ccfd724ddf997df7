//! sensor_msgs/Image ↔ core images, following REP 118 for depth: `16UC1` is millimetres with 0 =
//! no measurement, `32FC1` is metres with NaN = no measurement. In memory depth is always f32
//! metres with NaN. Color goes out as `rgb8`; several common encodings are accepted coming in.
use super::{check_len, header, ConvertError};
use arlight_core::Stamp;
use arlight_core::{ColorImage, DepthImage, Image};
use r2r::sensor_msgs::msg::Image as ImageMsg;

const TYPE: &str = "sensor_msgs/Image";

/// An `rgb8` image message (the color topic, the AR composite, the environment picture).
pub fn color_msg(img: &ColorImage, stamp: Stamp, frame_id: &str) -> ImageMsg {
    ImageMsg {
        header: header(stamp, frame_id),
        height: img.height(),
        width: img.width(),
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: img.width() * 3,
        data: img.as_slice().iter().flatten().copied().collect(),
    }
}

/// A `mono8` image message (the compositor's virtual-object mask).
pub fn mono_msg(img: &Image<u8>, stamp: Stamp, frame_id: &str) -> ImageMsg {
    ImageMsg {
        header: header(stamp, frame_id),
        height: img.height(),
        width: img.width(),
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: img.width(),
        data: img.as_slice().to_vec(),
    }
}

/// Depth as `16UC1` millimetres (the `camera/depth/image_raw` topic).
pub fn depth_mm_msg(depth: &DepthImage, stamp: Stamp, frame_id: &str) -> ImageMsg {
    ImageMsg {
        header: header(stamp, frame_id),
        height: depth.height(),
        width: depth.width(),
        encoding: "16UC1".into(),
        is_bigendian: 0,
        step: depth.width() * 2,
        data: depth
            .to_u16(1000.0)
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect(),
    }
}

/// Depth as `32FC1` metres (the `camera/depth/image` topic).
pub fn depth_m_msg(depth: &DepthImage, stamp: Stamp, frame_id: &str) -> ImageMsg {
    ImageMsg {
        header: header(stamp, frame_id),
        height: depth.height(),
        width: depth.width(),
        encoding: "32FC1".into(),
        is_bigendian: 0,
        step: depth.width() * 4,
        data: depth
            .as_slice()
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect(),
    }
}

/// The rows of an image message as `bytes_per_pixel`-wide pixels, honouring `step` padding.
fn rows(m: &ImageMsg, bytes_per_pixel: usize) -> Result<impl Iterator<Item = &[u8]>, ConvertError> {
    let row = m.width as usize * bytes_per_pixel;
    if (m.step as usize) < row {
        return Err(ConvertError::Value {
            topic_type: TYPE,
            field: "step",
            value: m.step.to_string(),
            fix: "step must be at least width × bytes per pixel",
        });
    }
    let needed = m.step as usize * m.height.saturating_sub(1) as usize + row;
    if m.height > 0 && m.data.len() < needed {
        return Err(ConvertError::Size {
            topic_type: TYPE,
            field: "data",
            width: m.width,
            height: m.height,
            expected: needed,
            got: m.data.len(),
        });
    }
    let step = (m.step as usize).max(1);
    Ok(m.data
        .chunks(step)
        .take(m.height as usize)
        .map(move |r| &r[..row]))
}

/// Reorders one pixel's bytes into rgb.
type PixelOrder = fn(&[u8]) -> [u8; 3];

/// Color from `rgb8`, `bgr8`, `rgba8`, `bgra8` or `mono8`.
pub fn color_from_msg(m: &ImageMsg) -> Result<ColorImage, ConvertError> {
    let (bpp, order): (usize, PixelOrder) = match m.encoding.as_str() {
        "rgb8" => (3, |p| [p[0], p[1], p[2]]),
        "bgr8" => (3, |p| [p[2], p[1], p[0]]),
        "rgba8" => (4, |p| [p[0], p[1], p[2]]),
        "bgra8" => (4, |p| [p[2], p[1], p[0]]),
        "mono8" => (1, |p| [p[0]; 3]),
        other => {
            return Err(ConvertError::Encoding {
                topic_type: TYPE,
                got: other.into(),
                supported: "rgb8, bgr8, rgba8, bgra8, mono8",
            })
        }
    };
    let data: Vec<[u8; 3]> = rows(m, bpp)?
        .flat_map(|r| r.chunks_exact(bpp).map(order))
        .collect();
    check_len(TYPE, "data", m.width, m.height, 1, data.len())?;
    Ok(Image::from_vec(m.width, m.height, data).expect("length checked above"))
}

/// Depth in metres (NaN = none) from `16UC1` millimetres or `32FC1` metres (REP 118).
/// Non-finite or non-positive float depths become NaN: a node must never pass garbage on.
pub fn depth_from_msg(m: &ImageMsg) -> Result<DepthImage, ConvertError> {
    let big = m.is_bigendian != 0;
    let data: Vec<f32> = match m.encoding.as_str() {
        "16UC1" | "mono16" => rows(m, 2)?
            .flat_map(|r| r.chunks_exact(2))
            .map(|b| {
                let mm = if big {
                    u16::from_be_bytes([b[0], b[1]])
                } else {
                    u16::from_le_bytes([b[0], b[1]])
                };
                if mm == 0 {
                    f32::NAN
                } else {
                    mm as f32 / 1000.0
                }
            })
            .collect(),
        "32FC1" => rows(m, 4)?
            .flat_map(|r| r.chunks_exact(4))
            .map(|b| {
                let a = [b[0], b[1], b[2], b[3]];
                let z = if big {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                };
                if z.is_finite() && z > 0.0 {
                    z
                } else {
                    f32::NAN
                }
            })
            .collect(),
        other => {
            return Err(ConvertError::Encoding {
                topic_type: TYPE,
                got: other.into(),
                supported: "16UC1 (millimetres) or 32FC1 (metres), REP 118",
            })
        }
    };
    check_len(TYPE, "data", m.width, m.height, 1, data.len())?;
    Ok(Image::from_vec(m.width, m.height, data).expect("length checked above"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth() -> DepthImage {
        Image::from_vec(3, 2, vec![1.0, f32::NAN, 2.5, 0.001, 4.0, 65.0]).unwrap()
    }

    #[test]
    fn depth_round_trips_in_both_encodings() {
        let d = depth();
        let mm = depth_from_msg(&depth_mm_msg(&d, Stamp::from_secs_f64(0.0), "c")).unwrap();
        let m = depth_from_msg(&depth_m_msg(&d, Stamp::from_secs_f64(0.0), "c")).unwrap();
        for (i, &z) in d.as_slice().iter().enumerate() {
            if z.is_nan() || z > 65.535 {
                assert!(mm.as_slice()[i].is_nan(), "pixel {i}");
            } else {
                assert!((mm.as_slice()[i] - z).abs() < 5e-4, "pixel {i}");
            }
            assert!(m.as_slice()[i] == z || (z.is_nan() && m.as_slice()[i].is_nan()));
        }
        assert_eq!(
            depth_mm_msg(&d, Stamp::from_secs_f64(0.0), "c").data[2..4],
            [0, 0],
            "NaN is 0 in 16UC1"
        );
    }

    #[test]
    fn color_encodings_and_padding() {
        let img: ColorImage = Image::from_fn(2, 2, |u, v| [u as u8, v as u8, 9]);
        let m = color_msg(&img, Stamp::from_secs_f64(1.0), "c");
        assert_eq!(color_from_msg(&m).unwrap(), img);
        // bgra8 with 4 bytes of row padding.
        let mut bgra = ImageMsg {
            encoding: "bgra8".into(),
            width: 2,
            height: 2,
            step: 12,
            ..m
        };
        bgra.data = vec![
            9, 0, 0, 255, 9, 0, 1, 255, 0, 0, 0, 0, 9, 1, 0, 255, 9, 1, 1, 255, 0, 0, 0, 0,
        ];
        assert_eq!(color_from_msg(&bgra).unwrap(), img);
    }

    #[test]
    fn malformed_images_are_errors_not_panics() {
        let mut m = depth_mm_msg(&depth(), Stamp::from_secs_f64(0.0), "c");
        m.data.truncate(7);
        assert!(matches!(depth_from_msg(&m), Err(ConvertError::Size { .. })));
        let mut m = depth_mm_msg(&depth(), Stamp::from_secs_f64(0.0), "c");
        m.encoding = "8UC1".into();
        let e = depth_from_msg(&m).unwrap_err().to_string();
        assert!(e.contains("8UC1") && e.contains("REP 118"), "{e}");
        let mut m = color_msg(&Image::filled(4, 4, [0; 3]), Stamp::default(), "c");
        m.step = 2;
        assert!(matches!(
            color_from_msg(&m),
            Err(ConvertError::Value { field: "step", .. })
        ));
        let mut m = depth_m_msg(&depth(), Stamp::from_secs_f64(0.0), "c");
        m.data[0..4].copy_from_slice(&(-1.0f32).to_le_bytes());
        assert!(depth_from_msg(&m).unwrap().as_slice()[0].is_nan());
    }
}
