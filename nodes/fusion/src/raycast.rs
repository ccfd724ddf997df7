//! Surface extraction from V by raycasting (KinectFusion Section 3.5; the paper's "Surface" pass):
//! Gv = (Dv, Nv) in the camera's view for the depth filter and ICP, and the orthographic auxiliary
//! buffers for the illumination stage — one marcher for both projections.
//!
//! Each pixel's ray is `o + t·d` with o = unproject(u, v, 0) and d = unproject(u, v, 1) − o in the
//! view frame, so t is the depth along the view axis for either projection (for a pinhole o is
//! the optical centre; for a parallel projection d is the view axis). The ray is clipped to the
//! workspace cube and to the depths where its tile's observed blocks lie (module `tile_ranges`;
//! a tile with none is not marched), then marched:
//! - through blocks no truncation band reached, by the truncation distance µ (every observed
//!   surface lies in an observed block) — without sampling them: a block traversal (`traverse`)
//!   finds the next observed block and the march resumes at its first µ step there, so the
//!   samples are those of plain µ stepping ([`EmptySpace`]); through unobserved voxels of
//!   observed blocks in half voxels, where a grazing view may have left a band thinner than µ;
//! - where F > 0, by F·µ (F is a distance to the surface in units of µ), at least half a voxel;
//! - when such a step lands outside the observed band, the step is re-marched in half voxels
//!   ([`fine_search`]: F is projective, so it can overestimate the distance along other rays);
//! - at the first + → − sign change, the zero crossing is refined by two secant steps on the
//!   trilinear F (KinectFusion's t* = t − Δt·F₊/(F₊ − F₋)).
//!
//! Four rays of a tile are marched in lockstep, one sample of V each in turn ([`LOCKSTEP`]), so
//! that the core overlaps their chains of dependent reads.
//!
//! A ray that starts behind a surface has none; one that enters negative F straight from
//! unobserved space meets a surface whose free side no camera saw ([`observed_boundary`]).
//!
//! **Starting at the predicted surface** ([`RayStarts`], [`Raycaster::raycast_from`]): Gv's rays
//! need not march from the near plane; module [`crate::ray_starts`] says where they start.
pub use crate::ray_starts::RayStarts;
use crate::ray_starts::TILE;
use crate::tile_ranges::TileRanges;
use crate::traverse::next_observed_block;
use crate::volume::TsdfVolume;
use arlight_core::{GBuffer, Image, Projection, Se3};
use glam::{Affine3A, Vec3};
use rayon::prelude::*;
use tracing::info_span;

/// One view to raycast.
#[derive(Debug, Clone, PartialEq)]
pub struct RaycastView {
    /// The G-buffer's view name ("camera", "left", "right", "top", "light").
    pub view: String,
    pub projection: Projection,
    /// Maps the view frame into the world.
    pub t_world_view: Se3,
    /// Depths (along the view axis) searched for a surface.
    pub near: f32,
    pub far: f32,
}

/// A surface hit of one ray.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hit {
    depth: f32,
    normal_world: Vec3,
    weight: f32,
}

/// How a ray crosses the blocks no truncation band reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EmptySpace {
    /// By block traversal to the next observed block, then on to the first of the µ steps
    /// below that lies in it: the same samples as `StepTruncation`, without sampling V where no
    /// sample exists. What [`Raycaster::raycast`] does.
    #[default]
    SkipBlocks,
    /// In steps of the truncation distance µ, sampling V at each: the straightforward marcher,
    /// kept as the reference the block skipping is tested against and benchmarked with.
    StepTruncation,
}

/// Raycasts [`TsdfVolume`]s into G-buffers.
#[derive(Debug, Clone, Copy, Default)]
pub struct Raycaster;

impl Raycaster {
    /// The G-buffer of `view`: depth along the view axis, unit normals (TSDF gradient) rotated into
    /// the view frame, interpolated voxel weights; NaN depth and normals, weight 0, where the ray
    /// finds no surface.
    pub fn raycast(&self, volume: &TsdfVolume, view: &RaycastView) -> GBuffer {
        self.raycast_with(volume, view, EmptySpace::SkipBlocks)
    }

    /// [`Self::raycast`] crossing unobserved blocks as `empty_space` says.
    pub fn raycast_with(
        &self,
        volume: &TsdfVolume,
        view: &RaycastView,
        empty_space: EmptySpace,
    ) -> GBuffer {
        self.raycast_tiles(volume, view, empty_space, None)
    }

