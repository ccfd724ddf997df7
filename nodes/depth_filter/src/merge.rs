//! D′, the merging pass (Section 4, eqs 1–3): selects per pixel between the sensor depth Dc and the
//! volume's raycast Dv, so that static geometry comes from the smoother volume and geometry the
//! volume has not caught up with (a moving hand) comes from the sensor at once.
use crate::config::MergeConfig;
use crate::error::{same_size, FilterError};
use crate::median::median;
use crate::window::{fit, is_depth, par_rows, Scratch, Window};
use arlight_core::{DepthImage, GBuffer, Image};

/// The D′ pass with its parameters (k, λI, λD).
#[derive(Debug, Clone)]
pub struct DepthMerge {
    window: Window,
    lambda_i: f32,
    lambda_d: f32,
}

impl DepthMerge {
    pub fn new(config: &MergeConfig) -> Self {
        Self {
            window: Window::full(config.k),
            lambda_i: config.lambda_i,
            lambda_d: config.lambda_d,
        }
    }

    /// D′ from `dc` (Dc), `intensity` (Ic as luma 0–255) and `dv` (Dv, already reduced to the
    /// trusted surface by [`trusted_dv`]) into `out` (resized to Dc's size if needed); see
    /// `merge_pixel` for the per-pixel rule. Errors when the images' sizes disagree.
    pub fn merge_d1(
        &self,
        dc: &DepthImage,
        intensity: &Image<f32>,
        dv: &DepthImage,
        out: &mut DepthImage,
        scratch: &mut Scratch,
    ) -> Result<(), FilterError> {
        same_size("Ic", intensity, "Dc", dc)?;
        same_size("Dv", dv, "Dc", dc)?;
        fit(out, dc.width(), dc.height(), f32::NAN);
        par_rows(out, &self.window, scratch, |u, v, support| {
            self.merge_pixel(dc, intensity, dv, (u, v), support)
        });
        Ok(())
    }

    /// D′(p) for p = (u, v):
    /// - Dc(p) valid and |Dc(p) − Dv(p)| < λD: Dv(p), the more trustworthy depth.
    /// - Dc(p) valid, disagreeing with Dv(p) by λD or more, or Dv(p) missing: Dc(p) — the scene
    ///   changed (or the volume has nothing there), so the raw measurement wins.
    /// - Dc(p) missing: the support region ΩI(p) (eq 1) is the pixels q of Ωk(p) with a valid
    ///   Dc(q) and |Ic(p) − Ic(q)| < λI; ΩD(p) ⊆ ΩI(p) (eq 2) those with a valid Dv(q) and
    ///   |Dc(q) − Dv(q)| < λD. If ΩD holds a strict majority of ΩI (2|ΩD| > |ΩI|) and Dv(p) is
    ///   valid, the neighbourhood is static: Dv(p). Otherwise the median of Dc(q) over all of
    ///   ΩI(p): the support region is ΩI, because it is the set that stays on p's side of the
    ///   object boundary; not ΩD, because a minority agreeing with the volume means the volume is
    ///   stale here and the sensor's neighbours are what describes the surface now; and Dc(q),
    ///   not Dv(q), for the same reason.
    /// - Dc(p) missing and ΩI(p) empty (no similar measured neighbour): Dv(p) if valid — a hole
    ///   the sensor cannot see but the volume has — else missing (NaN). So where Dc and Dv are
    ///   both missing, p is filled only from sensor neighbours of similar intensity.
    #[inline]
    fn merge_pixel(
        &self,
        dc: &DepthImage,
        intensity: &Image<f32>,
        dv: &DepthImage,
        (u, v): (u32, u32),
        support: &mut Vec<f32>,
    ) -> f32 {
        let (dc_s, dv_s, i_s) = (dc.as_slice(), dv.as_slice(), intensity.as_slice());
        let p = dc.index(u, v);
        let (dc_p, dv_p) = (dc_s[p], dv_s[p]);
        let dv_valid = is_depth(dv_p);
        if is_depth(dc_p) {
            return if dv_valid && (dc_p - dv_p).abs() < self.lambda_d {
                dv_p
            } else {
                dc_p
            };
        }
        let i_p = i_s[p];
        let mut agreeing = 0usize;
        self.window.for_each(u, v, dc.width(), dc.height(), |q| {
            let dc_q = dc_s[q];
            if is_depth(dc_q) && (i_s[q] - i_p).abs() < self.lambda_i {
                support.push(dc_q);
                let dv_q = dv_s[q];
                if is_depth(dv_q) && (dc_q - dv_q).abs() < self.lambda_d {
                    agreeing += 1;
                }
            }
        });
        if dv_valid && (support.is_empty() || 2 * agreeing > support.len()) {
            return dv_p;
        }
        median(support).unwrap_or(f32::NAN)
    }
}

