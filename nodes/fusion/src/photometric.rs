//! The photometric term of the alignment (frame-to-frame direct RGB-D odometry, as in Kerl et al.
//! DVO and ElasticFusion's RGB term): where depth alone leaves directions free (a sphere on a
//! floor rotates into itself about its vertical axis), the shading fixed to the world still
//! moves in the image, and pins them.
//!
//! Each pixel u of the previous frame with V's depth there (the raycast Gv the frame is tracked
//! against, which was raycast at the previous frame's pose) gives the model point q (model frame
//! m) and the previous intensity I_ref(u). With T_m_c the current camera, the residual is
//! r = I(π(T_m_c⁻¹·q)) − I_ref(u); for the left perturbation exp(ξ)·T_m_c it has the Jacobian
//! J = [g × q, −g] with g = R_m_c·(∇I·∂π/∂p), the image gradient lifted to a 3-vector.
//! Intensity is Lambertian-constant across frames when the light does not move, which is what the
//! term assumes; pairs whose residual exceeds [`MAX_RESIDUAL`] (occlusion, a light that changed)
//! and pairs that are occluded in the current depth are dropped.
//!
//! Coarse to fine, like the depth term ([`IntensityPyramid`], one level per depth level, as in
//! DVO): a linearised intensity residual only sees a shift within its gradient's support (a
//! pixel or two at full size), while a sphere orbited at 1.5° a frame slides its shading ≈ 7 px
//! at 320×240 — the full-size term alone never caught that spin (the sphere's yaw drifted 46°
//! over 30 frames, every frame "tracked"). Halving also averages a renderer's or sensor's pixel
//! noise out of the gradients.
use arlight_core::{ColorImage, Image};
use glam::Vec2;

/// Photometric residuals larger than this (intensity in 0–1) are outliers, not misalignment.
pub const MAX_RESIDUAL: f32 = 0.2;

/// One frame's intensity (0–1, Rec. 601 luma of the sRGB values) and its gradient by central
/// differences (per pixel; zero on the border).
#[derive(Debug, Clone)]
pub struct IntensityFrame {
    pub intensity: Image<f32>,
    pub gradient: Image<Vec2>,
}

/// An [`IntensityFrame`] per depth-pyramid level: level 0 from the colour image, each further
/// level the 2×2 mean of the one above (the pixel centres of [`crate::pyramid::half_size`] and
/// `Intrinsics::downsampled`).
#[derive(Debug, Clone)]
pub struct IntensityPyramid {
    levels: Vec<IntensityFrame>,
}

impl IntensityPyramid {
    pub fn from_color(color: &ColorImage, levels: usize) -> Self {
        let mut intensity = luma(color);
        let mut out = Vec::with_capacity(levels);
        for level in 0..levels {
            let next = (level + 1 < levels).then(|| half_intensity(&intensity));
            out.push(IntensityFrame::from_intensity(intensity));
            match next {
                Some(n) => intensity = n,
                None => break,
            }
        }
        Self { levels: out }
    }

    /// Level `level` (0 = full size); `None` past the coarsest.
    pub fn level(&self, level: usize) -> Option<&IntensityFrame> {
        self.levels.get(level)
    }
}

/// Rec. 601 luma of the sRGB values ([`arlight_core::image::luma`]), 0–1.
fn luma(color: &ColorImage) -> Image<f32> {
    color.par_map(|&rgb| arlight_core::image::luma(rgb) / 255.0)
}

/// The 2×2 mean (the last row or column of an odd size is dropped, as `half_size` does).
fn half_intensity(i: &Image<f32>) -> Image<f32> {
    let (w, h) = ((i.width() / 2).max(1), (i.height() / 2).max(1));
    Image::par_from_fn(w, h, |u, v| {
        let at = |du, dv| {
            i.get_checked((2 * u + du) as i64, (2 * v + dv) as i64)
                .copied()
                .unwrap_or_else(|| *i.get(u.min(i.width() - 1), v.min(i.height() - 1)))
        };
        0.25 * (at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1))
    })
}