    /// [`Self::raycast`] with each tile's rays starting at `starts` (module docs); the plain
    /// raycast when `starts` belongs to another camera than `view`'s.
    pub fn raycast_from(
        &self,
        volume: &TsdfVolume,
        view: &RaycastView,
        starts: &RayStarts,
    ) -> GBuffer {
        let fits = view.projection == Projection::Perspective(starts.intrinsics());
        self.raycast_tiles(volume, view, EmptySpace::SkipBlocks, fits.then_some(starts))
    }

    fn raycast_tiles(
        &self,
        volume: &TsdfVolume,
        view: &RaycastView,
        empty_space: EmptySpace,
        starts: Option<&RayStarts>,
    ) -> GBuffer {
        let _span = info_span!("raycast", view = %view.view).entered();
        let (width, height) = view.projection.size();
        let to_world = view.t_world_view.to_affine();
        let rotate_to_view = to_world.matrix3.transpose();
        let w = width as usize;
        let nan = Vec3::splat(f32::NAN);
        let mut depth = Image::filled(width, height, f32::NAN);
        let mut normals = Image::filled(width, height, nan);
        let mut weights = Image::filled(width, height, 0.0);
        let band_len = w * TILE;
        let bands = (depth.as_mut_slice().par_chunks_mut(band_len))
            .zip(normals.as_mut_slice().par_chunks_mut(band_len))
            .zip(weights.as_mut_slice().par_chunks_mut(band_len));
        // Bands of TILE rows, marched TILE × TILE pixels at a time: neighbouring rays sample
        // neighbouring voxels, so a tile's rays share cache lines of V that a whole image row's
        // rays would have evicted between one row and the next. Each ray's hit goes straight
        // into the three images (NaN depth and normal, weight 0, stay where it has none).
        // Where block skipping, each tile's rays march only where observed blocks project.
        let ranges = (empty_space == EmptySpace::SkipBlocks)
            .then(|| TileRanges::new(volume, view, &to_world.inverse()));
        bands
            .enumerate()
            .for_each(|(band, ((depth, normals), weights))| {
                for u0 in (0..w).step_by(TILE) {
                    let range = match &ranges {
                        Some(ranges) => match ranges.at(u0, band * TILE) {
                            Some(range) => range,
                            None => continue,
                        },
                        None => (f32::NEG_INFINITY, f32::INFINITY),
                    };
                    let tile_end = (u0 + TILE).min(w);
                    for dv in 0..depth.len() / w {
                        let v = band * TILE + dv;
                        let row = dv * w;
                        for u in (u0..tile_end).step_by(LOCKSTEP) {
                            let lanes = LOCKSTEP.min(tile_end - u);
                            let ray = |l: usize| {
                                let start = starts.map_or(0.0, |s| s.at(u + l, v));
                                ((u + l) as f32, v as f32, start)
                            };
                            let mut hits = [None; LOCKSTEP];
                            march_lockstep(
                                volume,
                                view,
                                &to_world,
                                empty_space,
                                ray,
                                range,
                                &mut hits[..lanes],
                            );
                            for (l, hit) in hits[..lanes].iter().enumerate() {
                                if let Some(h) = hit {
                                    depth[row + u + l] = h.depth;
                                    normals[row + u + l] = rotate_to_view * h.normal_world;
                                    weights[row + u + l] = h.weight;
                                }
                            }
                        }
                    }
                }
            });
        GBuffer {
            view: view.view.clone(),
            projection: view.projection,
            t_world_view: view.t_world_view,
            depth,
            normals,
            weights: Some(weights),
            color: None,
            source: None,
        }
    }
}

