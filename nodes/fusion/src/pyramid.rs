//! The tracking input (KinectFusion Section 3.2, "surface measurement"): the depth frame
//! bilateral-filtered, then halved twice into a 3-level pyramid, each level with its camera-frame
//! points and normals. ICP runs coarse to fine over it.
use crate::config::{BilateralConfig, DepthRange};
use arlight_core::{DepthImage, Image, Intrinsics};
use glam::Vec3;
use rayon::prelude::*;
use tracing::info_span;
use wide::{f32x8, CmpEq};

/// Pyramid levels (level 0 is the full-size frame; each next level halves the size).
pub const LEVELS: usize = 3;

/// A pixel's depth that tracking uses: finite and within the sensor's range.
#[inline]
fn usable(z: f32, range: &DepthRange) -> bool {
    z.is_finite() && z >= range.min && z <= range.max
}

/// One level of the pyramid.
#[derive(Debug, Clone)]
pub struct PyramidLevel {
    /// The camera at this level ([`Intrinsics::downsampled`]).
    pub intrinsics: Intrinsics,
    /// Filtered depth, NaN = none.
    pub depth: DepthImage,
    /// Camera-frame points, NaN where there is no depth.
    pub points: Image<Vec3>,
    /// Unit camera-frame normals facing the camera, NaN where a neighbour is missing or across a
    /// depth edge.
    pub normals: Image<Vec3>,
}

/// The 3-level depth pyramid of one frame.
#[derive(Debug, Clone)]
pub struct DepthPyramid {
    levels: Vec<PyramidLevel>,
}

impl DepthPyramid {
    /// Filters `depth` (seen by `intrinsics`, same size) with `bilateral` and builds the levels;
    /// depths outside `range` are dropped first.
    pub fn new(
        depth: &DepthImage,
        intrinsics: &Intrinsics,
        bilateral: &BilateralConfig,
        range: &DepthRange,
    ) -> Self {
        let _span = info_span!("depth_pyramid").entered();
        let clipped = depth.par_map(|&z| if usable(z, range) { z } else { f32::NAN });
        let max_step = 3.0 * bilateral.sigma_depth;
        let mut current = bilateral_filter(&clipped, bilateral);
        let mut levels = Vec::with_capacity(LEVELS);
        for level in 0..LEVELS {
            let k = intrinsics.downsampled(level as u32);
            let next = (level + 1 < LEVELS).then(|| half_size(&current, max_step));
            let (points, normals) = points_and_normals(&current, &k, max_step);
            levels.push(PyramidLevel {
                intrinsics: k,
                depth: current,
                points,
                normals,
            });
            match next {
                Some(n) => current = n,
                None => break,
            }
        }
        Self { levels }
    }

    /// Level `l` (0 = full size).
    pub fn level(&self, l: usize) -> &PyramidLevel {
        &self.levels[l]
    }

    /// Pixels with a point and a normal at level 0 (the denominator of the inlier ratio).
    pub fn valid_pixels(&self) -> usize {
        self.levels[0]
            .normals
            .as_slice()
            .iter()
            .filter(|n| n.is_finite())
            .count()
    }
}

