//! D″, the denoising pass (Section 4, eq 4): a joint bilateral median that moves depth edges onto
//! color edges, correcting the registration error between the depth and color images.
//!
//! **The depth guard (our addition, `denoise.depth_guard`, on by default).** Eq 4's support
//! ΩI(p) is chosen by intensity alone, so where two surfaces at different depths have similar
//! intensity (a gray table edge over a gray floor, λI = 7) the median runs across the depth
//! edge: thin or convex parts of the nearer surface are eroded, corners rounded. The guard
//! borrows the paper's ΩD idea (eq 2) with D″'s own reference, the measured depth Dc(p):
//! ΩD(p) = {q ∈ ΩI(p) : |D′(q) − Dc(p)| < λD}, and uses ΩD(p) instead of ΩI(p) unless the color
//! says Dc(p) is misregistered — see `SurfaceCounts::keeps_own_surface`. Pixels without
//! a measurement (holes, and D′'s guesses there) get eq 4 unchanged, so D″ still votes them.
//!
//! The guard keeps depth edges where ΩI alone erodes them, and needs D‴ after it: at 4–5 m the
//! Kinect's noise and disparity steps exceed λD = 5 cm, so ΩD keeps only samples near the noisy
//! Dc(p), and D‴'s plain median then does the smoothing. With `cleanup.enabled: false` (the
//! paper's mobile configuration) set `depth_guard: false` too. The depth errors of
//! docs/results.md (`arlight eval --suite default`) are measured with it on.
//!
//! **D′'s holes (with `merge.trusted_fill`).** When D′ ran with the trusted fill, a pixel it left
//! missing had no trustworthy depth, and eq 4 would fill it from the same one-sided or mixed
//! support D′ rejected: such late fills averaged 485–571 mm of error on the demo sequence. D″
//! then leaves them missing ([`JointBilateralMedian::keeping_holes`]). Without a Gv, D′ does
//! not run and D″ still fills Dc's holes by eq 4.
//!
//! Applying ΩD everywhere, misregistered pixels included, would remove D″'s purpose (moving a
//! misregistered depth edge onto its colour edge), so it is not offered. What remains in the
//! edge band is the bias any median has beside an edge: the support lies on one side only, and
//! on a slanted surface its median is that side's depth, a few pixels' slope away.
use crate::config::DenoiseConfig;
use crate::error::{same_size, FilterError};
use crate::lanes::{lane_medians, par_lanes, Lanes, Network, LANES};
use crate::window::{is_depth, Scratch, Window};
use arlight_core::{DepthImage, Image};
use std::array::from_fn;
use wide::{f32x4, CmpGt, CmpLt};

/// The D″ pass with its parameters (k, λI, subsampling and the depth guard's λD).
#[derive(Debug, Clone)]
pub struct JointBilateralMedian {
    window: Window,
    lambda_i: f32,
    /// λD of the depth guard; `None` is the paper's eq 4.
    guard: Option<f32>,
    /// Whether pixels missing in D′ stay missing (see the module docs).
    keep_holes: bool,
}

impl JointBilateralMedian {
    /// The window is subsampled from k×k to `subsample`² samples (the paper's 5×5), because the
    /// cost of this pass is gathering and selecting the median of every window sample at every
    /// pixel: 25 samples instead of the 81 of k = 8 is about 3× less work, and (for the WGSL twin)
    /// a 25-float array fits one invocation's registers. The noise the coarser sampling adds is
    /// what D‴'s small, unsubsampled median cleans up afterwards.
    pub fn new(config: &DenoiseConfig) -> Self {
        Self {
            window: Window::subsampled(config.k, config.subsample),
            lambda_i: config.lambda_i,
            guard: config.depth_guard.then_some(config.lambda_d),
            keep_holes: false,
        }
    }

    /// The same pass leaving the pixels D′ left missing missing (`true`), rather than voting
    /// them by eq 4 (`false`, the paper's and [`Self::new`]'s): for a D′ run with
    /// `merge.trusted_fill`, whose holes are where no trustworthy depth exists.
    pub fn keeping_holes(mut self, keep: bool) -> Self {
        self.keep_holes = keep;
        self
    }