/// The [t_min, t_max] of `o + t·d` inside the box `lo..hi` (slab method), `None` if it misses.
fn clip_to_box(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> Option<(f32, f32)> {
    let inv = d.recip();
    let (a, b) = ((lo - o) * inv, (hi - o) * inv);
    let (t0, t1) = (a.min(b).max_element(), a.max(b).min_element());
    (t0 <= t1).then_some((t0, t1))
}

/// Rays marched side by side by one thread, a step of each in turn.
const LOCKSTEP: usize = 4;

/// Marches the rays `ray(0..hits.len())` ((u, v, start) each) within depths `range` into
/// `hits`, a step of each in turn. A ray's steps form a chain — each step's length is the
/// sample it just read — whose latency, not the core's throughput, sets its time; the chains
/// of different rays are independent, so the core overlaps them.
fn march_lockstep(
    volume: &TsdfVolume,
    view: &RaycastView,
    to_world: &Affine3A,
    empty_space: EmptySpace,
    ray: impl Fn(usize) -> (f32, f32, f32),
    range: (f32, f32),
    hits: &mut [Option<Hit>],
) {
    let mut rays: [Option<Ray>; LOCKSTEP] = std::array::from_fn(|l| {
        (l < hits.len())
            .then(|| Ray::new(volume, view, to_world, ray(l), range))
            .flatten()
    });
    for hit in hits.iter_mut() {
        *hit = None;
    }
    loop {
        let mut marching = false;
        for (ray, hit) in rays.iter_mut().zip(hits.iter_mut()) {
            let Some(r) = ray else { continue };
            match r.step(volume, empty_space) {
                Some(found) => {
                    *hit = found;
                    *ray = None;
                }
                None => marching = true,
            }
        }
        if !marching {
            return;
        }
    }
}

/// One pixel's ray `o + t·d` (module docs) between its marching steps.
#[derive(Debug, Clone, Copy)]
struct Ray {
    o: Vec3,
    d: Vec3,
    t: f32,
    t_end: f32,
    /// µ and half a voxel in units of t.
    mu: f32,
    min_step: f32,
    /// The last positive sample (t₊, F₊) since the ray left unobserved space.
    previous: Option<(f32, f32)>,
    /// The last t at which the ray was in unobserved space.
    last_unobserved: Option<f32>,
    /// The zero crossing being refined, once the ray has found one.
    secant: Option<Secant>,
}

impl Ray {
    /// Pixel (u, v)'s ray from depth `start` on, within the depths `range` of its tile's
    /// observed blocks ([`TileRanges`]); `None` when it misses the workspace.
    fn new(
        volume: &TsdfVolume,
        view: &RaycastView,
        to_world: &Affine3A,
        (u, v, start): (f32, f32, f32),
        (range_start, range_end): (f32, f32),
    ) -> Option<Self> {
        let o_view = view.projection.unproject(u, v, 0.0);
        let d_view = view.projection.unproject(u, v, 1.0) - o_view;
        let (o, d) = (
            to_world.transform_point3(o_view),
            to_world.transform_vector3(d_view),
        );
        let (lo, hi) = volume.bounds();
        let (t0, t1) = clip_to_box(o, d, lo, hi)?;
        // World distance per unit of t.
        let scale = d.length();
        let (mu, min_step) = (
            volume.truncation() / scale,
            0.5 * volume.voxel_size() / scale,
        );
        let mut t = t0.max(view.near).max(start);
        // No observed block lies before the range, so no sample: the ray resumes at the last of
        // its µ steps before it (the samples of `EmptySpace::StepTruncation` follow) as a ray
        // that marched there through unobserved space. The truncating conversion of the
        // non-negative step count is its floor.
        let mut last_unobserved = None;
        if range_start > t {
            t += ((range_start - t) / mu) as u32 as f32 * mu;
            last_unobserved = Some(t - min_step);
        }
        Some(Self {
            o,
            d,
            t,
            t_end: t1.min(view.far).min(range_end),
            mu,
            min_step,
            previous: None,
            last_unobserved,
            secant: None,
        })
    }

    /// One step of the march — one sample of V: a marching step, a secant step, or the hit's
    /// normal and weight — so that the rays marched in lockstep overlap every one of their
    /// memory reads; `Some` with the ray's result when it has ended.
    #[inline]
    fn step(&mut self, volume: &TsdfVolume, empty_space: EmptySpace) -> Option<Option<Hit>> {
        let (o, d, min_step) = (self.o, self.d, self.min_step);
        if let Some(secant) = &mut self.secant {
            return secant.step(volume, o, d);
        }
        if self.t > self.t_end {
            return Some(None);
        }
        match volume.sample(o + d * self.t) {
            None => {
                if let Some(last) = self.previous.take() {
                    // The F·µ step left the observed band: the surface may lie in between.
                    match fine_search(volume, o, d, last, self.t, min_step) {
                        Ok(secant) => {
                            self.secant = Some(secant);
                            return None;
                        }
                        Err(resume) => self.t = resume,
                    }
                }
                self.last_unobserved = Some(self.t);
                if volume.block_observed(o + d * self.t) {
                    self.t += min_step;
                } else if empty_space == EmptySpace::StepTruncation {
                    self.t += self.mu;
                } else {
                    // The µ steps the reference would take up to the next observed block, without
                    // its samples (all unobserved): the same samples follow, bit for bit.
                    let Some(entry) = next_observed_block(volume, o, d, self.t, self.t_end) else {
                        return Some(None);
                    };
                    self.t += self.mu;
                    while self.t < entry {
                        self.last_unobserved = Some(self.t);
                        self.t += self.mu;
                    }
                }
                None
            }
            Some(s) if s.tsdf < 0.0 => match (self.previous, self.last_unobserved) {
                (Some(last), _) => {
                    self.secant = Some(Secant::new(last, (self.t, s.tsdf)));
                    None
                }
                (None, Some(tu)) => Some(observed_boundary(volume, o, d, tu, self.t, min_step)),
                (None, None) => Some(None),
            },
            Some(s) => {
                self.previous = Some((self.t, s.tsdf));
                self.t += (s.tsdf * self.mu).max(min_step);
                None
            }
        }
    }
}

/// A ray that goes from unobserved space straight into negative F meets a surface whose free side
/// no camera observed (its rays had no depth beyond it: a sphere's top seen against the void, a
/// table's underside): the observed band behind a surface starts at the surface, so the surface is
/// taken where observation starts, found in half-voxel `step`s from `t_unobserved` to `t_inside`.
/// This is what an occlusion buffer must see (the auxiliary views look at V from sides no camera
/// took), and a camera ray rarely meets it.
fn observed_boundary(
    volume: &TsdfVolume,
    o: Vec3,
    d: Vec3,
    t_unobserved: f32,
    t_inside: f32,
    step: f32,
) -> Option<Hit> {
    let mut t = t_unobserved + step;
    while t < t_inside && volume.sample(o + d * t).is_none() {
        t += step;
    }
    let t = t.min(t_inside);
    hit_at(volume, o + d * t, t)
}

/// Re-marches `(t₊, F₊)..t_stop` in `step`s after a step from a positive sample landed outside
/// the observed band. F is a projective distance, measured along the rays of the cameras that
/// observed the surface, so along another ray it can exceed the distance to the surface — at
/// grazing angles by more than the thin negative band behind it. `Ok` with the zero crossing
/// to refine when one is found; `Err(t)` with where coarse marching resumes.
fn fine_search(
    volume: &TsdfVolume,
    o: Vec3,
    d: Vec3,
    (mut tp, mut fp): (f32, f32),
    t_stop: f32,
    step: f32,
) -> Result<Secant, f32> {
    let mut t = tp + step;
    while t < t_stop {
        match volume.sample(o + d * t) {
            None => return Err(t),
            Some(s) if s.tsdf < 0.0 => return Ok(Secant::new((tp, fp), (t, s.tsdf))),
            Some(s) => (tp, fp) = (t, s.tsdf),
        }
        t += step;
    }
    Err(t_stop)
}

/// The zero crossing between a positive sample (t₊, F₊) and a negative one (t₋, F₋), refined
/// by [`Secant::STEPS`] secant (regula falsi) steps on the trilinear F — KinectFusion's
/// t* = t₊ + (t₋ − t₊)·F₊/(F₊ − F₋) — one per [`Ray::step`], then the hit's normal and weight.
#[derive(Debug, Clone, Copy)]
struct Secant {
    positive: (f32, f32),
    negative: (f32, f32),
    /// Secant steps still to take.
    left: u8,
}

impl Secant {
    const STEPS: u8 = 2;

    fn new(positive: (f32, f32), negative: (f32, f32)) -> Self {
        Self {
            positive,
            negative,
            left: Self::STEPS,
        }
    }

    /// The secant's zero between the two samples.
    #[inline]
    fn t(&self) -> f32 {
        let ((tp, fp), (tn, f_n)) = (self.positive, self.negative);
        tp + (tn - tp) * fp / (fp - f_n)
    }

    /// One secant step (a sample outside the observed band ends them), or, after the last, the
    /// hit at the secant's zero.
    #[inline]
    fn step(&mut self, volume: &TsdfVolume, o: Vec3, d: Vec3) -> Option<Option<Hit>> {
        let t = self.t();
        if self.left == 0 {
            return Some(hit_at(volume, o + d * t, t));
        }
        self.left -= 1;
        match volume.sample(o + d * t) {
            Some(s) if s.tsdf >= 0.0 => self.positive = (t, s.tsdf),
            Some(s) => self.negative = (t, s.tsdf),
            None => self.left = 0,
        }
        None
    }
}

/// The hit at world point `p`, ray depth `t`: its normal and weight from V.
fn hit_at(volume: &TsdfVolume, p: Vec3, t: f32) -> Option<Hit> {
    let (normal_world, weight) = volume.normal_and_weight(p)?;
    Some(Hit {
        depth: t,
        normal_world,
        weight,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_clipping_finds_entry_and_exit() {
        let (t0, t1) = clip_to_box(
            Vec3::new(0.0, 0.0, -2.0),
            Vec3::Z,
            Vec3::splat(-1.0),
            Vec3::splat(1.0),
        )
        .unwrap();
        assert_eq!((t0, t1), (1.0, 3.0));
        assert!(clip_to_box(
            Vec3::new(3.0, 0.0, -2.0),
            Vec3::Z,
            Vec3::splat(-1.0),
            Vec3::ONE
        )
        .is_none());
    }
}
