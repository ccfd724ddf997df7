//! The volume V (paper Section 4, "conventional volumetric filtering" [9]; KinectFusion's TSDF):
//! a dense cube of voxels holding a truncated signed distance F ∈ [−1, 1] (in units of the
//! truncation distance µ, positive in front of the surface) and its running-average weight W.
//!
//! **Layout.** Planar `Vec<f32>`s (one for F, one for W: the layout a WGSL storage buffer binds),
//! stored block-major in 8³ blocks ([`BLOCK`]): a block's 512 voxels are contiguous, so
//! integration hands whole blocks to rayon (no two threads touch one voxel) and the 8 corners of a
//! trilinear sample are usually one or two cache lines apart.
//!
//! **Grid.** Voxel (i, j, k) is centred at `origin + (i + ½, j + ½, k + ½)·voxel_size`; a world
//! point's continuous grid coordinate is `(p − origin)/voxel_size − ½`, integer at voxel centres.
use crate::config::{InvalidParameter, VolumeConfig, BLOCK};
use glam::{UVec3, Vec3};
use rayon::prelude::*;

const BLOCK_VOXELS: usize = (BLOCK * BLOCK * BLOCK) as usize;

/// The grid offset of trilinear corner `corner` (bit 0: +x, bit 1: +y, bit 2: +z).
const fn corner_offset(corner: usize) -> UVec3 {
    let c = corner as u32;
    UVec3::new(c & 1, (c >> 1) & 1, c >> 2)
}

/// A trilinearly interpolated voxel value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TsdfSample {
    /// F in units of µ, in [−1, 1].
    pub tsdf: f32,
    /// Integration weight (≈ frames that observed the surface, up to the cap).
    pub weight: f32,
}

/// Where the grid sits and how big it is; `Copy`, so the integrator reads it while the voxels are
/// mutably borrowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeGeometry {
    /// Voxels per axis.
    pub resolution: u32,
    /// Voxel edge length in metres.
    pub voxel_size: f32,
    /// World position of the grid's min corner.
    pub origin: Vec3,
    /// The truncation distance µ in metres.
    pub truncation: f32,
    /// Cap on the running-average weight.
    pub max_weight: f32,
}

impl VolumeGeometry {
    /// Blocks per axis.
    pub fn blocks_per_axis(&self) -> u32 {
        self.resolution / BLOCK
    }

    /// World corners (min, max) of the workspace cube.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let size = self.voxel_size * self.resolution as f32;
        (self.origin, self.origin + Vec3::splat(size))
    }

    /// Storage index of voxel (i, j, k) (block-major, see the module docs).
    #[inline]
    pub fn index(&self, v: UVec3) -> usize {
        let (b, l) = (v / BLOCK, v % BLOCK);
        let local = ((l.x * BLOCK + l.y) * BLOCK + l.z) as usize;
        self.block_index(b) * BLOCK_VOXELS + local
    }

    /// Per axis, the storage index's strides: of a whole block and of a voxel inside one.
    /// [`Self::index`] is separable, the sum over the axes of `(i / BLOCK)·block + (i % BLOCK)·voxel`,
    /// so the indices of a trilinear cell's corners are sums of two parts per axis.
    #[inline]
    fn axis_strides(&self) -> [(usize, usize); 3] {
        let nb = self.blocks_per_axis() as usize;
        let (b, l) = (BLOCK_VOXELS, BLOCK as usize);
        [(nb * nb * b, l * l), (nb * b, l), (b, 1)]
    }

    /// Per axis, the parts of [`Self::index`] of the `N` voxels from `first` on along it
    /// (`parts[a][n]` for voxel `first[a] + n`): the index of voxel `first + m` is
    /// `parts[0][m.x] + parts[1][m.y] + parts[2][m.z]`.
    #[inline]
    fn axis_parts<const N: usize>(&self, first: UVec3) -> [[usize; N]; 3] {
        let strides = self.axis_strides();
        std::array::from_fn(|a| {
            let (block, voxel) = strides[a];
            std::array::from_fn(|n| {
                let i = first[a] + n as u32;
                (i / BLOCK) as usize * block + (i % BLOCK) as usize * voxel
            })
        })
    }

    /// Storage index of block (bi, bj, bk) in the grid of [`Self::blocks_per_axis`]³ blocks.
    #[inline]
    pub(crate) fn block_index(&self, b: UVec3) -> usize {
        let nb = self.blocks_per_axis() as usize;
        (b.x as usize * nb + b.y as usize) * nb + b.z as usize
    }

    /// The voxel (i, j, k) stored at entry `local` of block `block` (inverse of [`Self::index`]).
    #[inline]
    pub fn block_voxel(&self, block: usize, local: usize) -> UVec3 {
        let nb = self.blocks_per_axis() as usize;
        let b = UVec3::new(
            (block / (nb * nb)) as u32,
            (block / nb % nb) as u32,
            (block % nb) as u32,
        );
        let l = local as u32;
        b * BLOCK + UVec3::new(l / (BLOCK * BLOCK), l / BLOCK % BLOCK, l % BLOCK)
    }

    /// World position of voxel (i, j, k)'s centre.
    #[inline]
    pub fn voxel_centre(&self, v: UVec3) -> Vec3 {
        self.origin + (v.as_vec3() + 0.5) * self.voxel_size
    }

    /// The block holding world point `p`, `None` outside the workspace.
    #[inline]
    pub fn block_of(&self, p: Vec3) -> Option<usize> {
        let g = (p - self.origin) / self.voxel_size;
        let inside = g.cmpge(Vec3::ZERO) & g.cmplt(Vec3::splat(self.resolution as f32));
        // Non-negative past the check, so the truncating conversion is the floor.
        inside.all().then(|| self.block_index(g.as_uvec3() / BLOCK))
    }
}