/// Dv as D′ trusts it, into `out`: the raycast depth where it is a valid depth and, when Gv has
/// weights, where the volume weight is at least `min_weight`; NaN elsewhere. A weakly supported
/// volume surface (seen in too few frames, or the fringe of a surface where the raycast
/// interpolates small weights) thus counts as "Dv missing": Dc wins there, and the pixel is
/// neither used as volume support (ΩD) nor marked Static.
pub fn trusted_dv(gv: &GBuffer, min_weight: f32, out: &mut DepthImage) {
    fit(out, gv.depth.width(), gv.depth.height(), f32::NAN);
    let depth = gv.depth.as_slice();
    let out = out.as_mut_slice();
    match &gv.weights {
        Some(weights) => {
            for ((o, &z), &w) in out.iter_mut().zip(depth).zip(weights.as_slice()) {
                *o = if is_depth(z) && w >= min_weight {
                    z
                } else {
                    f32::NAN
                };
            }
        }
        None => {
            for (o, &z) in out.iter_mut().zip(depth) {
                *o = if is_depth(z) { z } else { f32::NAN };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAN: f32 = f32::NAN;

    fn merge(dc: &[f32], i: &[f32], dv: &[f32], w: u32, k: u32) -> Vec<f32> {
        let h = dc.len() as u32 / w;
        let img = |d: &[f32]| Image::from_vec(w, h, d.to_vec()).unwrap();
        let m = DepthMerge::new(&MergeConfig {
            k,
            ..MergeConfig::default()
        });
        let mut out = Image::filled(1, 1, 0.0);
        m.merge_d1(&img(dc), &img(i), &img(dv), &mut out, &mut Scratch::new())
            .unwrap();
        out.into_vec()
    }

    #[test]
    fn valid_dc_takes_dv_when_they_agree_and_dc_when_the_scene_changed() {
        let out = merge(&[1.00, 1.00, 1.00], &[0.0; 3], &[1.04, 1.20, NAN], 3, 1);
        assert_eq!(out, vec![1.04, 1.00, 1.00]);
    }

    #[test]
    fn hole_takes_dv_when_the_majority_of_the_support_agrees_with_the_volume() {
        // Row: 3 supports agree (|Dc − Dv| = 1 cm), 1 does not; centre pixel is a hole.
        let dc = [2.01, 2.01, NAN, 2.01, 1.50];
        let dv = [2.00, 2.00, 2.00, 2.00, 2.00];
        let out = merge(&dc, &[50.0; 5], &dv, 5, 4);
        assert_eq!(out[2], 2.00);
    }

    #[test]
    fn hole_takes_the_median_of_the_support_when_the_volume_is_stale() {
        // The volume still has the background at 2 m; the sensor sees a paddle at ~1 m.
        let dc = [1.00, 1.02, NAN, 1.04, 1.06];
        let out = merge(&dc, &[50.0; 5], &[2.0; 5], 5, 4);
        // Even count: mean of the two middle values 1.02 and 1.04.
        assert!((out[2] - 1.03).abs() < 1e-6, "{}", out[2]);
    }

    #[test]
    fn support_does_not_cross_an_intensity_edge() {
        // Left of the hole is dark (box at 1 m), right is bright (wall at 2 m).
        let dc = [1.0, 1.0, NAN, 2.0, 2.0];
        let i = [20.0, 20.0, 200.0, 200.0, 200.0];
        let out = merge(&dc, &i, &[NAN; 5], 5, 4);
        assert_eq!(out[2], 2.0);
        // λI is strict: a difference of exactly 7 is not similar.
        let out = merge(&[1.0, NAN], &[10.0, 17.0], &[NAN; 2], 2, 2);
        assert!(out[1].is_nan());
    }

    #[test]
    fn hole_without_support_takes_dv_or_stays_missing() {
        let out = merge(&[NAN, NAN], &[0.0, 100.0], &[1.5, NAN], 2, 2);
        assert_eq!(out[0], 1.5);
        assert!(out[1].is_nan());
    }

    #[test]
    fn garbage_depths_are_missing_not_propagated() {
        let dc = [f32::INFINITY, -1.0, 0.0];
        let out = merge(&dc, &[0.0; 3], &[NAN, f32::NEG_INFINITY, NAN], 3, 2);
        assert!(out.iter().all(|z| z.is_nan()), "{out:?}");
    }

    #[test]
    fn mismatched_sizes_are_an_error_naming_both() {
        let m = DepthMerge::new(&MergeConfig::default());
        let err = m
            .merge_d1(
                &Image::filled(4, 3, 1.0),
                &Image::filled(4, 3, 0.0),
                &Image::filled(2, 3, 1.0),
                &mut Image::filled(4, 3, 0.0),
                &mut Scratch::new(),
            )
            .unwrap_err();
        assert_eq!(
            err.to_string().split(':').next(),
            Some("Dv is 2x3 but Dc is 4x3")
        );
    }
}