    /// D″(p) = median{D′(q) : q ∈ ΩI(p)} (eq 4) for every pixel p, including those D′ left
    /// missing: ΩI(p) is the (subsampled) window's pixels q with a valid D′(q) and
    /// |Ic(p) − Ic(q)| < λI, so a depth edge that lies off the color edge is voted back onto it.
    /// With the depth guard, ΩD(p) replaces ΩI(p) where the color does not say Dc(p) is misregistered;
    /// `dc` is the measured depth Dc the guard protects. NaN where the support is empty, and
    /// where D′ is missing when [`Self::keeping_holes`]. `out` is resized to D′'s size if needed.
    pub fn denoise_d2(
        &self,
        d1: &DepthImage,
        dc: &DepthImage,
        intensity: &Image<f32>,
        out: &mut DepthImage,
        scratch: &mut Scratch,
    ) -> Result<(), FilterError> {
        same_size("Ic", intensity, "D′", d1)?;
        same_size("Dc", dc, "D′", d1)?;
        let (width, lambda_i, guard) = (d1.width() as usize, self.lambda_i, self.guard);
        let radius = self.window.radius();
        let Scratch {
            framed: [depths, luma],
            lanes,
            ..
        } = scratch;
        depths.copy(d1, radius, f32::NAN);
        luma.copy(intensity, radius, 0.0);
        let (depths, luma) = (&*depths, &*luma);
        let offsets = depths.offsets(self.window.offsets());
        let network = Network::new(offsets.len());
        let dc = dc.as_slice();
        let size = (d1.width(), d1.height());
        par_lanes(out, size, lanes, offsets.len(), |u, v, samples, spill| {
            let centre = depths.index(u, v);
            let (z_centre, i_p) = (depths.lanes(centre), luma.lanes(centre));
            let skip: [bool; LANES] = from_fn(|l| self.keep_holes && !is_depth(z_centre[l]));
            if skip.iter().all(|&s| s) {
                return [f32::NAN; LANES];
            }
            // Dc(p), NaN for the lanes past the row's end.
            let z_p: Lanes = from_fn(|l| {
                if u + l < width {
                    dc[v * width + u + l]
                } else {
                    f32::NAN
                }
            });
            // One pass gathers ΩI(p) (+∞ for the samples not in it) and, for the guard, the
            // surface counts: every test is a vector mask, so the loop has no branch.
            let (i_p, z_p) = (f32x4::from(i_p), f32x4::from(z_p));
            let (lambda_i, infinity) = (f32x4::splat(lambda_i), f32x4::splat(f32::INFINITY));
            let mut counts = SurfaceCounts::default();
            for (sample, &offset) in samples.iter_mut().zip(&offsets) {
                let q = centre.wrapping_add_signed(offset);
                let (z, i) = (f32x4::from(depths.lanes(q)), f32x4::from(luma.lanes(q)));
                let valid = z.cmp_gt(f32x4::ZERO) & z.cmp_lt(infinity);
                let similar = (i - i_p).abs().cmp_lt(lambda_i);
                *sample = (valid & similar).blend(z, infinity).to_array();
                if let Some(lambda_d) = guard {
                    let own = (z - z_p).abs().cmp_lt(f32x4::splat(lambda_d));
                    counts.add(valid, own, similar);
                }
            }
            if let Some(lambda_d) = guard {
                // ΩD(p) instead of ΩI(p) where p has a measured depth that the color does not
                // call misregistered.
                // As float selects: a lane keeps the samples within `reach` of `around`, which
                // is every finite sample for a lane that keeps ΩI(p).
                let z_p = z_p.to_array();
                let own: [bool; LANES] =
                    from_fn(|l| is_depth(z_p[l]) && counts.keeps_own_surface(l));
                let around = f32x4::from(from_fn(|l| if own[l] { z_p[l] } else { 0.0 }));
                let reach = f32x4::from(from_fn(|l| if own[l] { lambda_d } else { f32::INFINITY }));
                for sample in samples.iter_mut() {
                    let z = f32x4::from(*sample);
                    *sample = (z - around)
                        .abs()
                        .cmp_lt(reach)
                        .blend(z, infinity)
                        .to_array();
                }
            }
            let medians = lane_medians(samples, network.as_ref(), spill);
            from_fn(|l| if skip[l] { f32::NAN } else { medians[l] })
        });
        Ok(())
    }
}

