//! Projective integration of a depth frame into V (KinectFusion, Newcombe et al. 2011, eqs 6–11;
//! the paper's "Reconstruct" pass): each voxel in the truncation band of the frame's surface gets
//! the projective signed distance η = D(π(p_c)) − z(p_c) of its centre, truncated to
//! F = min(1, η/µ) and skipped where η < −µ (behind the surface, unseen), and folded into a running
//! weighted average with +1 weight per frame up to the cap.
//!
//! **Only where it matters.** Sweeping all 16.7 M voxels of a 256³ volume per frame would spend
//! most of the time on empty space and on voxels outside the frustum. As InfiniTAM's allocation
//! pass does for its hash table, each pixel first marks the 8³ blocks its ray crosses within ±µ of
//! the measured depth; only the marked blocks are then integrated, a column of 8 voxels at a time
//! (one vector operation each: `fuse_column`), in parallel.
//! A marked block's voxels in front of the band (η > µ) are updated to F = 1, which carves free
//! space near surfaces; far free space stays unobserved.
use crate::config::{DepthRange, BLOCK};
use crate::round::round;
use crate::volume::{TsdfVolume, VolumeGeometry};
use arlight_core::{DepthImage, Intrinsics, Se3};
use glam::{Affine3A, Vec3A};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use tracing::info_span;
use wide::{f32x8, CmpGe};

/// Per-frame weight of a measurement (KinectFusion's uniform W_Rk = 1): the depth filter's
/// `min_weight` counts frames on this scale.
pub const FRAME_WEIGHT: f32 = 1.0;

/// The projective signed distance η of a voxel at camera-frame depth `z` seen at measured depth
/// `depth` (KinectFusion eq 6 with z-distance, as InfiniTAM): positive in front of the surface.
#[inline]
pub fn projective_sdf<T: Lanes>(depth: T, z: T) -> T {
    depth - z
}

/// The arithmetic of [`projective_sdf`] and [`fuse_voxel`], for one voxel (`f32`) and for a
/// column of 8 at once (`f32x8`, lane by lane the same IEEE operations): one formula for both.
pub trait Lanes:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
{
    fn min(self, other: Self) -> Self;
}

impl Lanes for f32 {
    #[inline]
    fn min(self, other: Self) -> Self {
        f32::min(self, other)
    }
}

impl Lanes for f32x8 {
    #[inline]
    fn min(self, other: Self) -> Self {
        f32x8::min(self, other)
    }
}

/// Folds one truncated measurement `f` with weight `w` into a voxel's running average (F, W)
/// (KinectFusion eqs 11–12), the weight capped at `max_weight`.
#[inline]
pub fn fuse_voxel<T: Lanes>(tsdf: &mut T, weight: &mut T, f: T, w: T, max_weight: T) {
    let total = *weight + w;
    *tsdf = (*tsdf * *weight + f * w) / total;
    *weight = total.min(max_weight);
}

/// [`fuse_voxel`] on a column of 8 voxels at once, each with its projective SDF `eta`
/// (NaN: no measurement): the voxels with η ≥ −µ take the truncated measurement min(η/µ, 1),
/// the others keep their values. The same operations in the same order as [`fuse_voxel`], lane
/// by lane, so the volume is bit for bit the same as voxel by voxel. Returns how many voxels were updated.
#[inline]
fn fuse_column(
    tsdf: &mut [f32],
    weight: &mut [f32],
    eta: f32x8,
    mu: f32,
    w: f32,
    max_weight: f32,
) -> u32 {
    let in_band = eta.cmp_ge(f32x8::splat(-mu));
    let mask = in_band.move_mask();
    if mask == 0 {
        return 0;
    }
    let lanes = |s: &[f32]| f32x8::from(<[f32; 8]>::try_from(s).expect("a column of 8"));
    let (f_old, w_old) = (lanes(tsdf), lanes(weight));
    let (mut f_new, mut w_new) = (f_old, w_old);
    let f = (eta / f32x8::splat(mu)).min(f32x8::ONE);
    fuse_voxel(
        &mut f_new,
        &mut w_new,
        f,
        f32x8::splat(w),
        f32x8::splat(max_weight),
    );
    tsdf.copy_from_slice(&in_band.blend(f_new, f_old).to_array());
    weight.copy_from_slice(&in_band.blend(w_new, w_old).to_array());
    mask.count_ones()
}

