//! D′, the merging pass (Section 4, eqs 1–3): selects per pixel between the sensor depth Dc and the
//! volume's raycast Dv, so that static geometry comes from the smoother volume and geometry the
//! volume has not caught up with (a moving hand) comes from the sensor at once.
//!
//! **Trusted fill (our addition, `merge.trusted_fill`, on by default; off it is eqs 1–3
//! exactly).** Eqs 1–3 give every hole with any similar-intensity neighbour a depth: Dv(p) when
//! most of ΩI(p) (eq 1) agrees with the volume (ΩD, eq 2), else the median of ΩI. That median is
//! an extrapolation when the support lies on one side of p (a projector shadow beside a nearer
//! object, the floor beyond the sensor's range), spans a depth discontinuity (similar grey on both
//! sides) or is one or two pixels deciding a "majority"; and Dv(p) is wrong where the volume's
//! surface bleeds past a silhouette over the shadow behind it. A wrong depth is worse than none:
//! the light fit skips a pixel without depth but takes a filled one at its word. So the trusted
//! fill keeps eqs 1–3's order but gives a depth only where it is supported, else leaves the hole:
//!
//! - fewer than [`MIN_SUPPORT`] pixels in ΩI(p): missing (no evidence either way);
//! - the majority of ΩI agrees with the volume (2|ΩD| > |ΩI|, the static case): Dv(p) if valid
//!   and either the pixels of ΩI on Dv(p)'s surface (|Dc(q) − Dv(p)| < λD) surround p
//!   ([`SIDE_SHARE`]) or no measured pixel of Ωk(p) lies farther than Dv(p) by λD (so p cannot be in
//!   the shadow of the surface Dv(p) extends); missing otherwise — also where Dv(p) is missing,
//!   because the ray at p then crossed no surface the volume has for its neighbours;
//! - otherwise (the volume is stale or has nothing here): the median of ΩI if ΩI surrounds p and
//!   is one surface (its sorted depths have no gap of λD or more, [`one_surface`]); else missing.
//!
//! "Surrounds" is a four-sides test rather than a centroid near p, so a hole two pixels inside a
//! small object's edge (the paddle of `tests/fig3.rs`) still takes the object's depth. D″ (eq 4)
//! then leaves the holes D′ leaves ([`crate::denoise`]). The errors of both fills against the truth
//! are measured by `tests/filled_holes.rs` (docs/results.md, `arlight eval --suite default`).
use crate::config::MergeConfig;
use crate::error::{same_size, FilterError};
use crate::median::median;
use crate::window::{fit, is_depth, par_rows, Scratch, Window};
use arlight_core::{DepthImage, GBuffer, Image};
use std::cmp::Ordering;

/// The trusted fill's least support |ΩI(p)| for a hole to be filled (of the 441 pixels of the
/// paper's 21×21 window).
pub const MIN_SUPPORT: u32 = 10;
/// The trusted fill's "surrounds p": at least 1/SIDE_SHARE of the pixels supporting a depth lie
/// left of p, as many right, above and below; fewer on a side means they lie on one side of p,
/// and their depth is an extrapolation (a shadow beside a nearer object, the floor beyond the
/// sensor's range). 1/16 still lets a hole two pixels inside a small object's edge take the
/// object's depth.
pub const SIDE_SHARE: i32 = 16;

/// The D′ pass with its parameters (k, λI, λD, the trusted fill).
#[derive(Debug, Clone)]
pub struct DepthMerge {
    window: Window,
    lambda_i: f32,
    lambda_d: f32,
    trusted_fill: bool,
}

/// A pixel set's size and how many of it lie left of, right of, above and below p: integers, so
/// the CPU and the WGSL twin decide [`balanced`] exactly alike.
#[derive(Debug, Default, Clone, Copy)]
struct Spread {
    n: i32,
    sides: [i32; 4],
}

impl Spread {
    /// Adds one row of the window: `left` pixels left of p's column, `centre` in it and `right`
    /// right of it, the row lying above p, through it or below it as `row` says (`Less`: above).
    #[inline]
    fn add_row(&mut self, row: Ordering, [left, centre, right]: [i32; 3]) {
        let n = left + centre + right;
        self.n += n;
        self.sides[0] += left;
        self.sides[1] += right;
        self.sides[2] += if row == Ordering::Less { n } else { 0 };
        self.sides[3] += if row == Ordering::Greater { n } else { 0 };
    }
}

