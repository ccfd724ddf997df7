//! Where a view's rays can meet V at all: per tile of the raycaster's `TILE × TILE` pixels, the
//! depth interval covered by the observed blocks whose projection overlaps the tile (InfiniTAM's
//! expected-depth range image, built from V's observed blocks).
//!
//! A trilinear sample exists only inside an observed block (module `traverse`), so a ray that
//! passes through no observed block meets nothing, and one that does meets nothing before the
//! nearest or after the farthest of them. The raycaster starts each of a tile's rays at the
//! tile's near end, stops it at the far end, and leaves a tile no observed block projects onto
//! empty without marching it: the rays through the free space around and beyond the
//! reconstruction, which would otherwise cross the grid block by block to its far side.
use crate::config::BLOCK;
use crate::ray_starts::{tile_grid, TILE};
use crate::raycast::RaycastView;
use crate::volume::TsdfVolume;
use arlight_core::Projection;
use glam::{Affine3A, UVec3, Vec2, Vec3};
use rayon::prelude::*;

/// Per tile (row-major, the last row and column of tiles may be partial), the depths along the
/// view axis between which its rays may meet V.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TileRanges {
    tiles_x: usize,
    /// (t_min, t_max); empty (t_min > t_max) where no observed block projects.
    ranges: Vec<(f32, f32)>,
}

/// A block's footprint in a view: the tiles its projection overlaps (inclusive) and its depth
/// interval.
struct Footprint {
    tiles: [usize; 4],
    depth: (f32, f32),
}

impl TileRanges {
    /// The ranges of `view` over `volume`'s observed blocks; `to_view` maps the world into the
    /// view frame.
    pub(crate) fn new(volume: &TsdfVolume, view: &RaycastView, to_view: &Affine3A) -> Self {
        let (width, height) = view.projection.size();
        let (tiles_x, tiles_y) = tile_grid(width as usize, height as usize);
        let footprints: Vec<Footprint> = volume
            .observed_blocks()
            .par_iter()
            .enumerate()
            .filter(|(_, &observed)| observed)
            .filter_map(|(block, _)| footprint(volume, view, to_view, block))
            .collect();
        let mut ranges = vec![(f32::INFINITY, f32::NEG_INFINITY); tiles_x * tiles_y];
        for f in footprints {
            let [x0, x1, y0, y1] = f.tiles;
            for row in ranges[y0 * tiles_x..=y1 * tiles_x + x1].chunks_mut(tiles_x) {
                for range in &mut row[x0..=x1] {
                    *range = (range.0.min(f.depth.0), range.1.max(f.depth.1));
                }
            }
        }
        Self { tiles_x, ranges }
    }

    /// The range of the tile holding pixel column `u` of tile row `v / TILE`; `None` when
    /// no observed block projects onto it.
    #[inline]
    pub(crate) fn at(&self, u: usize, v: usize) -> Option<(f32, f32)> {
        let range = self.ranges[v / TILE * self.tiles_x + u / TILE];
        (range.0 <= range.1).then_some(range)
    }
}

