//! Image files to frames: color to rgb8 whatever 8-bit layout it was saved in, depth strictly as
//! 16-bit single channel — an 8-bit or color "depth" PNG has lost the measurement, so converting
//! it would publish wrong geometry with a straight face.
use crate::error::SourceError;
use arlight_core::{ColorImage, DepthImage, Image};
use image::{ColorType, DynamicImage};
use std::path::Path;

const MISSING_FIX: &str =
    "the list file names an image that cannot be read: check the folder is complete";

fn describe(c: ColorType) -> String {
    let bits = 8 * c.bytes_per_pixel() as u32 / c.channel_count() as u32;
    let layout = match (c.has_color(), c.has_alpha()) {
        (false, false) => "gray",
        (false, true) => "gray+alpha",
        (true, false) => "RGB",
        (true, true) => "RGBA",
    };
    format!("{bits}-bit {layout}")
}

fn decode(path: &Path) -> Result<DynamicImage, SourceError> {
    let bytes = std::fs::read(path).map_err(|source| SourceError::Io {
        path: path.to_owned(),
        source,
        fix: MISSING_FIX,
    })?;
    image::load_from_memory(&bytes).map_err(|e| SourceError::Decode {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

/// Reads an 8-bit gray, gray+alpha, RGB or RGBA image as rgb8 (alpha dropped, gray replicated).
pub fn read_color(path: &Path) -> Result<ColorImage, SourceError> {
    let img = decode(path)?;
    let found = img.color();
    let rgb = match img {
        DynamicImage::ImageRgb8(rgb) => rgb,
        DynamicImage::ImageLuma8(_)
        | DynamicImage::ImageLumaA8(_)
        | DynamicImage::ImageRgba8(_) => img.to_rgb8(),
        _ => {
            return Err(SourceError::ColorFormat {
                path: path.to_owned(),
                found: describe(found),
            })
        }
    };
    let (w, h) = rgb.dimensions();
    let pixels = rgb
        .into_raw()
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Image::from_vec(w, h, pixels).map_err(|e| SourceError::Decode {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

/// Reads a 16-bit single-channel depth image with `scale` units per metre (0 = no measurement).
pub fn read_depth(path: &Path, scale: f32) -> Result<DepthImage, SourceError> {
    let img = decode(path)?;
    let DynamicImage::ImageLuma16(gray) = img else {
        return Err(SourceError::DepthFormat {
            path: path.to_owned(),
            found: describe(img.color()),
        });
    };
    let (w, h) = gray.dimensions();
    DepthImage::from_u16(w, h, gray.as_raw(), scale).map_err(|e| SourceError::Decode {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, ImageBuffer, Luma, Rgb, RgbaImage};

    #[test]
    fn gray_and_rgba_color_become_rgb8() {
        let dir = tempfile::tempdir().unwrap();
        let gray = dir.path().join("g.png");
        GrayImage::from_fn(3, 2, |u, v| Luma([(10 * u + v) as u8]))
            .save(&gray)
            .unwrap();
        let c = read_color(&gray).unwrap();
        assert_eq!(*c.get(2, 1), [21, 21, 21]);
        let rgba = dir.path().join("a.png");
        RgbaImage::from_pixel(2, 2, image::Rgba([1, 2, 3, 4]))
            .save(&rgba)
            .unwrap();
        assert_eq!(*read_color(&rgba).unwrap().get(1, 1), [1, 2, 3]);
    }

    #[test]
    fn sixteen_bit_color_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c16.png");
        ImageBuffer::<Rgb<u16>, _>::from_pixel(2, 2, Rgb([1000u16, 2, 3]))
            .save(&p)
            .unwrap();
        let msg = read_color(&p).unwrap_err().to_string();
        assert!(msg.contains("c16.png is 16-bit RGB"), "{msg}");
        assert!(msg.contains("must be 8-bit"), "{msg}");
    }

    #[test]
    fn depth_is_png_value_over_scale_and_zero_is_nan() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d.png");
        ImageBuffer::<Luma<u16>, _>::from_fn(2, 1, |u, _| Luma([u as u16 * 7500]))
            .save(&p)
            .unwrap();
        let d = read_depth(&p, 5000.0).unwrap();
        assert!(d.get(0, 0).is_nan());
        assert_eq!(*d.get(1, 0), 1.5);
    }
}