/// Whether a pixel set surrounds p: non-empty, with at least 1/[`SIDE_SHARE`] of it on each of
/// p's four sides.
#[inline]
fn balanced(s: Spread) -> bool {
    s.n > 0 && s.sides.iter().all(|&c| c * SIDE_SHARE >= s.n)
}

/// Whether `depths` are one surface: sorted, no two consecutive ones λD or more apart (a slanted
/// surface has a wide range but no gap; a depth discontinuity is a gap). Computed without sorting
/// as the WGSL twin does: the reach from the nearest depth, extended by every depth less than λD
/// beyond it, must get to the farthest.
pub fn one_surface(depths: &[f32], lambda_d: f32) -> bool {
    let Some(&first) = depths.first() else {
        return false;
    };
    let (mut reach, mut far) = (first, first);
    for &z in depths {
        reach = reach.min(z);
        far = far.max(z);
    }
    loop {
        let mut next = reach;
        for &z in depths {
            if z > next && z - reach < lambda_d {
                next = z;
            }
        }
        if next == reach {
            return reach == far;
        }
        reach = next;
    }
}

impl DepthMerge {
    pub fn new(config: &MergeConfig) -> Self {
        Self {
            window: Window::full(config.k),
            lambda_i: config.lambda_i,
            lambda_d: config.lambda_d,
            trusted_fill: config.trusted_fill,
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
        let measured = self
            .trusted_fill
            .then(|| MeasuredCounts::new(dc, self.window.radius()));
        par_rows(out, &self.window, scratch, |u, v, support| {
            // The trusted fill leaves a hole with fewer than MIN_SUPPORT measured pixels in its
            // window unfilled: |ΩI(p)| cannot reach MIN_SUPPORT, so its window is not visited.
            let unsupported = |m: &MeasuredCounts| m.around(u, v) < MIN_SUPPORT;
            if measured.as_ref().is_some_and(unsupported) && !is_depth(*dc.get(u, v)) {
                return f32::NAN;
            }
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
    ///
    /// With `trusted_fill`, holes follow the module docs' rule instead (measured pixels as above).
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
        if self.trusted_fill {
            return self.trusted_hole(dc, intensity, dv, (u, v), support);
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

    /// D′(p) of a hole p = (u, v) under the trusted fill (module docs). The window is walked a
    /// row segment at a time ([`RowCensus`]): left of p's column, in it, right of it; so the
    /// side of every pixel is its segment's and its row's, and the counts are branch-free sums.
    /// ΩI's depths are gathered, in the window's row-major order, only when the median needs them.
    #[inline]
    fn trusted_hole(
        &self,
        dc: &DepthImage,
        intensity: &Image<f32>,
        dv: &DepthImage,
        (u, v): (u32, u32),
        support: &mut Vec<f32>,
    ) -> f32 {
        let (dc_s, dv_s, i_s) = (dc.as_slice(), dv.as_slice(), intensity.as_slice());
        let p = dc.index(u, v);
        debug_assert!(!is_depth(dc_s[p]), "trusted_hole is for holes");
        let (dv_p, i_p) = (dv_s[p], i_s[p]);
        let dv_valid = is_depth(dv_p);
        let (width, height) = (dc.width() as usize, dc.height() as usize);
        let (u, v, r) = (u as usize, v as usize, self.window.radius());
        let (x0, x1) = (u.saturating_sub(r), (u + r + 1).min(width));
        let rows = v.saturating_sub(r)..(v + r + 1).min(height);
        let census = |from: usize, to: usize| {
            RowCensus::of(
                &dc_s[from..to],
                &dv_s[from..to],
                &i_s[from..to],
                (dv_p, i_p),
                (self.lambda_i, self.lambda_d),
            )
        };
        let (mut agreeing, mut all, mut on_dv) = (0u32, Spread::default(), Spread::default());
        let mut farther = false;
        for y in rows.clone() {
            let row = y * width;
            let [left, centre, right] =
                [(x0, u), (u, u + 1), (u + 1, x1)].map(|(from, to)| census(row + from, row + to));
            let row = y.cmp(&v);
            all.add_row(row, [left.similar, centre.similar, right.similar]);
            on_dv.add_row(row, [left.on_dv, centre.on_dv, right.on_dv]);
            agreeing += left.agreeing + centre.agreeing + right.agreeing;
            farther |= left.farther | centre.farther | right.farther;
        }
        if (all.n as u32) < MIN_SUPPORT {
            return f32::NAN;
        }
        if 2 * agreeing > all.n as u32 {
            return if dv_valid && (balanced(on_dv) || !farther) {
                dv_p
            } else {
                f32::NAN
            };
        }
        if !balanced(all) {
            return f32::NAN;
        }
        for y in rows {
            let row = y * width;
            let (dc_row, i_row) = (&dc_s[row + x0..row + x1], &i_s[row + x0..row + x1]);
            support.extend(
                dc_row
                    .iter()
                    .zip(i_row)
                    .filter(|&(&z, &i)| is_depth(z) && (i - i_p).abs() < self.lambda_i)
                    .map(|(&z, _)| z),
            );
        }
        if !one_surface(support, self.lambda_d) {
            return f32::NAN;
        }
        median(support).unwrap_or(f32::NAN)
    }
}

/// The trusted fill's counts over one row segment of a hole p's window, with the tests of the
/// module docs as masks summed without a branch (so the loop vectorises).
#[derive(Debug, Clone, Copy)]
struct RowCensus {
    /// Pixels of ΩI(p): measured, and |Ic(q) − Ic(p)| < λI.
    similar: i32,
    /// Those on Dv(p)'s surface, |Dc(q) − Dv(p)| < λD (none when Dv(p) is missing).
    on_dv: i32,
    /// Those of ΩD(p) (eq 2): a valid Dv(q) with |Dc(q) − Dv(q)| < λD.
    agreeing: u32,
    /// Whether a measured pixel lies farther than Dv(p) by λD or more.
    farther: bool,
}

impl RowCensus {
    #[inline]
    fn of(
        dc: &[f32],
        dv: &[f32],
        intensity: &[f32],
        (dv_p, i_p): (f32, f32),
        (lambda_i, lambda_d): (f32, f32),
    ) -> Self {
        let dv_valid = is_depth(dv_p);
        let (mut similar, mut on_dv, mut agreeing, mut farther) = (0i32, 0i32, 0u32, false);
        for ((&dc_q, &dv_q), &i_q) in dc.iter().zip(dv).zip(intensity) {
            let valid = is_depth(dc_q);
            farther |= valid & dv_valid & (dc_q - dv_p >= lambda_d);
            let in_support = valid & ((i_q - i_p).abs() < lambda_i);
            similar += i32::from(in_support);
            on_dv += i32::from(in_support & dv_valid & ((dc_q - dv_p).abs() < lambda_d));
            agreeing += u32::from(in_support & is_depth(dv_q) & ((dc_q - dv_q).abs() < lambda_d));
        }
        Self {
            similar,
            on_dv,
            agreeing,
            farther,
        }
    }
}

/// How many of Dc's pixels in the window of radius r around each pixel are measured (clipped to
/// the image, as Ωk(p) is), from a summed-area table: an upper bound on |ΩI(p)|, read in four
/// lookups instead of a walk over the (2r + 1)² window. On the demo's Kinect-noise desk 40 % of
/// Dc's pixels are holes, and nine in ten of those have fewer than [`MIN_SUPPORT`] measured pixels
/// in the 21×21 window.
struct MeasuredCounts {
    width: usize,
    height: usize,
    radius: usize,
    /// (width + 1) × (height + 1): entry (x, y) counts the measured pixels left of x and above y.
    table: Vec<u32>,
}

impl MeasuredCounts {
    fn new(dc: &DepthImage, radius: usize) -> Self {
        let (width, height) = (dc.width() as usize, dc.height() as usize);
        let stride = width + 1;
        let mut table = vec![0u32; stride * (height + 1)];
        for (y, row) in dc.as_slice().chunks(width.max(1)).enumerate() {
            let mut in_row = 0;
            for (x, &z) in row.iter().enumerate() {
                in_row += u32::from(is_depth(z));
                table[(y + 1) * stride + x + 1] = table[y * stride + x + 1] + in_row;
            }
        }
        Self {
            width,
            height,
            radius,
            table,
        }
    }

    /// The measured pixels of the window around (u, v).
    #[inline]
    fn around(&self, u: u32, v: u32) -> u32 {
        let (u, v) = (u as usize, v as usize);
        let (x0, x1) = (
            u.saturating_sub(self.radius),
            (u + self.radius + 1).min(self.width),
        );
        let (y0, y1) = (
            v.saturating_sub(self.radius),
            (v + self.radius + 1).min(self.height),
        );
        let at = |x: usize, y: usize| self.table[y * (self.width + 1) + x];
        at(x1, y1) + at(x0, y0) - at(x0, y1) - at(x1, y0)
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
mod tests;