/// What one integration touched (for the log and the benchmark's "only where it matters").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegrationStats {
    /// 8³ blocks in the truncation band of some pixel.
    pub blocks: usize,
    /// Voxels that received a measurement.
    pub voxels: usize,
}

/// Integrates depth frames into a [`TsdfVolume`].
#[derive(Debug, Clone, Copy)]
pub struct ProjectiveIntegrator {
    depth_range: DepthRange,
}

impl ProjectiveIntegrator {
    /// An integrator that ignores depths outside `depth_range`.
    pub fn new(depth_range: DepthRange) -> Self {
        Self { depth_range }
    }

    /// A measured depth this integrator trusts.
    #[inline]
    fn usable(&self, z: f32) -> bool {
        z.is_finite() && z >= self.depth_range.min && z <= self.depth_range.max
    }

    /// The usable measured depth at the pixel each of a column's voxel centres `p` (camera
    /// frame, by coordinate) projects to, NaN where it projects behind the camera, outside the
    /// image or onto no usable measurement: the division of the projection for the whole
    /// column at once, the lookups lane by lane.
    #[inline]
    fn measured(
        &self,
        p: &[f32x8; 3],
        depth: &DepthImage,
        k: &Intrinsics,
        width: f32,
        height: f32,
    ) -> f32x8 {
        // Intrinsics::project, operation for operation: fx·x/z + cx.
        let u = (f32x8::splat(k.fx) * p[0]) / p[2] + f32x8::splat(k.cx);
        let v = (f32x8::splat(k.fy) * p[1]) / p[2] + f32x8::splat(k.cy);
        let (u, v, z) = (u.to_array(), v.to_array(), p[2].to_array());
        let mut measured = [f32::NAN; BLOCK as usize];
        for l in 0..BLOCK as usize {
            if z[l].is_nan() || z[l] <= 0.0 {
                continue;
            }
            let (u, v) = (round(u[l]), round(v[l]));
            if u < 0.0 || v < 0.0 || u >= width || v >= height {
                continue;
            }
            let d = *depth.get(u as u32, v as u32);
            if self.usable(d) {
                measured[l] = d;
            }
        }
        f32x8::from(measured)
    }

    /// Integrates `depth` (metres, NaN = none), seen by `intrinsics` at `t_world_camera`, into
    /// `volume`. The depth image must have the intrinsics' size (the stage checks).
    pub fn integrate(
        &self,
        volume: &mut TsdfVolume,
        depth: &DepthImage,
        intrinsics: &Intrinsics,
        t_world_camera: &Se3,
    ) -> IntegrationStats {
        let _span = info_span!("integrate").entered();
        let marked = self.mark_band_blocks(volume, depth, intrinsics, t_world_camera);
        let t_camera_world = t_world_camera.inverse().to_affine();
        let (g, blocks) = volume.blocks_mut();
        let axes = VoxelAxes::new(&g, &t_camera_world);
        let mu = g.truncation;
        let (width, height) = (depth.width() as f32, depth.height() as f32);
        let voxels = blocks
            .filter(|(b, _)| marked[*b].load(Ordering::Relaxed))
            .map(|(b, ((tsdf, weight), observed))| {
                *observed = true;
                let mut updated = 0;
                let first = g.block_voxel(b, 0);
                let mut columns = tsdf
                    .chunks_exact_mut(BLOCK as usize)
                    .zip(weight.chunks_exact_mut(BLOCK as usize));
                for i in first.x..first.x + BLOCK {
                    for j in first.y..first.y + BLOCK {
                        let xy = axes.x[i as usize] + axes.y[j as usize];
                        let (f_old, w_old) = columns.next().expect("BLOCK² columns per block");
                        let p = axes.column(xy, first.z as usize, t_camera_world.translation);
                        let z = self.measured(&p, depth, intrinsics, width, height);
                        updated += fuse_column(
                            f_old,
                            w_old,
                            projective_sdf(z, p[2]),
                            mu,
                            FRAME_WEIGHT,
                            g.max_weight,
                        ) as usize;
                    }
                }
                updated
            });
        let voxels = voxels.sum();
        let blocks = marked.iter().filter(|m| m.load(Ordering::Relaxed)).count();
        IntegrationStats { blocks, voxels }
    }

