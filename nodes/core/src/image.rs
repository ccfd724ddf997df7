//! Planar image containers. One buffer per attribute, row-major, as the G-buffer messages carry
//! them and as the WGSL kernels bind them (no per-pixel structs to repack on the way to the GPU).
//!
//! Depth follows REP 118: in memory it is always `f32` metres with NaN for "no measurement"; the
//! sensor's 16-bit millimetre (or TUM's 1/5000 m) encoding is converted at the edges with
//! [`DepthImage::from_u16`] / [`DepthImage::to_u16`], where 0 means "no measurement".
use glam::Vec3;
use rayon::prelude::*;

/// A `width × height` image of `T`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Image<T> {
    width: u32,
    height: u32,
    data: Vec<T>,
}

/// Why pixel data does not fit an image.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ImageError {
    #[error("image data holds {got} pixels but {width}x{height} needs {expected}: check the width, height and encoding")]
    SizeMismatch {
        width: u32,
        height: u32,
        expected: usize,
        got: usize,
    },
}

impl<T: Clone> Image<T> {
    /// An image filled with `value`.
    pub fn filled(width: u32, height: u32, value: T) -> Self {
        Self {
            width,
            height,
            data: vec![value; width as usize * height as usize],
        }
    }
}

impl<T> Image<T> {
    /// Wraps row-major pixel data, refusing data whose length does not match the size.
    pub fn from_vec(width: u32, height: u32, data: Vec<T>) -> Result<Self, ImageError> {
        let expected = width as usize * height as usize;
        if data.len() != expected {
            return Err(ImageError::SizeMismatch {
                width,
                height,
                expected,
                got: data.len(),
            });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Builds an image by evaluating `f(u, v)` at every pixel.
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(u32, u32) -> T) -> Self {
        let mut data = Vec::with_capacity(width as usize * height as usize);
        for v in 0..height {
            for u in 0..width {
                data.push(f(u, v));
            }
        }
        Self {
            width,
            height,
            data,
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    pub fn len(&self) -> usize {
        self.data.len()
    }
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    pub fn as_slice(&self) -> &[T] {
        &self.data
    }
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.data
    }
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }
    /// Row-major index of pixel (u, v).
    #[inline]
    pub fn index(&self, u: u32, v: u32) -> usize {
        v as usize * self.width as usize + u as usize
    }
    #[inline]
    pub fn get(&self, u: u32, v: u32) -> &T {
        &self.data[self.index(u, v)]
    }
    /// The pixel at signed coordinates, or `None` outside the image (window filters at borders).
    #[inline]
    pub fn get_checked(&self, u: i64, v: i64) -> Option<&T> {
        (u >= 0 && v >= 0 && u < self.width as i64 && v < self.height as i64)
            .then(|| &self.data[v as usize * self.width as usize + u as usize])
    }
    #[inline]
    pub fn set(&mut self, u: u32, v: u32, value: T) {
        let i = self.index(u, v);
        self.data[i] = value;
    }
    /// Applies `f` to every pixel, keeping the size.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Image<U> {
        Image {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(f).collect(),
        }
    }
}

impl<T: Send> Image<T> {
    /// [`Image::from_fn`] with rows in parallel (rayon): a per-pixel pass of a stage's CPU
    /// kernel whose `f` reads other images and keeps no state between pixels. Single-threaded
    /// passes over a 640×480 frame left one of two cores idle for a few milliseconds each.
    pub fn par_from_fn(width: u32, height: u32, f: impl Fn(u32, u32) -> T + Sync) -> Self
    where
        T: Clone + Default,
    {
        let mut image = Self::filled(width, height, T::default());
        image.par_update(|u, v, x| *x = f(u, v));
        image
    }

    /// [`Image::map`] over the pixels in parallel (rayon).
    pub fn par_map<U: Send>(&self, f: impl Fn(&T) -> U + Sync) -> Image<U>
    where
        T: Sync,
    {
        Image {
            width: self.width,
            height: self.height,
            data: self.data.par_iter().map(&f).collect(),
        }
    }

    /// Calls `f(u, v, &mut pixel)` for every pixel, rows in parallel (rayon): the per-pixel loop
    /// of the stages' CPU kernels, written once.
    pub fn par_update(&mut self, f: impl Fn(u32, u32, &mut T) + Sync) {
        let w = self.width as usize;
        if w == 0 {
            return;
        }
        self.data
            .par_chunks_mut(w)
            .enumerate()
            .for_each(|(v, row)| {
                for (u, x) in row.iter_mut().enumerate() {
                    f(u as u32, v as u32, x);
                }
            });
    }
}

/// Depth in metres along the optical axis; NaN = no measurement (REP 118).
pub type DepthImage = Image<f32>;
/// 8-bit sRGB color, rgb order.
pub type ColorImage = Image<[u8; 3]>;
/// Unit normals; NaN where there is no surface.
pub type NormalImage = Image<Vec3>;

impl DepthImage {
    /// Decodes integer depth with `scale` units per metre (1000 for 16UC1 millimetres, 5000 for
    /// TUM RGB-D PNGs); 0 becomes NaN.
    pub fn from_u16(width: u32, height: u32, raw: &[u16], scale: f32) -> Result<Self, ImageError> {
        let data = raw
            .iter()
            .map(|&d| if d == 0 { f32::NAN } else { d as f32 / scale })
            .collect();
        Self::from_vec(width, height, data)
    }

