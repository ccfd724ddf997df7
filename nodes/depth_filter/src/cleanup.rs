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
use crate::lanes::{lane_medians, par_lanes, Network, LANES};
use crate::window::{is_depth, Scratch, Window};
use arlight_core::DepthImage;
use std::array::from_fn;
use wide::{f32x4, CmpGt, CmpLt};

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
        let Scratch {
            framed: [depths, _],
            lanes,
            ..
        } = scratch;
        depths.copy(d2, self.window.radius(), f32::NAN);
        let depths = &*depths;
        let offsets = depths.offsets(self.window.offsets());
        let network = Network::new(offsets.len());
        let size = (d2.width(), d2.height());
        par_lanes(out, size, lanes, offsets.len(), |u, v, samples, spill| {
            let centre = depths.index(u, v);
            let skip: [bool; LANES] = {
                let z = depths.lanes(centre);
                from_fn(|l| !self.fill_missing && !is_depth(z[l]))
            };
            if skip.iter().all(|&s| s) {
                return [f32::NAN; LANES];
            }
            let infinity = f32x4::splat(f32::INFINITY);
            for (sample, &offset) in samples.iter_mut().zip(&offsets) {
                let z = f32x4::from(depths.lanes(centre.wrapping_add_signed(offset)));
                let valid = z.cmp_gt(f32x4::ZERO) & z.cmp_lt(infinity);
                *sample = valid.blend(z, infinity).to_array();
            }
            let medians = lane_medians(samples, network.as_ref(), spill);
            from_fn(|l| if skip[l] { f32::NAN } else { medians[l] })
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
    fn lane_groups_compute_the_per_pixel_definition_bit_for_bit() {
        // 13×7 (not a whole number of lane groups), noisy depths with holes, at 3×3, 5×5, 9×9.
        let (w, h) = (13, 7);
        let d2 = Image::from_fn(w, h, |u, v| match (u * 5 + v * 3) % 7 {
            0 => f32::NAN,
            n => 1.0 + n as f32 * 0.01 + ((u * v) % 3) as f32 * 0.001,
        });
        for k in [2, 4, 8] {
            for fill_missing in [false, true] {
                let config = CleanupConfig {
                    k,
                    fill_missing,
                    ..CleanupConfig::default()
                };
                let pass = MedianCleanup::new(&config);
                let mut out = Image::filled(1, 1, 0.0);
                pass.cleanup_d3(&d2, &mut out, &mut Scratch::new());
                for v in 0..h {
                    for u in 0..w {
                        let mut samples = Vec::new();
                        pass.window.for_each(u, v, w, h, |q| {
                            let z = d2.as_slice()[q];
                            if is_depth(z) {
                                samples.push(z);
                            }
                        });
                        let want = if !fill_missing && !is_depth(*d2.get(u, v)) {
                            f32::NAN
                        } else {
                            crate::median::median(&mut samples).unwrap_or(f32::NAN)
                        };
                        let got = *out.get(u, v);
                        assert_eq!(got.to_bits(), want.to_bits(), "k {k} ({u}, {v})");
                    }
                }
            }
        }
    }

    #[test]
    fn all_missing_stays_missing() {
        let out = cleanup(&Image::filled(3, 2, f32::NAN));
        assert!(out.as_slice().iter().all(|z| z.is_nan()));
    }
}