    /// Marks the blocks each pixel's ray crosses within ±µ (in depth) of its measurement, sampled
    /// every half block along the ray so no block the band passes through is skipped.
    fn mark_band_blocks(
        &self,
        volume: &TsdfVolume,
        depth: &DepthImage,
        intrinsics: &Intrinsics,
        t_world_camera: &Se3,
    ) -> Vec<AtomicBool> {
        let g = volume.geometry();
        let nb = g.blocks_per_axis() as usize;
        let marked: Vec<AtomicBool> = (0..nb * nb * nb).map(|_| AtomicBool::new(false)).collect();
        let to_world = t_world_camera.to_affine();
        let mu = g.truncation;
        let half_block = 0.5 * BLOCK as f32 * g.voxel_size;
        let width = depth.width() as usize;
        if width == 0 {
            return marked;
        }
        depth
            .as_slice()
            .par_chunks(width)
            .enumerate()
            .for_each(|(v, row)| {
                for (u, &z) in row.iter().enumerate() {
                    if !self.usable(z) {
                        continue;
                    }
                    let ray = intrinsics.unproject(u as f32, v as f32, 1.0);
                    // Depth step that moves half a block along this ray.
                    let dz = half_block / ray.length();
                    let steps = (2.0 * mu / dz).ceil() as u32;
                    for s in 0..=steps {
                        let zs = (z - mu + s as f32 * dz).min(z + mu);
                        if let Some(b) = g.block_of(to_world.transform_point3(ray * zs)) {
                            marked[b].store(true, Ordering::Relaxed);
                        }
                    }
                }
            });
        marked
    }
}

/// A voxel centre in the camera frame, T_camera_world·c with c = origin + (v + ½)·voxel_size, as
/// sums of per-index columns: `x[i] + y[j] + z[k] + translation` is, operation for operation, the
/// affine transform of the centre ((X·cx + Y·cy) + Z·cz) + t, so the integration's inner loop
/// adds three vectors per voxel instead of decoding its index and transforming its centre.
struct VoxelAxes {
    x: Vec<Vec3A>,
    y: Vec<Vec3A>,
    /// z's columns by coordinate, so a block column's 8 are one vector load each.
    z: [Vec<f32>; 3],
}

impl VoxelAxes {
    fn new(g: &VolumeGeometry, t_camera_world: &Affine3A) -> Self {
        let m = &t_camera_world.matrix3;
        let column = |axis: Vec3A, origin: f32| -> Vec<Vec3A> {
            (0..g.resolution)
                .map(|i| axis * (origin + (i as f32 + 0.5) * g.voxel_size))
                .collect()
        };
        let z = column(m.z_axis, g.origin.z);
        Self {
            x: column(m.x_axis, g.origin.x),
            y: column(m.y_axis, g.origin.y),
            z: [0, 1, 2].map(|c| z.iter().map(|v| v[c]).collect()),
        }
    }

