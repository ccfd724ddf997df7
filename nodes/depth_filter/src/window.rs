//! The window Ωk(p) of eqs 1–5 and the row-parallel driver every pass shares.
//!
//! **Window convention.** The paper's k×k window cannot be centred on p for even k. We use the
//! symmetric window of radius r = ⌊k/2⌋: offsets −r..=r on each axis, (2r + 1)² pixels. For odd k
//! that is exactly k×k; for even k it is (k + 1)×(k + 1), the smallest centred window covering a
//! k×k one. A centred window does not shift depth edges by half a pixel, which matters for a filter
//! whose job is to put depth edges on color edges. So the paper's k = 2 clean-up is a 3×3 median,
//! the k = 8 denoise window 9×9 and the k = 20 merge window 21×21.
//!
//! **Borders.** Ωk(p) is clipped to the image: pixels outside are not in the window (neither valid
//! nor missing), so border pixels have smaller windows and often an even count.
use crate::lanes::{Framed, LaneRows};
use arlight_core::Image;
use rayon::prelude::*;

/// The largest k a pass accepts (config validation): a 129×129 window is already far beyond what
/// the paper's passes need, and bounds the scratch memory.
pub const MAX_K: u32 = 128;

/// A depth the passes treat as a measurement: finite and in front of the camera. NaN (REP 118),
/// ±∞, zero and negative depths are all "missing" and never reach a median.
#[inline]
pub fn is_depth(z: f32) -> bool {
    // z.is_finite() && z > 0.0, as two float compares (NaN fails both) joined without a
    // branch (`&`, not `&&`), so that the lane loops of D″ and D‴ vectorise.
    (z > 0.0) & (z < f32::INFINITY)
}

/// The sample offsets of Ωk(p) along one axis (the window is their square product).
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    offsets: Vec<i32>,
}

impl Window {
    /// Every pixel of the k×k window (see the module docs for even k).
    pub fn full(k: u32) -> Self {
        let r = (k / 2) as i32;
        Self {
            offsets: (-r..=r).collect(),
        }
    }

    /// `samples` offsets per axis spread evenly over −r..=r (rounded to whole pixels), so a
    /// `samples`² grid stands for the (2r + 1)² window: the paper's subsampling of D″ from k×k to
    /// 5×5. With an odd `samples` the centre pixel p is always sampled; `samples` ≥ 2r + 1 keeps
    /// the full window.
    pub fn subsampled(k: u32, samples: u32) -> Self {
        let r = (k / 2) as i32;
        let side = 2 * r + 1;
        if samples == 0 || samples as i32 >= side {
            return Self::full(k);
        }
        if samples == 1 {
            return Self { offsets: vec![0] };
        }
        let step = 2.0 * r as f32 / (samples - 1) as f32;
        Self {
            offsets: (0..samples)
                .map(|i| (-r as f32 + i as f32 * step).round() as i32)
                .collect(),
        }
    }

    /// The offsets along one axis.
    pub fn offsets(&self) -> &[i32] {
        &self.offsets
    }

    /// The largest offset, r: the window reaches r pixels from p on each side.
    pub fn radius(&self) -> usize {
        self.offsets.last().map_or(0, |&r| r as usize)
    }

    /// The number of samples in an unclipped window (the scratch each pixel needs).
    pub fn len(&self) -> usize {
        self.offsets.len() * self.offsets.len()
    }

    /// Whether the window has no samples (never, for a window built by this type).
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// Calls `f(index)` with the row-major index of every sample of the window around (u, v) that
    /// lies inside a `width × height` image.
    #[inline]
    pub fn for_each(&self, u: u32, v: u32, width: u32, height: u32, mut f: impl FnMut(usize)) {
        let (u, v) = (u as i64, v as i64);
        for &dv in &self.offsets {
            let y = v + dv as i64;
            if y < 0 || y >= height as i64 {
                continue;
            }
            let row = y as usize * width as usize;
            for &du in &self.offsets {
                let x = u + du as i64;
                if x >= 0 && x < width as i64 {
                    f(row + x as usize);
                }
            }
        }
    }
}

