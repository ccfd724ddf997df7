//! Per-pixel quantities (Rd, R′d, Ri) evaluated at every pixel (`full`) or on the 4×4 grid of
//! OursFast and brought back to full resolution (`fast`, Section 5.1: "in the differential
//! rendering step we use bicubic interpolation … for up-sampling").
//!
//! The upsampling is bicubic (Keys' kernel, a = −0.5, 4×4 taps) and joint: only grid samples of
//! the same surface class as the pixel (real, or the same virtual object) take part, renormalised
//! over the taps that do, so a virtual object's shading does not bleed into the real floor around
//! it nor the floor's into the object. A pixel whose same-class taps carry less than half the
//! kernel's weight (a thin part, a silhouette) is evaluated exactly instead. The paper's
//! additional Gauss filter (radius 8) is not applied: with the joint weights the bicubic result
//! shows no grid pattern (tests/shadow.rs measures full vs fast: mean 0.07 luma levels over the frame, 0.85 over the shadow).
use arlight_core::Image;
use arlight_illumination::TransferMode;

/// Class of a pixel without a surface (nothing is evaluated there).
pub const NO_SURFACE: u16 = u16::MAX - 1;

/// Averaging of chosen channels over lattice neighbours before upsampling (see
/// [`evaluate_smoothed`]).
#[derive(Debug, Clone)]
pub struct Smooth<'a> {
    /// Depth of every pixel: neighbours more than [`SMOOTH_DEPTH`] apart (relative) are not mixed.
    pub depth: &'a Image<f32>,
    /// The channels averaged (the others pass unchanged).
    pub channels: std::ops::Range<usize>,
}

/// Relative depth difference beyond which two lattice neighbours are different surfaces.
pub const SMOOTH_DEPTH: f32 = 0.05;

/// Evaluates `f(u, v, block)` per `mode` over a `class`-sized image; NaN where the class is
/// [`NO_SURFACE`] or `f` gives `None`. `block` is the displacement block of the illumination
/// stage's transfer (the pixel in `full`, the grid cell in `fast`).
pub fn evaluate<const C: usize, F>(mode: TransferMode, class: &Image<u16>, f: F) -> Image<[f32; C]>
where
    F: Fn(u32, u32, (u32, u32)) -> Option<[f32; C]> + Sync,
{
    evaluate_smoothed(mode, class, None, f)
}

/// [`evaluate`], with `smooth`'s channels averaged over the [1 2 1]² tent of lattice neighbours
/// (pixels in `full`, grid cells in `fast`) of the same class and depth before upsampling. The
/// transfer's displacements repeat over 2×2 blocks (Section 5.1: "random offsets for an area of
/// 2 × 2 pixels"); the tent gives each of the four displacement sets a quarter of the weight, so
/// a quantity whose samples hit an occluder in some sets and not in others (a virtual object's
/// shadow and bounce) comes out as their mean instead of a 2×2 stipple.
pub fn evaluate_smoothed<const C: usize, F>(
    mode: TransferMode,
    class: &Image<u16>,
    smooth: Option<Smooth>,
    f: F,
) -> Image<[f32; C]>
where
    F: Fn(u32, u32, (u32, u32)) -> Option<[f32; C]> + Sync,
{
    let (w, h) = (class.width(), class.height());
    let nan = [f32::NAN; C];
    let mut out = Image::filled(w, h, nan);
    if w == 0 || h == 0 {
        return out;
    }
    let at = |u: u32, v: u32, block| {
        if *class.get(u, v) == NO_SURFACE {
            nan
        } else {
            f(u, v, block).unwrap_or(nan)
        }
    };
    if mode == TransferMode::Full {
        out.par_update(|u, v, x| *x = at(u, v, (u, v)));
        if let Some(sm) = smooth {
            out = tent(&out, class, sm.depth, &sm.channels);
        }
        return out;
    }
    let (gw, gh) = mode.grid_size(w, h);
    let mut grid = Image::filled(gw, gh, nan);
    grid.par_update(|i, j, x| {
        let (u, v) = mode.grid_pixel(i, j, w, h);
        *x = at(u, v, (i, j));
    });
    let grid_class = Image::from_fn(gw, gh, |i, j| {
        let (u, v) = mode.grid_pixel(i, j, w, h);
        *class.get(u, v)
    });
    if let Some(sm) = smooth {
        let grid_depth = Image::from_fn(gw, gh, |i, j| {
            let (u, v) = mode.grid_pixel(i, j, w, h);
            *sm.depth.get(u, v)
        });
        grid = tent(&grid, &grid_class, &grid_depth, &sm.channels);
    }
    let stride = mode.stride() as f32;
    let (cu, cv) = mode.grid_pixel(0, 0, w, h);
    out.par_update(|u, v, x| {
        let c = *class.get(u, v);
        if c == NO_SURFACE {
            return;
        }
        let gx = (u as f32 - cu as f32) / stride;
        let gy = (v as f32 - cv as f32) / stride;
        *x = bicubic(&grid, &grid_class, c, gx, gy).unwrap_or_else(|| at(u, v, (u, v)));
    });
    out
}

