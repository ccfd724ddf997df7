//! Where Gv's rays start marching ([`crate::raycast::Raycaster::raycast_from`]): not at the near
//! plane, through the free space in front of the camera, but just before the surface.
//! KinectFusion predicts the surface from the previous frame's raycast; here the previous Gv,
//! moved into this frame's camera, and this frame's own measurement (just integrated) predict a
//! depth per pixel, and each ray starts at the nearest prediction within [`RayStarts::REACH`]
//! pixels of it, less a margin of three truncation distances. A ray with no prediction that near
//! starts where its 8×8 tile does: at the nearest prediction over the tile and its neighbours,
//! less the margin. Tiles on the image border (new content enters there) and tiles without a
//! prediction start at the near plane.
use crate::pixel_rays::PixelRays;
use crate::round::round;
use arlight_core::{DepthImage, GBuffer, Intrinsics, Projection, Se3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
use tracing::info_span;

/// Edge of the pixel tiles rays are marched in (and fall back to the start of).
pub(crate) const TILE: usize = 8;

/// Tiles per row and per column of a `w × h` image (the last ones may be partial).
pub(crate) fn tile_grid(w: usize, h: usize) -> (usize, usize) {
    (w.div_ceil(TILE), h.div_ceil(TILE))
}

/// Per pixel of a perspective view (row-major), the depth along the view axis where its ray
/// starts marching; 0 (the near plane) where nothing is predicted (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RayStarts {
    intrinsics: Intrinsics,
    depth: Vec<f32>,
}

impl RayStarts {
    /// Truncation distances µ between the nearest predicted depth and a ray's start: the
    /// fused surface lies within µ of the measurements, and the previous frame's one moved by
    /// this frame's tracking error, far less than 2µ.
    pub const MARGIN_MU: f32 = 3.0;
    /// Pixels around a ray whose predictions it starts before: the previous Gv moved into this
    /// camera leaves one-pixel gaps between the pixels it lands on, and a ray beside a
    /// silhouette may meet the nearer surface.
    pub const REACH: usize = 2;

    /// The starts of camera `k` at `t_world_camera` from `previous` (the last Gv, any pose;
    /// `None` when it is not a perspective buffer of `k`'s size) and `depth` (this frame's Dc,
    /// already integrated), µ = `truncation` metres.
    pub fn predict(
        k: Intrinsics,
        t_world_camera: &Se3,
        previous: &GBuffer,
        depth: &DepthImage,
        truncation: f32,
    ) -> Option<Self> {
        let _span = info_span!("ray_starts").entered();
        let Projection::Perspective(kp) = previous.projection else {
            return None;
        };
        let (w, h) = (k.width as usize, k.height as usize);
        if (kp.width, kp.height) != (k.width, k.height)
            || (depth.width(), depth.height()) != (k.width, k.height)
        {
            return None;
        }
        // The nearest predicted depth per pixel: Dc's, and the previous Gv's points moved into
        // this camera, each on the pixel it lands on. The points land in parallel by an atomic
        // minimum of their depths' bit patterns — the order of positive floats — so the result
        // does not depend on which lands first.
        let t_camera_previous = (t_world_camera.inverse() * previous.t_world_view).to_affine();
        let rays = PixelRays::perspective(kp);
        let landed: Vec<AtomicU32> = (0..w * h)
            .map(|_| AtomicU32::new(f32::INFINITY.to_bits()))
            .collect();
        previous
            .depth
            .as_slice()
            .par_chunks(w)
            .enumerate()
            .for_each(|(v, row)| {
                for (u, &z) in row.iter().enumerate() {
                    if !z.is_finite() {
                        continue;
                    }
                    let p = t_camera_previous.transform_point3(rays.point(u, v, z));
                    let Some(uv) = k.project(p) else {
                        continue;
                    };
                    let (u, v) = (round(uv.x), round(uv.y));
                    if p.z > 0.0 && u >= 0.0 && v >= 0.0 && u < w as f32 && v < h as f32 {
                        landed[v as usize * w + u as usize].fetch_min(p.z.to_bits(), Relaxed);
                    }
                }
            });
        let nearest: Vec<f32> = (depth.as_slice().par_iter())
            .zip(landed.par_iter())
            .map(|(&z, landed)| {
                let measured = if z.is_finite() { z } else { f32::INFINITY };
                measured.min(f32::from_bits(landed.load(Relaxed)))
            })
            .collect();
        let margin = Self::MARGIN_MU * truncation;
        let tiles = tile_starts(&nearest, w, h, margin);
        let (tiles_x, _) = tile_grid(w, h);
        let mut depth = min_filter(&nearest, w, h, Self::REACH);
        depth.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
            let tiles = &tiles[v / TILE * tiles_x..];
            for (u, z) in row.iter_mut().enumerate() {
                let tile = tiles[u / TILE];
                *z = if tile > 0.0 && z.is_finite() {
                    (*z - margin).max(tile)
                } else {
                    tile
                };
            }
        });
        Some(Self {
            intrinsics: k,
            depth,
        })
    }

    /// The camera the starts were predicted for.
    pub fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }

    /// The start of pixel (u, v)'s ray.
    #[inline]
    pub(crate) fn at(&self, u: usize, v: usize) -> f32 {
        self.depth[v * self.intrinsics.width as usize + u]
    }

    /// Fraction of the rays that start beyond the near plane.
    pub fn predicted_fraction(&self) -> f32 {
        let n = self.depth.iter().filter(|&&z| z > 0.0).count();
        n as f32 / self.depth.len().max(1) as f32
    }
}