/// The guard's census of p's window, per lane: its valid D′(q) split into p's surface C (within
/// λD of the measured Dc(p)) and the others O, each counted in all and with p's intensity. The
/// counts are f32 (exact up to 2²⁴), so that adding a lane group's samples is vector arithmetic.
#[derive(Debug, Default)]
struct SurfaceCounts {
    own: f32x4,
    own_similar: f32x4,
    other: f32x4,
    other_similar: f32x4,
}

impl SurfaceCounts {
    /// Counts the lanes' samples that are depths (`valid`, a lane mask), by the masks
    /// `own_surface` and `similar`.
    #[inline]
    fn add(&mut self, valid: f32x4, own_surface: f32x4, similar: f32x4) {
        // A mask's bits and 1.0's: 1.0 where the mask is set, 0.0 elsewhere.
        let one = f32x4::ONE;
        let own = valid & own_surface & one;
        let other = valid & !own_surface & one;
        let similar = similar & one;
        self.own += own;
        self.own_similar += own * similar;
        self.other += other;
        self.other_similar += other * similar;
    }

    /// Whether the guard keeps lane l's p on the surface of its measured depth: false only when
    /// the color says that depth belongs to another surface. With fC, fO the fractions of C and
    /// O that have p's intensity, a misregistered depth edge shows as fC < fO/2: p's depth is
    /// mostly carried by pixels of another color, while the pixels of p's color mostly have
    /// another depth — there eq 4 votes p onto its color's surface. A similar-colored surface
    /// behind an edge has fC ≈ fO: there is no color edge to align to, and p keeps its surface
    /// (ΩD).
    fn keeps_own_surface(&self, l: usize) -> bool {
        // fC ≥ fO / 2, cross-multiplied; with no other surface nothing can pull p away.
        let [own, own_similar, other, other_similar] =
            [self.own, self.own_similar, self.other, self.other_similar]
                .map(|c| c.to_array()[l] as u32);
        other == 0 || 2 * own_similar * other >= other_similar * own
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_is_taken_over_the_similar_intensity_samples_only() {
        // 5×1, k = 4 and no subsampling: the centre sees all five pixels.
        let d1 = Image::from_vec(5, 1, vec![1.0, 1.0, 1.0, 2.0, 2.0]).unwrap();
        let i = Image::from_vec(5, 1, vec![10.0, 10.0, 90.0, 90.0, 90.0]).unwrap();
        for depth_guard in [false, true] {
            // Pixel 2 has the bright color but the dark side's depth: voted onto the bright side,
            // with the guard too (its depth is carried by dark pixels: misregistered).
            assert_eq!(denoise(&d1, &i, depth_guard), &[1.0, 1.0, 2.0, 2.0, 2.0]);
        }
    }

    /// 7×1, k = 4 and no subsampling; uniform color, a two-pixel strip nearer than the rest.
    fn denoise(d1: &DepthImage, i: &Image<f32>, depth_guard: bool) -> Vec<f32> {
        let pass = JointBilateralMedian::new(&DenoiseConfig {
            k: 4,
            depth_guard,
            ..DenoiseConfig::default()
        });
        let mut out = Image::filled(1, 1, 0.0);
        pass.denoise_d2(d1, d1, i, &mut out, &mut Scratch::new())
            .unwrap();
        out.into_vec()
    }

    #[test]
    fn guard_keeps_a_thin_surface_of_similar_color_that_eq4_erodes() {
        let nan = f32::NAN;
        let d1 = Image::from_vec(7, 1, vec![2.0, 2.0, 1.0, 1.0, 2.0, nan, 2.0]).unwrap();
        let i = Image::filled(7, 1, 100.0);
        let paper = denoise(&d1, &i, false);
        // Eq 4 votes the strip away (pixel 2) and leaves depths on neither surface (1.5).
        assert_eq!(&paper[..5], &[2.0, 1.5, 2.0, 1.5, 1.5]);
        let guarded = denoise(&d1, &i, true);
        assert_eq!(&guarded[..5], &[2.0, 2.0, 1.0, 1.0, 2.0]);
        // A hole has no measured depth to guard: eq 4 as the paper has it.
        assert_eq!(paper[5], 2.0);
        assert_eq!(guarded[5], 2.0);
    }

    /// Eq 4 with the guard pixel by pixel, from the module docs' definition: ΩI(p) over the
    /// window clipped to the image, the census, then ΩD(p) unless misregistered.
    fn reference(
        pass: &JointBilateralMedian,
        d1: &DepthImage,
        dc: &DepthImage,
        i: &Image<f32>,
    ) -> Vec<f32> {
        let (w, h) = (d1.width(), d1.height());
        let (z, i, dc) = (d1.as_slice(), i.as_slice(), dc.as_slice());
        let mut out = Vec::new();
        for v in 0..h {
            for u in 0..w {
                let p = d1.index(u, v);
                if pass.keep_holes && !is_depth(z[p]) {
                    out.push(f32::NAN);
                    continue;
                }
                let guard = pass.guard.filter(|_| is_depth(dc[p]));
                let (mut samples, mut census) = (Vec::new(), [0u32; 4]);
                pass.window.for_each(u, v, w, h, |q| {
                    if !is_depth(z[q]) {
                        return;
                    }
                    let similar = (i[q] - i[p]).abs() < pass.lambda_i;
                    if similar {
                        samples.push(z[q]);
                    }
                    if let Some(lambda_d) = guard {
                        let own = (z[q] - dc[p]).abs() < lambda_d;
                        census[2 * usize::from(!own)] += 1;
                        census[2 * usize::from(!own) + 1] += u32::from(similar);
                    }
                });
                let [own, own_similar, other, other_similar] = census;
                let keeps = other == 0 || 2 * own_similar * other >= other_similar * own;
                if let Some(lambda_d) = guard.filter(|_| keeps) {
                    samples.retain(|z_q| (z_q - dc[p]).abs() < lambda_d);
                }
                out.push(crate::median::median(&mut samples).unwrap_or(f32::NAN));
            }
        }
        out
    }

    #[test]
    fn lane_groups_compute_the_per_pixel_definition_bit_for_bit() {
        // 37×23 (not a whole number of lane groups): two surfaces, misregistered against the
        // color edge, noise, holes in D′ and Dc, and a border hole.
        let (w, h) = (37, 23);
        let noise = |u: u32, v: u32| ((u * 7919 + v * 104_729) % 97) as f32 * 4e-4;
        let dc = Image::from_fn(w, h, |u, v| match (u, v) {
            (0, _) | (5, 5) | (20..=22, 10..=12) => f32::NAN,
            (u, _) if u < 14 => 1.0 + noise(u, v),
            _ => 1.6 + noise(u, v),
        });
        let d1 = Image::from_fn(w, h, |u, v| match (u, v) {
            (9..=10, 3..=8) => f32::NAN,
            _ => *dc.get(u, v),
        });
        let i = Image::from_fn(
            w,
            h,
            |u, v| if u < 12 { 40.0 } else { 90.0 } + (u * v % 5) as f32,
        );
        let default = DenoiseConfig::default();
        // The unrolled 25-sample network, a runtime one (7×7), and the per-lane fallback (9×9).
        let configs = [
            default,
            crate::DepthFilterConfig::paper_exact().denoise,
            DenoiseConfig {
                k: 6,
                subsample: 0,
                ..default
            },
            DenoiseConfig {
                subsample: 0,
                ..default
            },
        ];
        for config in configs {
            for keep_holes in [false, true] {
                let pass = JointBilateralMedian::new(&config).keeping_holes(keep_holes);
                let mut out = Image::filled(1, 1, 0.0);
                pass.denoise_d2(&d1, &dc, &i, &mut out, &mut Scratch::new())
                    .unwrap();
                let want = reference(&pass, &d1, &dc, &i);
                for (k, (a, b)) in out.as_slice().iter().zip(&want).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "pixel {k}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let pass = JointBilateralMedian::new(&DenoiseConfig::default());
        let err = pass
            .denoise_d2(
                &Image::filled(4, 4, 1.0),
                &Image::filled(4, 4, 1.0),
                &Image::filled(4, 5, 0.0),
                &mut Image::filled(4, 4, 0.0),
                &mut Scratch::new(),
            )
            .unwrap_err();
        assert!(
            err.to_string().starts_with("Ic is 4x5 but D′ is 4x4"),
            "{err}"
        );
    }
}
