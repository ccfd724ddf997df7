//! Scoring an AR frame against the ground truth of inserting its virtual objects: the scene
//! rendered once as the camera saw it and once with the virtual objects made real. Errors are
//! mean absolute sRGB levels (0–255, mean over the channels) per region:
//!
//! - *object*: where the virtual object is in front (the composite's mask, `margin` pixels in
//!   from its silhouette so aliasing does not count);
//! - *effect*: the other pixels the object changed in the truth by more than
//!   [`EFFECT_THRESHOLD`] levels (its shadow and bounce light), [`MARGIN`] pixels clear of the
//!   silhouette. A path tracer's noise differs between the two renders wherever a path met the
//!   object, so a pixel counts only when the signed change of its 3×3 neighbourhood passes the
//!   threshold too (noise averages out there, a shadow does not);
//! - *outside*: everything else — differential rendering (eq 13) must leave these pixels as the
//!   camera saw them, so here the composite is compared with the camera image, not the truth.
//!
//! Baselines: *no shadow* is the camera image itself over the effect region (the error of
//! drawing no shadow at all), the ratio effect / no shadow says how much of the object's effect
//! the composite reproduces.
use arlight_core::{ColorImage, Image};
use serde::{Deserialize, Serialize};

/// The regions of one frame.
#[derive(Debug, Clone)]
pub struct Regions {
    pub object: Image<bool>,
    pub effect: Image<bool>,
    pub outside: Image<bool>,
}

/// Levels by which the truth must differ from the camera image for a pixel to be in the effect
/// region.
pub const EFFECT_THRESHOLD: f32 = 3.0;
/// Pixels kept clear of the object's silhouette on either side.
pub const MARGIN: i64 = 2;

/// Mean absolute difference of two sRGB pixels over the channels.
#[inline]
pub fn level_error(a: &[u8; 3], b: &[u8; 3]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f32 - *y as f32).abs())
        .sum::<f32>()
        / 3.0
}

impl Regions {
    /// The regions from the camera image, the truth and the composite's virtual-object mask
    /// (1 where a virtual object is visible).
    pub fn new(camera: &ColorImage, truth: &ColorImage, virtual_mask: &Image<u8>) -> Self {
        let (w, h) = (camera.width(), camera.height());
        let near = |u: u32, v: u32, value: u8| {
            (-MARGIN..=MARGIN).any(|dv| {
                (-MARGIN..=MARGIN).any(|du| {
                    virtual_mask.get_checked(u as i64 + du, v as i64 + dv) == Some(&value)
                })
            })
        };
        let object = Image::from_fn(w, h, |u, v| !near(u, v, 0));
        let clear = Image::from_fn(w, h, |u, v| !near(u, v, 1));
        let change = |u: i64, v: i64| {
            let (Some(a), Some(b)) = (camera.get_checked(u, v), truth.get_checked(u, v)) else {
                return None;
            };
            Some(
                a.iter()
                    .zip(b)
                    .map(|(x, y)| *y as f32 - *x as f32)
                    .sum::<f32>()
                    / 3.0,
            )
        };
        let effect = Image::from_fn(w, h, |u, v| {
            let (u, v) = (u as i64, v as i64);
            let around: Vec<f32> = (-1..=1)
                .flat_map(|dv| (-1..=1).filter_map(move |du| change(u + du, v + dv)))
                .collect();
            let mean = around.iter().sum::<f32>() / around.len() as f32;
            *clear.get(u as u32, v as u32)
                && level_error(
                    camera.get(u as u32, v as u32),
                    truth.get(u as u32, v as u32),
                ) > EFFECT_THRESHOLD
                && mean.abs() > EFFECT_THRESHOLD
        });
        let outside = Image::from_fn(w, h, |u, v| *clear.get(u, v) && !*effect.get(u, v));
        Self {
            object,
            effect,
            outside,
        }
    }
}

/// The scores of one AR frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArScores {
    pub object_pixels: usize,
    pub effect_pixels: usize,
    /// Mean error on the object against the truth.
    pub object: f32,
    /// Mean signed error (composite − truth, levels over the channels) on the object: how much
    /// of `object` is the object drawn too bright (> 0) or too dark (< 0) as a whole, which a
    /// wrong light strength or ambient term gives, rather than wrongly shaded, which a wrong
    /// light direction gives.
    #[serde(default)]
    pub object_bias: f32,
    /// Mean error over the effect region against the truth.
    pub effect: f32,
    /// The camera image's error over the effect region (no shadow drawn).
    pub no_shadow: f32,
    /// Mean and largest |composite − camera| outside the object and its effect.
    pub outside_mean: f32,
    pub outside_max: f32,
}

impl ArScores {
    /// effect / no shadow: below 1 the composite reproduces part of the object's effect.
    pub fn effect_ratio(&self) -> f32 {
        self.effect / self.no_shadow.max(1e-6)
    }

