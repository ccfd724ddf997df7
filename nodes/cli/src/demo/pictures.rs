//! Per-frame pictures of the demo: the camera frame beside the raw depth Dc, the filtered Gr depth
//! and Gr's static/dynamic mask, so a person sees what each stage did to each frame.
use arlight_core::gbuffer::PixelSource;
use arlight_core::{ColorImage, DepthImage, Image};
use std::path::Path;

/// Depth as a colour ramp (near = warm, far = cool) over [near, far] metres; no depth is black.
pub fn depth_picture(depth: &DepthImage, near: f32, far: f32) -> ColorImage {
    depth.map(|&z| {
        if !z.is_finite() {
            return [0, 0, 0];
        }
        let t = ((z - near) / (far - near)).clamp(0.0, 1.0);
        // A three-segment ramp red → yellow → cyan → blue: monotone in hue, readable in print.
        let (r, g, b) = if t < 1.0 / 3.0 {
            (1.0, 3.0 * t, 0.0)
        } else if t < 2.0 / 3.0 {
            (2.0 - 3.0 * t, 1.0, 3.0 * t - 1.0)
        } else {
            (0.0, 3.0 - 3.0 * t, 1.0)
        };
        [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
    })
}

/// The mask of Gr: static (from the volume) blue, dynamic (from the sensor) orange, none black.
pub fn mask_picture(mask: &Image<PixelSource>) -> ColorImage {
    mask.map(|s| match s {
        PixelSource::Invalid => [0, 0, 0],
        PixelSource::Static => [60, 110, 220],
        PixelSource::Dynamic => [240, 150, 40],
    })
}

/// Tiles equally sized pictures into a grid `columns` wide.
pub fn tile(pictures: &[&ColorImage], columns: usize) -> ColorImage {
    let (w, h) = (pictures[0].width(), pictures[0].height());
    let rows = pictures.len().div_ceil(columns) as u32;
    let mut out = Image::filled(w * columns as u32, h * rows, [255u8; 3]);
    for (i, p) in pictures.iter().enumerate() {
        let (ox, oy) = ((i % columns) as u32 * w, (i / columns) as u32 * h);
        for v in 0..h.min(p.height()) {
            for u in 0..w.min(p.width()) {
                out.set(ox + u, oy + v, *p.get(u, v));
            }
        }
    }
    out
}

/// Writes an rgb8 PNG.
pub fn save_png(img: &ColorImage, path: &Path) -> anyhow::Result<()> {
    let bytes: Vec<u8> = img.as_slice().iter().flatten().copied().collect();
    image::save_buffer(path, &bytes, img.width(), img.height(), image::ColorType::Rgb8)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_ends_and_missing_depth() {
        let d = Image::from_vec(3, 1, vec![0.5, f32::NAN, 4.0]).unwrap();
        let p = depth_picture(&d, 0.5, 4.0);
        assert_eq!(*p.get(0, 0), [255, 0, 0]);
        assert_eq!(*p.get(1, 0), [0, 0, 0]);
        assert_eq!(*p.get(2, 0), [0, 0, 255]);
    }

    #[test]
    fn tiles_place_each_picture() {
        let a = Image::filled(2, 1, [1u8; 3]);
        let b = Image::filled(2, 1, [2u8; 3]);
        let t = tile(&[&a, &b, &a], 2);
        assert_eq!((t.width(), t.height()), (4, 2));
        assert_eq!(*t.get(3, 0), [2; 3]);
        assert_eq!(*t.get(1, 1), [1; 3]);
        assert_eq!(*t.get(3, 1), [255; 3], "empty cell stays white");
    }
}