/// One block's voxels as the integrator writes them: (F, W) slices and the observed flag.
pub(crate) type BlockMut<'a> = ((&'a mut [f32], &'a mut [f32]), &'a mut bool);

/// The TSDF volume V.
#[derive(Debug, Clone)]
pub struct TsdfVolume {
    geometry: VolumeGeometry,
    /// 1 / voxel_size: the raycaster's samples form a chain of dependent steps, and a multiply
    /// is a third of a divide's latency on that chain.
    voxels_per_metre: f32,
    tsdf: Vec<f32>,
    weight: Vec<f32>,
    /// Per block: whether any frame's truncation band reached it. No trilinear sample exists in
    /// the others, so the raycaster crosses them by block traversal without sampling.
    observed_blocks: Vec<bool>,
}

impl TsdfVolume {
    /// An empty volume (F = 1, W = 0 everywhere: "not observed") placed and sized by `config`.
    pub fn new(config: &VolumeConfig) -> Result<Self, InvalidParameter> {
        config.validate()?;
        let n = config.resolution as usize;
        let voxel_size = config.size_m / config.resolution as f32;
        Ok(Self {
            geometry: VolumeGeometry {
                resolution: config.resolution,
                voxel_size,
                origin: Vec3::from(config.centre) - Vec3::splat(config.size_m / 2.0),
                truncation: config.truncation_voxels * voxel_size,
                max_weight: config.max_weight,
            },
            voxels_per_metre: 1.0 / voxel_size,
            tsdf: vec![1.0; n * n * n],
            weight: vec![0.0; n * n * n],
            observed_blocks: vec![false; n * n * n / BLOCK_VOXELS],
        })
    }

    /// Forgets every observation (the node's reset service).
    pub fn reset(&mut self) {
        self.tsdf.fill(1.0);
        self.weight.fill(0.0);
        self.observed_blocks.fill(false);
    }