    /// Encodes to integer depth with `scale` units per metre, rounding to nearest; NaN, negative
    /// and out-of-range depths become 0 ("no measurement") rather than wrapping.
    pub fn to_u16(&self, scale: f32) -> Vec<u16> {
        self.as_slice()
            .iter()
            .map(|&z| {
                let q = (z * scale).round();
                if q.is_finite() && q >= 1.0 && q <= u16::MAX as f32 {
                    q as u16
                } else {
                    0
                }
            })
            .collect()
    }

    /// Number of pixels with a depth measurement.
    pub fn valid_count(&self) -> usize {
        self.as_slice().iter().filter(|z| z.is_finite()).count()
    }
}

/// Rec. 601 luma of an sRGB pixel in 0–255, the intensity Ic that the paper's λI thresholds
/// (eq 1, λI = 7) compare: the paper works on 8-bit camera images, so λI is in 8-bit units.
#[inline]
pub fn luma(rgb: [u8; 3]) -> f32 {
    0.299 * rgb[0] as f32 + 0.587 * rgb[1] as f32 + 0.114 * rgb[2] as f32
}

/// 8-bit sRGB code → linear value in [0, 1] (IEC 61966-2-1), through a 256-entry table: the
/// light fit decodes every pixel of Ic, the renderer's tests every pixel of a reference.
pub fn srgb_to_linear(code: u8) -> f32 {
    static LUT: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    LUT.get_or_init(|| {
        std::array::from_fn(|i| {
            let c = i as f32 / 255.0;
            if c <= 0.040_45 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        })
    })[code as usize]
}

/// Linear value → 8-bit sRGB (IEC 61966-2-1), clipped to [0, 1] first, rounded to nearest; the
/// inverse of [`srgb_to_linear`] up to quantisation.
pub fn linear_to_srgb8(linear: f32) -> u8 {
    let x = linear.clamp(0.0, 1.0);
    let s = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn par_update_visits_every_pixel_once_with_its_coordinates() {
        let mut img = Image::filled(7, 5, (u32::MAX, u32::MAX, 0u32));
        img.par_update(|u, v, p| *p = (u, v, p.2 + 1));
        for v in 0..5 {
            for u in 0..7 {
                assert_eq!(*img.get(u, v), (u, v, 1));
            }
        }
        let mut empty: Image<u8> = Image::filled(0, 3, 0);
        empty.par_update(|_, _, _| unreachable!());
    }

    #[test]
    fn parallel_constructors_agree_with_the_serial_ones() {
        let f = |u: u32, v: u32| u * 1000 + v;
        let serial = Image::from_fn(37, 23, f);
        let parallel = Image::par_from_fn(37, 23, f);
        assert_eq!(parallel, serial);
        assert_eq!(parallel.par_map(|x| x + 1), serial.map(|x| x + 1));
        assert!(Image::par_from_fn(0, 4, f).is_empty());
    }

    #[test]
    fn srgb_round_trips_clips_and_matches_the_standard() {
        for v in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb_to_linear(v)), v);
        }
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(0.08), 80);
        assert_eq!(srgb_to_linear(0), 0.0);
        assert_eq!(srgb_to_linear(255), 1.0);
        assert!((srgb_to_linear(128) - 0.2158).abs() < 1e-3);
    }

    #[test]
    fn from_vec_rejects_wrong_length() {
        let err = Image::from_vec(4, 3, vec![0u8; 11]).unwrap_err();
        assert_eq!(
            err,
            ImageError::SizeMismatch {
                width: 4,
                height: 3,
                expected: 12,
                got: 11
            }
        );
        assert!(err.to_string().contains("4x3"));
    }

    #[test]
    fn u16_depth_round_trips_and_zero_is_invalid() {
        let raw = [0u16, 1000, 5000, 65535];
        let d = DepthImage::from_u16(2, 2, &raw, 1000.0).unwrap();
        assert!(d.get(0, 0).is_nan());
        assert_eq!(*d.get(1, 0), 1.0);
        assert_eq!(*d.get(0, 1), 5.0);
        assert_eq!(d.valid_count(), 3);
        assert_eq!(d.to_u16(1000.0), raw);
    }

    #[test]
    fn to_u16_never_wraps() {
        let d = DepthImage::from_vec(4, 1, vec![f32::NAN, -1.0, 100.0, 0.0001]).unwrap();
        assert_eq!(d.to_u16(1000.0), vec![0, 0, 0, 0]);
    }

    #[test]
    fn get_checked_is_none_outside() {
        let img = Image::from_fn(3, 2, |u, v| u + 10 * v);
        assert_eq!(img.get_checked(2, 1), Some(&12));
        assert_eq!(img.get_checked(-1, 0), None);
        assert_eq!(img.get_checked(3, 0), None);
        assert_eq!(img.get_checked(0, 2), None);
    }

    #[test]
    fn luma_of_white_and_black() {
        assert!((luma([255, 255, 255]) - 255.0).abs() < 1e-3);
        assert_eq!(luma([0, 0, 0]), 0.0);
        assert!(luma([0, 255, 0]) > luma([255, 0, 0]));
    }
}