/// Where observed block `block` lands in `view`: the tiles the bounding box of its projected
/// corners overlaps, widened by half a pixel, and its corners' depth interval widened by half a
/// voxel (both against rounding); the whole image from the near plane on for a block that
/// reaches to or behind a perspective camera's centre, whose corners do not bound its
/// projection. `None` off the image or outside [near, far].
fn footprint(
    volume: &TsdfVolume,
    view: &RaycastView,
    to_view: &Affine3A,
    block: usize,
) -> Option<Footprint> {
    let g = volume.geometry();
    let first = g.block_voxel(block, 0);
    let edge = BLOCK as f32 * g.voxel_size;
    let corner = |c: u32| {
        let offset = UVec3::new(c & 1, c >> 1 & 1, c >> 2).as_vec3() * edge;
        to_view.transform_point3(g.origin + first.as_vec3() * g.voxel_size + offset)
    };
    let corners: [Vec3; 8] = std::array::from_fn(|c| corner(c as u32));
    let margin = 0.5 * g.voxel_size;
    let z_min = corners.iter().map(|p| p.z).fold(f32::INFINITY, f32::min) - margin;
    let z_max = corners
        .iter()
        .map(|p| p.z)
        .fold(f32::NEG_INFINITY, f32::max)
        + margin;
    if z_max < view.near || z_min > view.far {
        return None;
    }
    let (width, height) = view.projection.size();
    let (tiles_x, tiles_y) = tile_grid(width as usize, height as usize);
    let whole = Footprint {
        tiles: [0, tiles_x - 1, 0, tiles_y - 1],
        depth: (z_min, z_max),
    };
    let (mut lo, mut hi) = (Vec2::INFINITY, Vec2::NEG_INFINITY);
    let perspective = matches!(view.projection, Projection::Perspective(_));
    for p in corners {
        let projected = view.projection.project(p);
        let Some((uv, _)) = projected.filter(|_| !perspective || p.z > margin) else {
            return Some(whole);
        };
        (lo, hi) = (lo.min(uv), hi.max(uv));
    }
    let (lo, hi) = (lo - 0.5, hi + 0.5);
    let size = Vec2::new(width as f32 - 1.0, height as f32 - 1.0);
    if hi.cmplt(Vec2::ZERO).any() || lo.cmpgt(size).any() {
        return None;
    }
    // Clamped into the image, then truncated: non-negative, so the truncation is the floor.
    let (lo, hi) = (lo.clamp(Vec2::ZERO, size), hi.clamp(Vec2::ZERO, size));
    Some(Footprint {
        tiles: [
            lo.x as usize / TILE,
            hi.x as usize / TILE,
            lo.y as usize / TILE,
            hi.y as usize / TILE,
        ],
        depth: (z_min, z_max),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::VolumeConfig;
    use arlight_core::{Intrinsics, Se3};
    use glam::DQuat;

    /// A 64³ volume (8³ blocks) with the given blocks marked observed.
    fn volume_with(blocks: &[UVec3]) -> TsdfVolume {
        let mut volume = TsdfVolume::new(&VolumeConfig {
            resolution: 64,
            ..VolumeConfig::default()
        })
        .unwrap();
        let g = *volume.geometry();
        let (_, _, observed) = volume.planes_mut();
        for &b in blocks {
            observed[g.block_index(b)] = true;
        }
        volume
    }

    /// Every point of every pixel's ray (sampled finely) that lies in an observed block lies in
    /// its tile's range, for a perspective camera inside and outside the grid and an
    /// orthographic view; and the ranges are not trivially the whole image.
    #[test]
    fn ranges_hold_every_ray_point_inside_an_observed_block() {
        let blocks = [
            UVec3::new(1, 2, 3),
            UVec3::new(4, 4, 4),
            UVec3::new(7, 0, 6),
        ];
        let volume = volume_with(&blocks);
        let (lo, hi) = volume.bounds();
        let centre = 0.5 * (lo + hi);
        let k = Intrinsics {
            width: 64,
            height: 48,
            fx: 50.0,
            fy: 50.0,
            cx: 31.5,
            cy: 23.5,
        };
        let outside = Se3::new(
            DQuat::IDENTITY,
            (centre - Vec3::Z * (hi.z - lo.z)).as_dvec3(),
        );
        let inside = Se3::new(DQuat::from_rotation_y(0.4), centre.as_dvec3());
        let ortho = Projection::Orthographic {
            width: 40,
            height: 40,
            pixels_per_metre: Vec2::splat(40.0 / (hi.x - lo.x)),
            cx: 19.5,
            cy: 19.5,
        };
        let views = [
            (Projection::Perspective(k), outside),
            (Projection::Perspective(k), inside),
            (ortho, outside),
        ];
        for (projection, pose) in views {
            let view = RaycastView {
                view: "test".into(),
                projection,
                t_world_view: pose,
                near: 0.05,
                far: 10.0,
            };
            let to_world = pose.to_affine();
            let ranges = TileRanges::new(&volume, &view, &to_world.inverse());
            let (w, h) = projection.size();
            let mut empty_tiles = 0;
            let mut points_inside = 0;
            for v in 0..h as usize {
                for u in 0..w as usize {
                    let range = ranges.at(u, v);
                    empty_tiles += usize::from(range.is_none());
                    let o = projection.unproject(u as f32, v as f32, 0.0);
                    let d = projection.unproject(u as f32, v as f32, 1.0) - o;
                    for i in 0..4000 {
                        let t = view.near + i as f32 * 0.001;
                        let p = to_world.transform_point3(o + d * t);
                        if volume.block_observed(p) {
                            points_inside += 1;
                            let (t0, t1) = range.unwrap_or_else(|| {
                                panic!("{projection:?}: pixel ({u}, {v}) meets a block")
                            });
                            assert!((t0..=t1).contains(&t), "({u}, {v}) t {t} in {t0}..{t1}");
                        }
                    }
                }
            }
            assert!(points_inside > 0, "{projection:?}");
            if pose == outside {
                assert!(empty_tiles > 0, "{projection:?}: no tile was skipped");
            }
        }
    }
}