/// Per 8×8 tile (row-major, the last row and column of tiles may be partial) of a `w × h`
/// image of `nearest` predicted depths (∞ = none): the nearest over the tile and its neighbours
/// less `margin` (at least 0), where the tile has a prediction and is not on the image border;
/// 0 elsewhere.
fn tile_starts(nearest: &[f32], w: usize, h: usize, margin: f32) -> Vec<f32> {
    let (tiles_x, tiles_y) = tile_grid(w, h);
    let mut tile_nearest = vec![f32::INFINITY; tiles_x * tiles_y];
    for (v, row) in nearest.chunks(w).enumerate() {
        let tiles = &mut tile_nearest[v / TILE * tiles_x..];
        for (tile, zs) in tiles.iter_mut().zip(row.chunks(TILE)) {
            *tile = zs.iter().copied().fold(*tile, f32::min);
        }
    }
    let start = |tx: usize, ty: usize| -> f32 {
        if tx == 0 || ty == 0 || tx + 1 >= tiles_x || ty + 1 >= tiles_y {
            return 0.0;
        }
        if !tile_nearest[ty * tiles_x + tx].is_finite() {
            return 0.0;
        }
        let mut z = f32::INFINITY;
        for ny in ty - 1..=ty + 1 {
            for nx in tx - 1..=tx + 1 {
                z = z.min(tile_nearest[ny * tiles_x + nx]);
            }
        }
        (z - margin).max(0.0)
    };
    (0..tiles_x * tiles_y)
        .map(|i| start(i % tiles_x, i / tiles_x))
        .collect()
}

/// The minimum of `values` (a `w × h` image) over each pixel's (2·`reach` + 1)² neighbourhood,
/// clipped at the border; separable, a row pass then a column pass.
fn min_filter(values: &[f32], w: usize, h: usize, reach: usize) -> Vec<f32> {
    let window = |len: usize, i: usize| i.saturating_sub(reach)..(i + reach + 1).min(len);
    let mut rows = vec![f32::INFINITY; w * h];
    // The row pass as the column pass: the row shifted by each offset of the window, folded
    // into the output slice by slice, so the loops vectorise.
    rows.par_chunks_mut(w)
        .zip(values.par_chunks(w))
        .for_each(|(out, row)| {
            for shift in 0..=2 * reach {
                // Output u takes row[u + shift − reach] where that is in the row.
                let (from, to) = (shift.saturating_sub(reach), reach.saturating_sub(shift));
                let n = w.saturating_sub(from.max(to));
                if n == 0 {
                    continue;
                }
                for (m, &r) in out[to..to + n].iter_mut().zip(&row[from..from + n]) {
                    *m = m.min(r);
                }
            }
        });
    let mut out = vec![f32::INFINITY; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(v, out)| {
        for y in window(h, v) {
            for (m, &r) in out.iter_mut().zip(&rows[y * w..(y + 1) * w]) {
                *m = m.min(r);
            }
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The separable filter is the minimum over each pixel's clipped window, also for images
    /// narrower than the window.
    #[test]
    fn min_filter_is_the_window_minimum() {
        for (w, h, reach) in [(11, 7, 2), (3, 4, 2), (1, 5, 2), (9, 9, 3), (6, 2, 0)] {
            // Distinct values in a scrambled order, and one pixel with no prediction.
            let mut values: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 101) as f32).collect();
            values[w * h / 2] = f32::INFINITY;
            let filtered = min_filter(&values, w, h, reach);
            for v in 0..h {
                for u in 0..w {
                    let mut expected = f32::INFINITY;
                    for y in v.saturating_sub(reach)..(v + reach + 1).min(h) {
                        for x in u.saturating_sub(reach)..(u + reach + 1).min(w) {
                            expected = expected.min(values[y * w + x]);
                        }
                    }
                    assert_eq!(
                        filtered[v * w + u],
                        expected,
                        "{w}×{h} r {reach} ({u}, {v})"
                    );
                }
            }
        }
    }
}