/// The edge-preserving bilateral filter (Tomasi and Manduchi; KinectFusion eq 2): a weighted mean
/// of valid neighbours within `radius`, weighted by exp(−Δpx²/2σs² − Δz²/2σd²). Missing pixels
/// stay missing (no hole filling: ICP must not match invented surface).
///
/// Branch-free over the window and [`LANES`] pixels of a row at a time: the image is copied into
/// a frame `radius` pixels wide (and right-padded to whole lanes) whose missing pixels are
/// [`MISSING`], whose range weight is exactly 0, so every tap of every pixel runs the same
/// arithmetic and the border needs no clipping. A missing tap adds +0 to both sums, so the result
/// is bit for bit that of skipping it; each lane sums its taps in the window's row-major order,
/// as one pixel alone would.
pub fn bilateral_filter(depth: &DepthImage, config: &BilateralConfig) -> DepthImage {
    let (w, h) = (depth.width() as usize, depth.height() as usize);
    if config.radius == 0 || w == 0 {
        return depth.clone();
    }
    let r = config.radius as usize;
    let side = 2 * r + 1;
    let inv_s = 1.0 / (2.0 * config.sigma_space * config.sigma_space);
    // The window's spatial weights, row-major.
    let spatial: Vec<f32x8> = (0..side * side)
        .map(|i| {
            let (du, dv) = ((i % side).abs_diff(r), (i / side).abs_diff(r));
            f32x8::splat((-((du * du + dv * dv) as f32) * inv_s).exp())
        })
        .collect();
    let range = RangeKernel::new(config.sigma_depth);
    let pw = w.next_multiple_of(LANES) + 2 * r;
    let mut framed = vec![MISSING; pw * (h + 2 * r)];
    for (dst, src) in framed
        .chunks_exact_mut(pw)
        .skip(r)
        .zip(depth.as_slice().chunks_exact(w))
    {
        for (d, &z) in dst[r..r + w].iter_mut().zip(src) {
            if z.is_finite() {
                *d = z;
            }
        }
    }
    let lanes = |i: usize| f32x8::from(<[f32; LANES]>::try_from(&framed[i..i + LANES]).unwrap());
    let mut out = Image::filled(w as u32, h as u32, f32::NAN);
    out.as_mut_slice()
        .par_chunks_mut(w)
        .enumerate()
        .for_each(|(v, row)| {
            for (chunk, u) in row.chunks_mut(LANES).zip((0..).step_by(LANES)) {
                let z0 = lanes((v + r) * pw + u + r);
                let (mut sum, mut norm) = (f32x8::ZERO, f32x8::ZERO);
                for (dv, ks) in spatial.chunks_exact(side).enumerate() {
                    let tap = (v + dv) * pw + u;
                    for (du, &s) in ks.iter().enumerate() {
                        let z = lanes(tap + du);
                        let k = s * range.weight(z - z0);
                        sum += k * z;
                        norm += k;
                    }
                }
                let mean = z0
                    .cmp_eq(f32x8::splat(MISSING))
                    .blend(f32x8::splat(f32::NAN), sum / norm);
                chunk.copy_from_slice(&mean.to_array()[..chunk.len()]);
            }
        });
    out
}

/// Pixels of a row [`bilateral_filter`] filters at once.
const LANES: usize = 8;

/// A missing depth inside [`bilateral_filter`]: finite, so that a tap's k·z is 0·MISSING = 0, and
/// so far from any depth that its range weight is 0.
const MISSING: f32 = f32::MAX;

/// The bilateral filter's range weight exp(−Δz²/2σd²) of [`LANES`] taps, on the lanes: wide's
/// polynomial exp (within 2·10⁻⁷ of the exact weight) costs a few vector operations per tap,
/// where a scalar exp per pixel and tap, or a table looked up lane by lane, was most of the
/// pyramid's time. Beyond 13σd the exponent's argument is below −87 and the weight is exactly 0,
/// as it is for an infinite |Δz|.
struct RangeKernel {
    /// −1/2σd², per metre².
    scale: f32x8,
}

impl RangeKernel {
    fn new(sigma_depth: f32) -> Self {
        Self {
            scale: f32x8::splat(-0.5 / (sigma_depth * sigma_depth)),
        }
    }

    #[inline]
    fn weight(&self, dz: f32x8) -> f32x8 {
        (dz * dz * self.scale).exp()
    }
}

/// Halves a depth image for the next pyramid level (KinectFusion's block average): each output
/// pixel is the mean of its 2×2 block when all four have depth within `max_step` of each other,
/// missing otherwise — a block straddling an edge or a hole becomes a hole, not a flying pixel.
/// Matches [`Intrinsics::downsampled`]'s pixel-centre convention.
pub fn half_size(depth: &DepthImage, max_step: f32) -> DepthImage {
    let (w, h) = ((depth.width() / 2).max(1), (depth.height() / 2).max(1));
    Image::par_from_fn(w, h, |u, v| {
        let block = [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(du, dv)| {
            depth
                .get_checked((2 * u + du) as i64, (2 * v + dv) as i64)
                .copied()
                .unwrap_or(f32::NAN)
        });
        let (lo, hi) = block
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &z| {
                (lo.min(z), hi.max(z))
            });
        if block.iter().all(|z| z.is_finite()) && hi - lo <= max_step {
            block.iter().sum::<f32>() / 4.0
        } else {
            f32::NAN
        }
    })
}

