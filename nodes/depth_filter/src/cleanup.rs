//! D‴, the clean-up pass (Section 4, eq 5): a plain median over a small window, without the
//! intensity test, because after D″ the depth edges are assumed to lie on the color edges.
//!
//! **Holes D″ left (our addition, `cleanup.fill_missing: false` by default).** A pixel D″ left
//! missing had no valid neighbour of similar intensity, so the assumption above fails exactly
//! there: eq 5 would fill it from whatever is in its 3×3 window, typically the nearer surface
//! beside a projector shadow. We leave such pixels missing: on Kinect-noise depth without Gv
//! they are about a fifth of the filled pixels and wrong by decimetres, so filling them costs
//! far more accuracy than the coverage it adds (a hole is better than a wrong depth for the
//! shading).
use crate::config::CleanupConfig;
use crate::window::{fit, is_depth, par_rows, window_median, Scratch, Window};
use arlight_core::DepthImage;

/// The D‴ pass with its window size k (the paper's k = 2 is a 3×3 median, see [`crate::window`]).
#[derive(Debug, Clone)]
pub struct MedianCleanup {
    window: Window,
    fill_missing: bool,
}

impl MedianCleanup {
    pub fn new(config: &CleanupConfig) -> Self {
        Self {
            window: Window::full(config.k),
            fill_missing: config.fill_missing,
        }
    }

    /// D‴(p) = median{D″(q) : q ∈ Ωk(p)} (eq 5) over the valid D″(q) of the unsubsampled window
    /// (clipped at the border; an even count takes the mean of the two middle values). Removes
    /// the isolated speckles D″'s subsampling leaves. Where D″(p) is missing, NaN unless
    /// `fill_missing` (see the module docs). `out` is resized to D″'s size if needed.
    pub fn cleanup_d3(&self, d2: &DepthImage, out: &mut DepthImage, scratch: &mut Scratch) {
        fit(out, d2.width(), d2.height(), f32::NAN);
        par_rows(out, &self.window, scratch, |u, v, samples| {
            if !self.fill_missing && !is_depth(*d2.get(u, v)) {
                return f32::NAN;
            }
            window_median(&self.window, d2, u, v, samples, |_| true)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::Image;

    fn cleanup_with(d2: &DepthImage, fill_missing: bool) -> DepthImage {
        let config = CleanupConfig {
            fill_missing,
            ..CleanupConfig::default()
        };
        let mut out = Image::filled(1, 1, 0.0);
        MedianCleanup::new(&config).cleanup_d3(d2, &mut out, &mut Scratch::new());
        out
    }

    fn cleanup(d2: &DepthImage) -> DepthImage {
        cleanup_with(d2, false)
    }

    #[test]
    fn isolated_speckle_is_removed_and_holes_stay_unless_filling() {
        let mut d2 = Image::filled(5, 5, 2.0);
        d2.set(2, 2, 0.5);
        d2.set(1, 3, f32::NAN);
        for fill_missing in [false, true] {
            let out = cleanup_with(&d2, fill_missing);
            assert_eq!(out.get(1, 3).is_nan(), !fill_missing);
            let others = out.as_slice().iter().enumerate().filter(|&(i, _)| i != 16);
            assert!(
                others.clone().all(|(_, &z)| z == 2.0),
                "{:?}",
                out.as_slice()
            );
        }
    }

    #[test]
    fn corner_window_is_clipped_to_four_pixels_and_takes_the_even_median() {
        let d2 = Image::from_vec(3, 3, vec![1.0, 2.0, 9.0, 4.0, 8.0, 9.0, 9.0, 9.0, 9.0]).unwrap();
        let out = cleanup(&d2);
        // (0, 0) sees {1, 2, 4, 8}: mean of 2 and 4.
        assert_eq!(*out.get(0, 0), 3.0);
        // (2, 2) sees {8, 9, 9, 9}: mean of 9 and 9.
        assert_eq!(*out.get(2, 2), 9.0);
        // The centre sees all nine: 1 2 4 8 [9] 9 9 9 9.
        assert_eq!(*out.get(1, 1), 9.0);
    }

    #[test]
    fn all_missing_stays_missing() {
        let out = cleanup(&Image::filled(3, 2, f32::NAN));
        assert!(out.as_slice().iter().all(|z| z.is_nan()));
    }
}