    pub fn geometry(&self) -> &VolumeGeometry {
        &self.geometry
    }
    /// Voxel edge length in metres.
    pub fn voxel_size(&self) -> f32 {
        self.geometry.voxel_size
    }
    /// The truncation distance µ in metres.
    pub fn truncation(&self) -> f32 {
        self.geometry.truncation
    }
    /// World corners (min, max) of the workspace cube.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.geometry.bounds()
    }
    /// World centre of the workspace cube.
    pub fn centre(&self) -> Vec3 {
        let (lo, hi) = self.bounds();
        (lo + hi) / 2.0
    }
    /// Number of voxels with a non-zero weight (observed at least once).
    pub fn observed_voxels(&self) -> usize {
        self.weight.iter().filter(|&&w| w > 0.0).count()
    }
    /// Whether nothing has been integrated yet.
    pub fn is_empty(&self) -> bool {
        self.weight.iter().all(|&w| w == 0.0)
    }

    /// Whether some frame's truncation band reached the block holding `p` (false outside).
    #[inline]
    pub fn block_observed(&self, p: Vec3) -> bool {
        self.geometry
            .block_of(p)
            .is_some_and(|b| self.observed_blocks[b])
    }

    /// Per block in storage order ([`VolumeGeometry::block_index`]): whether some frame's
    /// truncation band reached it (the block traversal walks these itself).
    pub(crate) fn observed_blocks(&self) -> &[bool] {
        &self.observed_blocks
    }

    /// (F, W) of voxel (i, j, k), `None` outside the grid.
    pub fn voxel(&self, v: UVec3) -> Option<TsdfSample> {
        (v.max_element() < self.geometry.resolution).then(|| {
            let i = self.geometry.index(v);
            TsdfSample {
                tsdf: self.tsdf[i],
                weight: self.weight[i],
            }
        })
    }

    /// The storage indices and trilinear coefficients of the 8 voxels around world point `p`,
    /// corner `c` at offset (c & 1, c >> 1 & 1, c >> 2); `None` outside the outermost voxel
    /// centres. The raycaster's innermost function.
    #[inline]
    fn corners(&self, p: Vec3) -> Option<[(usize, f32); 8]> {
        let (base, weights) = self.cell(p, 0)?;
        let indices = self.corner_indices(base);
        Some(std::array::from_fn(|corner| {
            (indices[corner], weights[corner])
        }))
    }

    /// The voxel below world point `p` on every axis (the trilinear cell's corner 0) and the
    /// cell's 8 trilinear coefficients, in [`Self::corners`]' corner order; `None` unless
    /// `margin` more voxels lie beyond the cell on every side.
    ///
    /// For an integer m, ⌊c⌋ ≥ m exactly when c ≥ m, so the bounds are checked on c itself; past
    /// them c is non-negative and its floor is the truncating conversion, one instruction where
    /// `f32::floor` is a libm call (baseline x86-64 has no rounding instruction), on the
    /// raycaster's innermost path.
    #[inline]
    fn cell(&self, p: Vec3, margin: u32) -> Option<(UVec3, [f32; 8])> {
        let g = &self.geometry;
        let c = (p - g.origin) * self.voxels_per_metre - 0.5;
        let margin = margin as f32;
        let (lo, hi) = (margin, g.resolution as f32 - 1.0 - margin);
        if !(c.cmpge(Vec3::splat(lo)) & c.cmplt(Vec3::splat(hi))).all() {
            return None;
        }
        let base = c.as_uvec3();
        let f1 = c - base.as_vec3();
        let f0 = 1.0 - f1;
        let weights = [
            f0.x * f0.y * f0.z,
            f1.x * f0.y * f0.z,
            f0.x * f1.y * f0.z,
            f1.x * f1.y * f0.z,
            f0.x * f0.y * f1.z,
            f1.x * f0.y * f1.z,
            f0.x * f1.y * f1.z,
            f1.x * f1.y * f1.z,
        ];
        Some((base, weights))
    }

    /// The storage indices of the 8 corners of the cell whose corner 0 is voxel `base` (inside
    /// the grid with its +1 neighbours), from two [`VolumeGeometry::axis_parts`] per axis: no
    /// branch on whether the cell straddles a block face.
    #[inline]
    fn corner_indices(&self, base: UVec3) -> [usize; 8] {
        let [x, y, z] = self.geometry.axis_parts::<2>(base);
        std::array::from_fn(|corner| {
            let d = corner_offset(corner);
            x[d.x as usize] + y[d.y as usize] + z[d.z as usize]
        })
    }

    /// Trilinear interpolation of (F, W) at world point `p`; `None` outside the grid or where any
    /// of the 8 surrounding voxels is unobserved (W = 0), so an unobserved voxel's F = 1 never
    /// blends into a surface.
    ///
    /// Always inlined: the raycaster's march reads only F (and whether there is a sample), so
    /// inlined into it the weighted sum of W drops out, while W's loads stay for the test.
    #[inline(always)]
    pub fn sample(&self, p: Vec3) -> Option<TsdfSample> {
        let (mut tsdf, mut weight) = (0.0, 0.0);
        for (i, k) in self.corners(p)? {
            let w = self.weight[i];
            if w == 0.0 {
                return None;
            }
            tsdf += k * self.tsdf[i];
            weight += k * w;
        }
        Some(TsdfSample { tsdf, weight })
    }

    /// The TSDF gradient direction at `p` by central differences one voxel apart (KinectFusion's
    /// surface normal: it points away from the surface into free space, towards the sensors that
    /// observed it). Differentiates the stored F with unobserved voxels at their initial F = 1
    /// ("free"), so a surface at the edge of the observed band — seen only at a grazing angle —
    /// still has a normal. `None` outside the grid (less one voxel) or where the gradient vanishes.
    pub fn gradient(&self, p: Vec3) -> Option<Vec3> {
        let (base, weights) = self.cell(p, 1)?;
        self.cell_gradient(base, &weights)
    }

    /// [`Self::gradient`] and the weight of [`Self::sample`] at `p` from one cell lookup: a
    /// raycast hit's normal and weight. `None` where either is.
    pub(crate) fn normal_and_weight(&self, p: Vec3) -> Option<(Vec3, f32)> {
        let (base, weights) = self.cell(p, 1)?;
        let mut weight = 0.0;
        for (i, k) in self.corner_indices(base).into_iter().zip(weights) {
            let w = self.weight[i];
            if w == 0.0 {
                return None;
            }
            weight += k * w;
        }
        Some((self.cell_gradient(base, &weights)?, weight))
    }

    /// [`Self::gradient`] at the point with trilinear coefficients `weights` in the cell whose
    /// corner 0 is `base` (one voxel inside the grid's faces). The six points p ± one voxel
    /// share p's coefficients, each on the cell moved by one voxel, and the six cells' corners
    /// lie in the 4³ voxels from `base − 1` on: four index parts per axis give them all.
    fn cell_gradient(&self, base: UVec3, weights: &[f32; 8]) -> Option<Vec3> {
        let parts = self.geometry.axis_parts::<4>(base - UVec3::ONE);
        // F on the cell whose corner 0 is base − 1 + m.
        let f = |m: UVec3| -> f32 {
            (0..8)
                .map(|c| {
                    let d = m + corner_offset(c);
                    let i =
                        parts[0][d.x as usize] + parts[1][d.y as usize] + parts[2][d.z as usize];
                    weights[c] * self.tsdf[i]
                })
                .sum()
        };
        let diff = |axis: UVec3| f(UVec3::ONE + axis) - f(UVec3::ONE - axis);
        Vec3::new(diff(UVec3::X), diff(UVec3::Y), diff(UVec3::Z)).try_normalize()
    }

    /// F, W (storage order) and the per-block observed flags, whole: what the GPU integrator
    /// uploads and reads back.
    pub(crate) fn planes_mut(&mut self) -> (&mut [f32], &mut [f32], &mut [bool]) {
        (&mut self.tsdf, &mut self.weight, &mut self.observed_blocks)
    }

    /// The integrator's view: the geometry and the blocks as `(block, (F, W, observed))`, 512
    /// voxels each in storage order ([`VolumeGeometry::block_voxel`] names them), for rayon.
    pub(crate) fn blocks_mut(
        &mut self,
    ) -> (
        VolumeGeometry,
        impl IndexedParallelIterator<Item = (usize, BlockMut<'_>)>,
    ) {
        let blocks = self
            .tsdf
            .par_chunks_mut(BLOCK_VOXELS)
            .zip(self.weight.par_chunks_mut(BLOCK_VOXELS))
            .zip(self.observed_blocks.par_iter_mut())
            .enumerate();
        (self.geometry, blocks)
    }
}

#[cfg(test)]
mod tests;
