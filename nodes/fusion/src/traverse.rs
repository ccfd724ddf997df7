//! Empty-space skipping for the raycaster: a ray in a block no truncation band reached crosses
//! the block grid cell by cell (Amanatides and Woo's traversal, "A Fast Voxel Traversal Algorithm
//! for Ray Tracing", 1987, on the 8³ blocks) to the next observed block, instead of sampling V.
//!
//! This is exact, not a heuristic: a trilinear sample needs all 8 voxels around it observed, and
//! one of them is the voxel holding the sample point, so no sample inside an unobserved block
//! exists and nothing between here and the next observed block can be missed.
use crate::config::BLOCK;
use crate::volume::TsdfVolume;
use glam::{UVec3, Vec3};
use std::ops::ControlFlow;

/// The `t` at which the ray `o + t·d`, now at `t` inside an unobserved block, enters the next
/// observed block; `None` when it leaves the grid or passes `t_end` first.
pub(crate) fn next_observed_block(
    volume: &TsdfVolume,
    o: Vec3,
    d: Vec3,
    t: f32,
    t_end: f32,
) -> Option<f32> {
    let g = volume.geometry();
    let edge = BLOCK as f32 * g.voxel_size;
    let blocks = g.blocks_per_axis();
    // The ray in block units: block (i, j, k) spans [i, i + 1) × [j, j + 1) × [k, k + 1).
    let start = (o + d * t - g.origin) / edge;
    let db = d / edge;
    // Clamped into the grid, then truncated: the floor of a non-negative value without the libm
    // call `f32::floor` is on baseline x86-64.
    let cell = start
        .clamp(Vec3::ZERO, Vec3::splat((blocks - 1) as f32))
        .as_uvec3();
    let forward = db.cmpgt(Vec3::ZERO);
    let inv = db.abs().recip();
    // The t of the next face crossing per axis (∞ along an axis the ray does not move on), and
    // the t between successive crossings.
    let next_face = cell.as_vec3() + Vec3::select(forward, Vec3::ONE, Vec3::ZERO);
    let t_face = Vec3::select(
        db.cmpeq(Vec3::ZERO),
        Vec3::INFINITY,
        t + (next_face - start).abs() * inv,
    );
    // Per axis, the blocks left before the grid face the ray leaves by, and the step of the
    // block's storage index (the traversal walks the observed flags in storage order).
    let left = UVec3::select(forward, UVec3::splat(blocks - 1) - cell, cell);
    let axis = |a: usize| {
        let stride = g.block_index(UVec3::AXES[a]) as isize;
        Axis {
            t_face: t_face[a],
            inv: inv[a],
            left: left[a],
            stride: if forward.test(a) { stride } else { -stride },
        }
    };
    let (mut x, mut y, mut z) = (axis(0), axis(1), axis(2));
    let observed = volume.observed_blocks();
    let mut index = g.block_index(cell) as isize;
    // Each axis in its own variables (not an array indexed by the axis), so the loop keeps
    // them in registers.
    loop {
        let step = if x.t_face <= y.t_face && x.t_face <= z.t_face {
            x.cross(&mut index, observed, t_end)
        } else if y.t_face <= z.t_face {
            y.cross(&mut index, observed, t_end)
        } else {
            z.cross(&mut index, observed, t_end)
        };
        if let ControlFlow::Break(entry) = step {
            return entry;
        }
    }
}

/// One axis of the block traversal.
struct Axis {
    /// The t of the ray's next crossing of a block face across this axis (∞ if it never does).
    t_face: f32,
    /// The t between successive crossings.
    inv: f32,
    /// Blocks left before the grid face the ray leaves by.
    left: u32,
    /// The step of the block's storage index.
    stride: isize,
}

impl Axis {
    /// Crosses into the next block along this axis (block `index` in storage order): breaks
    /// with its entry t when it is observed, with `None` past `t_end` or the grid.
    #[inline(always)]
    fn cross(
        &mut self,
        index: &mut isize,
        observed: &[bool],
        t_end: f32,
    ) -> ControlFlow<Option<f32>> {
        let t_cross = self.t_face;
        if t_cross > t_end || self.left == 0 {
            return ControlFlow::Break(None);
        }
        self.left -= 1;
        *index += self.stride;
        if observed[*index as usize] {
            return ControlFlow::Break(Some(t_cross));
        }
        self.t_face += self.inv;
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{DepthRange, VolumeConfig};
    use crate::integrate::ProjectiveIntegrator;
    use arlight_core::{Image, Intrinsics, Se3};

    /// A 64³ volume over 2 m (blocks of 25 cm) with a wall at z = 1.2 m integrated from the
    /// origin: the observed blocks form a slab around z = 1.2.
    fn wall() -> TsdfVolume {
        let mut volume = TsdfVolume::new(&VolumeConfig {
            resolution: 64,
            size_m: 2.0,
            centre: [0.0, 0.0, 1.0],
            ..VolumeConfig::default()
        })
        .unwrap();
        let k = Intrinsics::kinect_vga().downsampled(2);
        let depth = Image::filled(k.width, k.height, 1.2);
        ProjectiveIntegrator::new(DepthRange::default()).integrate(
            &mut volume,
            &depth,
            &k,
            &Se3::IDENTITY,
        );
        volume
    }

    #[test]
    fn lands_on_the_first_observed_block_face() {
        let volume = wall();
        // Along the optical axis from z = 0.1: the band starts in the block [1.0, 1.25) in z.
        let t = next_observed_block(&volume, Vec3::ZERO, Vec3::Z, 0.1, 4.0).unwrap();
        assert!((t - 1.0).abs() < 1e-5, "{t}");
        assert!(volume.block_observed(Vec3::new(0.0, 0.0, t + 1e-4)));
        assert!(!volume.block_observed(Vec3::new(0.0, 0.0, t - 1e-4)));
        // A slanted ray crosses several faces on x and y before reaching the slab.
        let d = Vec3::new(0.3, -0.2, 1.0);
        let t = next_observed_block(&volume, Vec3::ZERO, d, 0.1, 4.0).unwrap();
        assert!(volume.block_observed(d * (t + 1e-4)), "{t}");
        assert!(!volume.block_observed(d * (t - 1e-4)), "{t}");
        // Stopped by t_end before the slab, and by the grid's faces along the wall.
        assert!(next_observed_block(&volume, Vec3::ZERO, Vec3::Z, 0.1, 0.9).is_none());
        let o = Vec3::new(-0.95, 0.0, 0.5);
        assert!(next_observed_block(&volume, o, Vec3::X, 0.0, 4.0).is_none());
    }
}