/// `values` with `channels` replaced by their [1 2 1]² average over the 3×3 neighbours of the
/// same class, finite value and depth within [`SMOOTH_DEPTH`] (relative).
fn tent<const C: usize>(
    values: &Image<[f32; C]>,
    class: &Image<u16>,
    depth: &Image<f32>,
    channels: &std::ops::Range<usize>,
) -> Image<[f32; C]> {
    const W: [f32; 3] = [1.0, 2.0, 1.0];
    let mut out = values.clone();
    out.par_update(|u, v, x| {
        let (c, z) = (*class.get(u, v), *depth.get(u, v));
        if c == NO_SURFACE || !x.iter().all(|a| a.is_finite()) {
            return;
        }
        let mut sum = [0.0f32; C];
        let mut weight = 0.0;
        for (dv, wv) in W.iter().enumerate() {
            for (du, wu) in W.iter().enumerate() {
                let (uu, vv) = (u as i64 + du as i64 - 1, v as i64 + dv as i64 - 1);
                let (Some(&cq), Some(&zq), Some(q)) = (
                    class.get_checked(uu, vv),
                    depth.get_checked(uu, vv),
                    values.get_checked(uu, vv),
                ) else {
                    continue;
                };
                if cq != c || !q.iter().all(|a| a.is_finite()) || (zq - z).abs() > SMOOTH_DEPTH * z
                {
                    continue;
                }
                let w = wu * wv;
                weight += w;
                for k in channels.clone() {
                    sum[k] += w * q[k];
                }
            }
        }
        for k in channels.clone() {
            x[k] = sum[k] / weight;
        }
    });
    out
}

/// Keys' cubic convolution kernel with a = −0.5 (Catmull–Rom).
#[inline]
fn keys(x: f32) -> f32 {
    let a = -0.5;
    let x = x.abs();
    if x <= 1.0 {
        (a + 2.0) * x * x * x - (a + 3.0) * x * x + 1.0
    } else if x < 2.0 {
        a * x * x * x - 5.0 * a * x * x + 8.0 * a * x - 4.0 * a
    } else {
        0.0
    }
}

/// The joint bicubic value at grid coordinates (gx, gy) over the taps of class `c`; `None`
/// when those taps carry less than half the kernel weight.
fn bicubic<const C: usize>(
    grid: &Image<[f32; C]>,
    class: &Image<u16>,
    c: u16,
    gx: f32,
    gy: f32,
) -> Option<[f32; C]> {
    let (x0, y0) = (gx.floor(), gy.floor());
    let (tx, ty) = (gx - x0, gy - y0);
    let wx = [keys(tx + 1.0), keys(tx), keys(1.0 - tx), keys(2.0 - tx)];
    let wy = [keys(ty + 1.0), keys(ty), keys(1.0 - ty), keys(2.0 - ty)];
    let mut sum = [0.0f32; C];
    let mut weight = 0.0f32;
    for (dy, wy) in wy.iter().enumerate() {
        for (dx, wx) in wx.iter().enumerate() {
            let i = (x0 as i64 + dx as i64 - 1).clamp(0, grid.width() as i64 - 1);
            let j = (y0 as i64 + dy as i64 - 1).clamp(0, grid.height() as i64 - 1);
            let (i, j) = (i as u32, j as u32);
            let value = grid.get(i, j);
            if *class.get(i, j) != c || value.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let w = wx * wy;
            weight += w;
            for (s, x) in sum.iter_mut().zip(value) {
                *s += w * x;
            }
        }
    }
    (weight >= 0.5).then(|| sum.map(|s| s / weight))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_interpolates_and_sums_to_one() {
        assert_eq!(keys(0.0), 1.0);
        assert_eq!(keys(1.0), 0.0);
        assert_eq!(keys(2.0), 0.0);
        for t in [0.1f32, 0.37, 0.5, 0.9] {
            let s = keys(t + 1.0) + keys(t) + keys(1.0 - t) + keys(2.0 - t);
            assert!((s - 1.0).abs() < 1e-5, "{t}: {s}");
        }
    }

    #[test]
    fn fast_reproduces_a_smooth_field_and_respects_classes() {
        let (w, h) = (64, 48);
        let mut class = Image::filled(w, h, 0u16);
        for v in 0..h {
            for u in 40..w {
                class.set(u, v, 1);
            }
        }
        class.set(0, 0, NO_SURFACE);
        let smooth = |u: u32, v: u32| 0.3 + 0.01 * u as f32 + 0.0001 * (v as f32).powi(2);
        let f = |u: u32, v: u32, _| {
            let k = *class.get(u, v);
            Some([if k == 1 { 5.0 } else { smooth(u, v) }])
        };
        let full = evaluate(TransferMode::Full, &class, f);
        let fast = evaluate(TransferMode::Fast, &class, f);
        assert!(full.get(0, 0)[0].is_nan() && fast.get(0, 0)[0].is_nan());
        for v in 0..h {
            for u in 0..w {
                let (a, b) = (full.get(u, v)[0], fast.get(u, v)[0]);
                // At the image border and beside the class edge the taps are one-sided and
                // extrapolate by up to half a cell (≤ 0.02 per axis here): within 0.04.
                if a.is_finite() {
                    assert!((a - b).abs() < 0.04, "({u}, {v}): {a} vs {b}");
                }
            }
        }
    }
}
