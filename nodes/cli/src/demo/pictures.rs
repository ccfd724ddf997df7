//! Per-frame pictures of the demo: the camera frame beside the raw depth Dc, the filtered Gr depth
//! and Gr's static/dynamic mask, so a person sees what each stage did to each frame.
use arlight_core::gbuffer::PixelSource;
use arlight_core::{sh, ColorImage, DepthImage, Image, LightEstimate};
use glam::Vec3;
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

/// The pixel of a world direction in an equirectangular picture (the inverse of
/// [`sh::equirect_direction`]).
fn equirect_pixel(d: Vec3, width: u32, height: u32) -> (i64, i64) {
    let d = d.normalize_or_zero();
    let u = (d.y.atan2(d.x) / std::f32::consts::PI + 1.0) / 2.0 * width as f32;
    let v = d.z.clamp(-1.0, 1.0).acos() / std::f32::consts::PI * height as f32;
    (u as i64, v as i64)
}

/// A square marker of `color` centred on pixel `c`.
fn mark(img: &mut ColorImage, c: (i64, i64), color: [u8; 3]) {
    for dv in -4i64..=4 {
        for du in -4i64..=4 {
            if du.abs().max(dv.abs()) >= 3 {
                let (u, v) = (c.0 + du, c.1 + dv);
                if u >= 0 && v >= 0 && u < img.width() as i64 && v < img.height() as i64 {
                    img.set(u as u32, v as u32, color);
                }
            }
        }
    }
}

/// The estimated environment light l(z) as an equirectangular picture of the world sphere (z up
/// at the top), scaled so its brightest direction is white, with the estimated dominant direction
/// marked red and the true one green; `width × height` with the picture in the upper 2:1 part.
pub fn environment_panel(
    estimate: &LightEstimate,
    truth: Option<&LightEstimate>,
    width: u32,
    height: u32,
) -> ColorImage {
    let (ew, eh) = (width, (width / 2).min(height));
    let sky = sh::equirect_picture(&estimate.sh_world, ew, eh);
    let mut img = Image::filled(width, height, [40u8; 3]);
    for v in 0..eh {
        for u in 0..ew {
            img.set(u, v, *sky.get(u, v));
        }
    }
    mark(
        &mut img,
        equirect_pixel(estimate.dominant_direction_world, ew, eh),
        [230, 30, 30],
    );
    if let Some(t) = truth {
        mark(
            &mut img,
            equirect_pixel(t.dominant_direction_world, ew, eh),
            [30, 200, 30],
        );
    }
    img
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
    image::save_buffer(
        path,
        &bytes,
        img.width(),
        img.height(),
        image::ColorType::Rgb8,
    )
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
    fn equirect_pixel_inverts_the_direction_of_a_pixel() {
        for (u, v) in [(3, 2), (40, 10), (63, 31)] {
            let d = sh::equirect_direction(u, v, 64, 32);
            assert_eq!(equirect_pixel(d, 64, 32), (u as i64, v as i64));
        }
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