    /// The camera-frame centres of the 8 voxels from z index `k` on, at `xy` = x[i] + y[j],
    /// by coordinate: (xy + z[k]) + t, as the affine transform adds them.
    #[inline]
    fn column(&self, xy: Vec3A, k: usize, t: Vec3A) -> [f32x8; 3] {
        [0, 1, 2].map(|c| {
            let z = <[f32; 8]>::try_from(&self.z[c][k..k + 8]).expect("a column of 8");
            (f32x8::splat(xy[c]) + f32x8::from(z)) + f32x8::splat(t[c])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::VolumeConfig;
    use arlight_core::Image;
    use glam::UVec3;
    use glam::Vec3;

    #[test]
    fn running_average_converges_and_caps_the_weight() {
        let (mut f, mut w) = (1.0, 0.0);
        fuse_voxel(&mut f, &mut w, 0.5, 1.0, 3.0);
        assert_eq!((f, w), (0.5, 1.0));
        fuse_voxel(&mut f, &mut w, -0.5, 1.0, 3.0);
        assert_eq!((f, w), (0.0, 2.0));
        for _ in 0..10 {
            fuse_voxel(&mut f, &mut w, 0.2, 1.0, 3.0);
        }
        assert_eq!(w, 3.0);
        assert!((f - 0.2).abs() < 0.02, "{f}");
    }

    #[test]
    fn voxel_axes_are_the_transformed_centres_bit_for_bit() {
        let volume = TsdfVolume::new(&VolumeConfig {
            resolution: 32,
            ..VolumeConfig::default()
        })
        .unwrap();
        let g = *volume.geometry();
        let pose = Se3::look_at(
            glam::DVec3::new(0.7, -1.9, 1.3),
            glam::DVec3::new(0.1, 0.2, 0.6),
            glam::DVec3::Z,
        )
        .unwrap()
        .inverse()
        .to_affine();
        let axes = VoxelAxes::new(&g, &pose);
        for v in [UVec3::ZERO, UVec3::new(31, 7, 19), UVec3::new(3, 30, 12)] {
            let (i, j, k) = (v.x as usize, v.y as usize, v.z as usize);
            let (start, lane) = (k - k % 8, k % 8);
            let column = axes.column(axes.x[i] + axes.y[j], start, pose.translation);
            let sum = Vec3::from(column.map(|c| c.to_array()[lane]));
            let exact = pose.transform_point3(g.voxel_centre(v));
            assert_eq!(
                sum.to_array().map(f32::to_bits),
                exact.to_array().map(f32::to_bits)
            );
        }
    }

    #[test]
    fn a_column_fuses_as_each_voxel_does_bit_for_bit() {
        let mu = 0.03;
        let tsdf0 = [0.3, -0.2, 1.0, 0.0, -1.0, 0.7, 0.1, 0.5];
        let weight0 = [0.0, 1.0, 7.0, 100.0, 3.0, 2.5, 99.5, 0.0];
        // In the band, beyond +µ (truncated to 1), behind −µ and unmeasured lanes.
        let eta = [0.01, -0.029, 0.2, -0.03, -0.031, f32::NAN, 1e-7, -0.5];
        let (mut tsdf, mut weight) = (tsdf0, weight0);
        let updated = fuse_column(&mut tsdf, &mut weight, eta.into(), mu, 1.0, 100.0);
        let mut expected = 0;
        for l in 0..8 {
            let (mut f, mut w) = (tsdf0[l], weight0[l]);
            if eta[l] >= -mu {
                fuse_voxel(&mut f, &mut w, (eta[l] / mu).min(1.0), 1.0, 100.0);
                expected += 1;
            }
            assert_eq!(
                (tsdf[l].to_bits(), weight[l].to_bits()),
                (f.to_bits(), w.to_bits())
            );
        }
        assert_eq!((updated, expected), (5, 5));
        assert_eq!(weight[3], 100.0, "capped at max_weight");
    }

    #[test]
    fn a_wall_is_integrated_in_its_band_only() {
        let config = VolumeConfig {
            resolution: 64,
            size_m: 2.0,
            centre: [0.0, 0.0, 1.0],
            ..VolumeConfig::default()
        };
        let mut volume = TsdfVolume::new(&config).unwrap();
        let k = Intrinsics::kinect_vga().downsampled(2);
        let depth = Image::filled(k.width, k.height, 1.2);
        let stats = ProjectiveIntegrator::new(DepthRange::default()).integrate(
            &mut volume,
            &depth,
            &k,
            &Se3::IDENTITY,
        );
        // A 2 m × 2 m volume, the wall at z = 1.2 spans a slab of blocks, not the whole volume.
        assert!(stats.blocks > 0 && stats.blocks < 8 * 8 * 3, "{stats:?}");
        assert_eq!(stats.voxels, volume.observed_voxels());
        let g = *volume.geometry();
        // The voxel centred nearest the wall on the optical axis has F ≈ (1.2 − z)/µ.
        let v = UVec3::new(32, 32, 38);
        let z = g.voxel_centre(v).z;
        let s = volume.voxel(v).unwrap();
        assert!(
            (s.tsdf - (1.2 - z) / g.truncation).abs() < 1e-4,
            "{s:?} z={z}"
        );
        assert_eq!(s.weight, 1.0);
        // Behind the band nothing was written.
        let behind = volume.voxel(UVec3::new(32, 32, 50)).unwrap();
        assert_eq!(behind.weight, 0.0);
        assert!(volume.sample(Vec3::new(0.0, 0.0, 1.2)).is_some());
    }
}