impl IntensityFrame {
    /// The frame of an intensity image (0–1) with its central-difference gradient.
    pub fn from_intensity(intensity: Image<f32>) -> Self {
        let (w, h) = (intensity.width(), intensity.height());
        let gradient = Image::par_from_fn(w, h, |u, v| {
            if u == 0 || v == 0 || u + 1 >= w || v + 1 >= h {
                return Vec2::ZERO;
            }
            let i = |du: i64, dv: i64| {
                *intensity
                    .get_checked(u as i64 + du, v as i64 + dv)
                    .expect("inside the border")
            };
            Vec2::new(0.5 * (i(1, 0) - i(-1, 0)), 0.5 * (i(0, 1) - i(0, -1)))
        });
        Self {
            intensity,
            gradient,
        }
    }

    /// Bilinear intensity and gradient at pixel position (x, y) (pixel centres at integers);
    /// `None` outside the interior.
    pub fn sample(&self, x: f32, y: f32) -> Option<(f32, Vec2)> {
        let (w, h) = (
            self.intensity.width() as f32,
            self.intensity.height() as f32,
        );
        if !(x >= 1.0 && y >= 1.0 && x < w - 2.0 && y < h - 2.0) {
            return None;
        }
        // x, y ≥ 1 and finite: truncation is the floor (and no libm call, unlike f32::floor).
        let (u, v) = (x as u32, y as u32);
        let (fx, fy) = (x - u as f32, y - v as f32);
        let lerp = |a, b, c, d| {
            let top: f32 = a + (b - a) * fx;
            let bottom: f32 = c + (d - c) * fx;
            top + (bottom - top) * fy
        };
        let i = |u, v| *self.intensity.get(u, v);
        let g = |u, v| *self.gradient.get(u, v);
        let value = lerp(i(u, v), i(u + 1, v), i(u, v + 1), i(u + 1, v + 1));
        let gx = lerp(g(u, v).x, g(u + 1, v).x, g(u, v + 1).x, g(u + 1, v + 1).x);
        let gy = lerp(g(u, v).y, g(u + 1, v).y, g(u, v + 1).y, g(u + 1, v + 1).y);
        Some((value, Vec2::new(gx, gy)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_has_its_slope_as_gradient_and_samples_linearly() {
        let color = Image::from_fn(16, 8, |u, _| [(u * 10) as u8; 3]);
        let f = IntensityFrame::from_intensity(luma(&color));
        let (value, g) = f.sample(5.5, 3.25).unwrap();
        assert!((value - 55.0 / 255.0).abs() < 1e-5, "{value}");
        assert!((g.x - 10.0 / 255.0).abs() < 1e-5 && g.y.abs() < 1e-6, "{g}");
        assert!(f.sample(0.5, 3.0).is_none());
    }

    #[test]
    fn each_pyramid_level_halves_the_size_and_keeps_the_ramp() {
        let color = Image::from_fn(32, 16, |u, _| [(u * 4) as u8; 3]);
        let p = IntensityPyramid::from_color(&color, 3);
        let sizes: Vec<_> = (0..3)
            .map(|l| {
                let f = p.level(l).unwrap();
                (f.intensity.width(), f.intensity.height())
            })
            .collect();
        assert_eq!(sizes, [(32, 16), (16, 8), (8, 4)]);
        assert!(p.level(3).is_none());
        // Level 1 pixel u averages columns 2u and 2u+1: (8u + 2)/255, slope 8/255 per pixel.
        let (value, g) = p.level(1).unwrap().sample(5.0, 3.0).unwrap();
        assert!((value - 42.0 / 255.0).abs() < 1e-5, "{value}");
        assert!((g.x - 8.0 / 255.0).abs() < 1e-5, "{g}");
    }
}