    pub fn new(
        camera: &ColorImage,
        truth: &ColorImage,
        composite: &ColorImage,
        regions: &Regions,
    ) -> Self {
        let mean = |mask: &Image<bool>, a: &ColorImage, b: &ColorImage| {
            let (sum, n, max) = mask
                .as_slice()
                .iter()
                .zip(a.as_slice().iter().zip(b.as_slice()))
                .filter(|(m, _)| **m)
                .fold((0f64, 0usize, 0f32), |(s, n, m), (_, (x, y))| {
                    let e = level_error(x, y);
                    (s + e as f64, n + 1, m.max(e))
                });
            ((sum / n.max(1) as f64) as f32, n, max)
        };
        let (object, object_pixels, _) = mean(&regions.object, composite, truth);
        let object_bias = signed_mean(&regions.object, composite, truth);
        let (effect, effect_pixels, _) = mean(&regions.effect, composite, truth);
        let (no_shadow, _, _) = mean(&regions.effect, camera, truth);
        let (outside_mean, _, outside_max) = mean(&regions.outside, composite, camera);
        Self {
            object_pixels,
            effect_pixels,
            object,
            object_bias,
            effect,
            no_shadow,
            outside_mean,
            outside_max,
        }
    }
}

/// Mean of (a − b) over the channels and the pixels of `mask`; 0 when it is empty.
fn signed_mean(mask: &Image<bool>, a: &ColorImage, b: &ColorImage) -> f32 {
    let (sum, n) = mask
        .as_slice()
        .iter()
        .zip(a.as_slice().iter().zip(b.as_slice()))
        .filter(|(m, _)| **m)
        .fold((0f64, 0usize), |(s, n), (_, (x, y))| {
            let d: f32 = x.iter().zip(y).map(|(p, q)| *p as f32 - *q as f32).sum();
            (s + d as f64 / 3.0, n + 1)
        });
    (sum / n.max(1) as f64) as f32
}

/// The pixel box around the object and its effect region, grown by `pad` and clipped to the
/// image: (u0, v0, width, height); the whole image when both regions are empty.
pub fn focus(regions: &Regions, pad: u32) -> (u32, u32, u32, u32) {
    let (w, h) = (regions.object.width(), regions.object.height());
    let (mut u0, mut v0, mut u1, mut v1) = (w, h, 0, 0);
    for v in 0..h {
        for u in 0..w {
            if *regions.effect.get(u, v) || *regions.object.get(u, v) {
                (u0, v0, u1, v1) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v));
            }
        }
    }
    if u0 > u1 {
        return (0, 0, w, h);
    }
    let (u0, v0) = (u0.saturating_sub(pad), v0.saturating_sub(pad));
    let (u1, v1) = ((u1 + pad).min(w - 1), (v1 + pad).min(h - 1));
    (u0, v0, u1 - u0 + 1, v1 - v0 + 1)
}

/// Side by side, cropped to `crop` and enlarged `scale` times: truth | composite | camera |
/// 4 × |composite − truth| — the picture to look at beside the numbers.
pub fn picture(
    camera: &ColorImage,
    truth: &ColorImage,
    composite: &ColorImage,
    crop: (u32, u32, u32, u32),
    scale: u32,
) -> image::RgbImage {
    let (u0, v0, cw, ch) = crop;
    let panels = 4;
    let mut out = image::RgbImage::new(cw * scale * panels + (panels - 1) * 4, ch * scale);
    let diff = |u, v| {
        let e = (level_error(composite.get(u, v), truth.get(u, v)) * 4.0).min(255.0) as u8;
        [e, e, e]
    };
    for y in 0..ch * scale {
        for x in 0..cw * scale {
            let (u, v) = (u0 + x / scale, v0 + y / scale);
            let px = [
                *truth.get(u, v),
                *composite.get(u, v),
                *camera.get(u, v),
                diff(u, v),
            ];
            for (i, p) in px.iter().enumerate() {
                out.put_pixel(x + i as u32 * (cw * scale + 4), y, image::Rgb(*p));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_and_scores_of_a_known_frame() {
        let (w, h) = (20, 10);
        let camera: ColorImage = Image::filled(w, h, [100, 100, 100]);
        // The truth: an object at u 2..6 and a shadow at u 10..14 (60 levels darker).
        let truth = Image::from_fn(w, h, |u, _| match u {
            2..=5 => [200, 200, 200],
            10..=13 => [40, 40, 40],
            _ => [100, 100, 100],
        });
        let mask = Image::from_fn(w, h, |u, _| u8::from((2..=5).contains(&u)));
        let regions = Regions::new(&camera, &truth, &mask);
        // A composite with the object right, half the shadow and one outside pixel changed.
        let composite = Image::from_fn(w, h, |u, v| match (u, v) {
            (2..=5, _) => [200, 200, 200],
            (10..=13, _) => [70, 70, 70],
            (18, 0) => [110, 100, 100],
            _ => [100, 100, 100],
        });
        let s = ArScores::new(&camera, &truth, &composite, &regions);
        // The 4-wide object keeps no pixel 2 in from both edges: it is all margin.
        assert_eq!(s.object_pixels, 0);
        // u 10..13 over 10 rows; u 8 and 9 are within the margin of nothing, not changed.
        assert_eq!(s.effect_pixels, 40);
        assert_eq!(s.effect, 30.0);
        assert_eq!(s.no_shadow, 60.0);
        assert_eq!(s.effect_ratio(), 0.5);
        assert!((s.outside_max - 10.0 / 3.0).abs() < 1e-5, "{s:?}");
        assert!(s.outside_mean > 0.0 && s.outside_mean < 0.05, "{s:?}");
        assert_eq!(focus(&regions, 1), (9, 0, 6, 10));
    }
}