/// Scratch held by the filter and reused across frames so the hot loops never allocate: per-row
/// buffers for the window samples (one per image row, as rayon hands out rows), and the framed
/// copies and lane buffers of the lane-parallel passes ([`crate::lanes`]).
#[derive(Debug, Default)]
pub struct Scratch {
    rows: Vec<Vec<f32>>,
    pub(crate) framed: [Framed; 2],
    pub(crate) lanes: LaneRows,
}

impl Scratch {
    pub fn new() -> Self {
        Self::default()
    }

    /// `height` buffers of at least `capacity` each (grows once, then reuses).
    fn rows(&mut self, height: usize, capacity: usize) -> &mut [Vec<f32>] {
        if self.rows.len() < height {
            self.rows.resize_with(height, Vec::new);
        }
        for row in &mut self.rows[..height] {
            row.clear();
            row.reserve(capacity);
        }
        &mut self.rows[..height]
    }
}

/// Runs `pixel(u, v, samples)` for every pixel of `out` in parallel over rows and stores what it
/// returns; `samples` is an empty scratch buffer with room for `window`'s samples.
pub fn par_rows(
    out: &mut Image<f32>,
    window: &Window,
    scratch: &mut Scratch,
    pixel: impl Fn(u32, u32, &mut Vec<f32>) -> f32 + Sync,
) {
    let width = out.width() as usize;
    let height = out.height() as usize;
    if width == 0 {
        return;
    }
    out.as_mut_slice()
        .par_chunks_mut(width)
        .zip(scratch.rows(height, window.len()).par_iter_mut())
        .enumerate()
        .for_each(|(v, (row, samples))| {
            for (u, z) in row.iter_mut().enumerate() {
                samples.clear();
                *z = pixel(u as u32, v as u32, samples);
            }
        });
}

/// Makes `out` a `width × height` image, reallocating only when the size changed.
pub fn fit<T: Clone>(out: &mut Image<T>, width: u32, height: u32, fill: T) {
    if (out.width(), out.height()) != (width, height) {
        *out = Image::filled(width, height, fill);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_k_is_centred_with_radius_half_k() {
        assert_eq!(Window::full(2).offsets(), &[-1, 0, 1]);
        assert_eq!(Window::full(3).offsets(), &[-1, 0, 1]);
        assert_eq!(Window::full(20).len(), 21 * 21);
        assert_eq!(Window::full(1).offsets(), &[0]);
    }

    #[test]
    fn subsampling_spreads_samples_over_the_window() {
        assert_eq!(Window::subsampled(8, 5).offsets(), &[-4, -2, 0, 2, 4]);
        assert_eq!(Window::subsampled(8, 3).offsets(), &[-4, 0, 4]);
        assert_eq!(Window::subsampled(8, 9), Window::full(8));
        assert_eq!(Window::subsampled(4, 5), Window::full(4));
        assert_eq!(Window::subsampled(8, 1).offsets(), &[0]);
    }

    #[test]
    fn window_is_clipped_at_borders() {
        let w = Window::full(2);
        let mut seen = Vec::new();
        w.for_each(0, 0, 4, 3, |i| seen.push(i));
        assert_eq!(seen, vec![0, 1, 4, 5]);
        seen.clear();
        w.for_each(3, 2, 4, 3, |i| seen.push(i));
        assert_eq!(seen, vec![6, 7, 10, 11]);
        seen.clear();
        w.for_each(1, 1, 4, 3, |i| seen.push(i));
        assert_eq!(seen.len(), 9);
    }

    #[test]
    fn only_finite_positive_depths_count() {
        assert!(is_depth(1.0));
        for z in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -1.0] {
            assert!(!is_depth(z), "{z}");
        }
    }
}