/// Camera-frame points of `depth` and their normals by central differences,
/// n = normalize((X(v+1) − X(v−1)) × (X(u+1) − X(u−1))), which faces the camera. A normal needs
/// all four neighbours, each within `max_step` in depth of the centre: no normals across edges.
///
/// Row by row on slices: the points reuse each column's (u − cx)/fx and the row's (v − cy)/fy
/// ([`Intrinsics::unproject`]'s arithmetic, so the same bits), and the normals read their
/// neighbours from the rows above and below; the border rows and columns lack one and have none.
pub fn points_and_normals(
    depth: &DepthImage,
    intrinsics: &Intrinsics,
    max_step: f32,
) -> (Image<Vec3>, Image<Vec3>) {
    let (w, h) = (depth.width(), depth.height());
    let nan = Vec3::splat(f32::NAN);
    let mut points = Image::filled(w, h, nan);
    let mut normals = Image::filled(w, h, nan);
    if w == 0 {
        return (points, normals);
    }
    let k = intrinsics;
    let columns: Vec<f32> = (0..w).map(|u| (u as f32 - k.cx) / k.fx).collect();
    points
        .as_mut_slice()
        .par_chunks_mut(w as usize)
        .zip(depth.as_slice().par_chunks(w as usize))
        .enumerate()
        .for_each(|(v, (row, zs))| {
            let y = (v as f32 - k.cy) / k.fy;
            for ((p, &z), &x) in row.iter_mut().zip(zs).zip(&columns) {
                if z.is_finite() {
                    *p = Vec3::new(x * z, y * z, z);
                }
            }
        });
    let w = w as usize;
    let all = points.as_slice();
    normals
        .as_mut_slice()
        .par_chunks_mut(w)
        .enumerate()
        .skip(1)
        .take((h as usize).saturating_sub(2))
        .for_each(|(v, row)| {
            let (above, here, below) = (
                &all[(v - 1) * w..v * w],
                &all[v * w..(v + 1) * w],
                &all[(v + 1) * w..(v + 2) * w],
            );
            for u in 1..w.saturating_sub(1) {
                let c = here[u];
                if !c.is_finite() {
                    continue;
                }
                let near = |p: Vec3| p.is_finite() && (p.z - c.z).abs() <= max_step;
                let (r, l, d, t) = (here[u + 1], here[u - 1], below[u], above[u]);
                if near(r) && near(l) && near(d) && near(t) {
                    row[u] = (d - t).cross(r - l).try_normalize().unwrap_or(nan);
                }
            }
        });
    (points, normals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fronto_parallel_wall_has_normals_facing_the_camera_at_every_level() {
        let k = Intrinsics::kinect_vga().downsampled(1);
        let depth = Image::filled(k.width, k.height, 1.5);
        let pyr = DepthPyramid::new(
            &depth,
            &k,
            &BilateralConfig::default(),
            &DepthRange::default(),
        );
        for l in 0..LEVELS {
            let level = pyr.level(l);
            assert_eq!(level.depth.width(), k.width >> l);
            let n = *level.normals.get(10, 10);
            assert!(n.dot(-Vec3::Z) > 0.9999, "level {l}: {n}");
            let p = *level.points.get(3, 4);
            assert!((p.z - 1.5).abs() < 1e-5);
        }
        // The border lacks a neighbour, so it has no normal.
        assert!(pyr.level(0).normals.get(0, 5).is_nan());
        assert_eq!(
            pyr.valid_pixels(),
            ((k.width - 2) * (k.height - 2)) as usize
        );
    }

    #[test]
    fn lane_range_weight_is_the_gaussian() {
        let sigma = 0.03;
        let kernel = RangeKernel::new(sigma);
        let weight = |dz: f32| kernel.weight(f32x8::splat(dz)).to_array()[0];
        for i in 0..=10_000 {
            let dz = 0.2 * i as f32 / 10_000.0 - 0.1;
            let exact = (-dz * dz / (2.0 * sigma * sigma)).exp();
            assert!((weight(dz) - exact).abs() < 2e-7, "{dz}");
        }
        assert_eq!(weight(0.4), 0.0);
        assert_eq!(weight(MISSING - 1.0), 0.0);
        assert_eq!(weight(f32::INFINITY), 0.0);
    }

    /// The filter's definition, pixel by pixel: valid taps of the window clipped to the image.
    fn windowed_bilateral(depth: &DepthImage, config: &BilateralConfig) -> DepthImage {
        let r = config.radius as i64;
        let range = RangeKernel::new(config.sigma_depth);
        let inv_s = 1.0 / (2.0 * config.sigma_space * config.sigma_space);
        Image::from_fn(depth.width(), depth.height(), |u, v| {
            let z0 = *depth.get(u, v);
            if !z0.is_finite() {
                return f32::NAN;
            }
            let (mut sum, mut norm) = (0.0, 0.0);
            for dv in -r..=r {
                for du in -r..=r {
                    let Some(&z) = depth.get_checked(u as i64 + du, v as i64 + dv) else {
                        continue;
                    };
                    if z.is_finite() {
                        let k = (-((du * du + dv * dv) as f32) * inv_s).exp()
                            * range.weight(f32x8::splat(z - z0)).to_array()[0];
                        sum += k * z;
                        norm += k;
                    }
                }
            }
            sum / norm
        })
    }

    #[test]
    fn branch_free_bilateral_is_the_windowed_one_bit_for_bit() {
        // Noise, two depth steps, holes and a hole at the border.
        let depth = Image::from_fn(37, 23, |u, v| {
            let noise = ((u * 7919 + v * 104_729) % 97) as f32 * 1e-4;
            match (u, v) {
                (0, _) | (5, 5) | (20..=22, 10..=12) => f32::NAN,
                (30.., _) => f32::INFINITY,
                (u, _) if u < 12 => 1.0 + noise,
                _ => 1.08 + noise,
            }
        });
        let config = BilateralConfig::default();
        let fast = bilateral_filter(&depth, &config);
        let reference = windowed_bilateral(&depth, &config);
        for (a, b) in fast.as_slice().iter().zip(reference.as_slice()) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
        }
    }

    /// Points and normals by their definition, pixel by pixel.
    fn pixelwise_points_and_normals(
        depth: &DepthImage,
        k: &Intrinsics,
        max_step: f32,
    ) -> (Image<Vec3>, Image<Vec3>) {
        let nan = Vec3::splat(f32::NAN);
        let points = Image::from_fn(depth.width(), depth.height(), |u, v| {
            let z = *depth.get(u, v);
            if z.is_finite() {
                k.unproject(u as f32, v as f32, z)
            } else {
                nan
            }
        });
        let normals = Image::from_fn(depth.width(), depth.height(), |u, v| {
            let c = *points.get(u, v);
            let at = |du: i64, dv: i64| {
                points
                    .get_checked(u as i64 + du, v as i64 + dv)
                    .copied()
                    .filter(|p| p.is_finite() && (p.z - c.z).abs() <= max_step)
            };
            match (c.is_finite(), at(1, 0), at(-1, 0), at(0, 1), at(0, -1)) {
                (true, Some(r), Some(l), Some(d), Some(t)) => {
                    (d - t).cross(r - l).try_normalize().unwrap_or(nan)
                }
                _ => nan,
            }
        });
        (points, normals)
    }

    #[test]
    fn row_points_and_normals_are_the_pixelwise_ones_bit_for_bit() {
        // A slanted, bumpy floor with a step, holes and a hole at the border.
        let depth = Image::from_fn(41, 29, |u, v| match (u, v) {
            (0, 3) | (7, 7) | (20..=22, 10..=12) => f32::NAN,
            (u, v) if u > 30 => 1.6 + 0.01 * v as f32,
            (u, v) => 1.0 + 0.003 * u as f32 + 0.002 * v as f32 + ((u * v) % 7) as f32 * 1e-4,
        });
        let k = Intrinsics::kinect_vga().downsampled(4);
        let (points, normals) = points_and_normals(&depth, &k, 0.09);
        let (p_ref, n_ref) = pixelwise_points_and_normals(&depth, &k, 0.09);
        let bits = |img: &Image<Vec3>| -> Vec<[u32; 3]> {
            img.as_slice()
                .iter()
                .map(|p| p.to_array().map(f32::to_bits))
                .collect()
        };
        assert_eq!(bits(&points), bits(&p_ref));
        assert_eq!(bits(&normals), bits(&n_ref));
        assert!(normals.as_slice().iter().filter(|n| n.is_finite()).count() > 700);
    }

    #[test]
    fn bilateral_keeps_edges_and_holes() {
        let depth = Image::from_fn(8, 4, |u, v| match (u, v) {
            (0, 0) => f32::NAN,
            (u, _) if u < 4 => 1.0,
            _ => 2.0,
        });
        let out = bilateral_filter(&depth, &BilateralConfig::default());
        assert!(out.get(0, 0).is_nan());
        assert!((out.get(3, 2) - 1.0).abs() < 1e-4);
        assert!((out.get(4, 2) - 2.0).abs() < 1e-4);
    }

    #[test]
    fn half_size_drops_blocks_across_edges() {
        let depth = Image::from_fn(4, 2, |u, _| if u < 3 { 1.0 } else { 2.0 });
        let half = half_size(&depth, 0.09);
        assert_eq!(*half.get(0, 0), 1.0);
        assert!(half.get(1, 0).is_nan());
    }
}
