//! Shadows of the dominant light cast by the real scene, not in the paper: its SSDO (eq 8) only
//! tests sample points within the sample radius r, so a real surface farther away casts no
//! shadow. [`RealMarch`] marches from a surface toward the light through the real buffers (Gr
//! and the auxiliary views). The light fit (module [`crate::direct`]) and the compositor's direct
//! term shade the dominant light with the same march, so the strength the fit finds is the one
//! the compositor's shadows need.
use crate::visibility::nearest_pixel;
use arlight_core::{GBuffer, Image};
use glam::{Affine3A, Vec3};

/// Metres a shadow ray starts off its surface (along the normal), against self-hits.
pub const RAY_OFFSET: f32 = 2e-3;
/// Metres between the steps of the real-occluder march: a 4 cm table top crossed at 40° holds
/// three of them, so the march does not step over thin occluders.
const MARCH_STEP: f32 = 0.015;
/// Most steps of one march (bounds the cost of a long `real_shadow_distance`).
const MAX_MARCH_STEPS: u32 = 128;
/// Metres from x where the march starts (nearer, the surface hides itself).
pub const MARCH_START: f32 = 0.02;
/// Metres a step must lie behind a buffer's surface to be hidden in that buffer. Smaller than
/// the SSDO's bias (eq 8): a step inside a 4 cm table top, or just inside an occluder's
/// silhouette, is hidden by less than 3 cm in the view facing that surface, and the march already
/// needs every buffer to agree before it calls a step inside, which keeps depth noise from
/// casting shadows.
pub const MARCH_BIAS: f32 = 0.01;
/// Metres a step may lie behind a buffer's surface and still be inside that surface's object:
/// the thickness of the real objects the march expects (a 40 cm sphere is crossed by steps
/// within 20 cm of its near side). A view whose surface is farther in front says nothing about
/// the step — without this bound a wall across the room in a side view, in front of every
/// step that leaves the camera's frustum, put the whole frame in shadow.
const MARCH_THICKNESS: f32 = 0.25;
/// Steps of the shortest run the march tries to pass over at once ([`RealMarch::visibility`]);
/// the runs double while they pass, up to [`MAX_RUN`].
const MIN_RUN: u32 = 4;
const MAX_RUN: u32 = 64;
/// Slack of the run test for the rounding of the steps between a run's ends: pixels around the
/// ends' bounding box, metres on their depth.
const RUN_SLACK_PIXELS: f32 = 1.0;
const RUN_SLACK_DEPTH: f32 = 1e-4;

/// Real occluders toward the light: a march from x toward the light that stops in shadow where
/// a step is inside real geometry — hidden, by more than the bias and less than
/// [`MARCH_THICKNESS`], in every buffer that has a surface at its pixel (the intersection of
/// what the views see as solid: the real scene's visual hull). Hidden in one buffer is no shadow test: a step toward a light behind the scene
/// passes behind every surface the camera sees, and in a side view nearly every point of the
/// scene is behind something, so a virtual object under a front or back lamp came out black.
#[derive(Debug, Clone)]
pub struct RealMarch<'a> {
    buffers: Vec<(&'a GBuffer, Affine3A)>,
    distance: f32,
    /// Each buffer's nearest depth per block, to pass over the steps a buffer shows in front
    /// of its surface.
    nearest: Vec<NearestDepth>,
}

impl<'a> RealMarch<'a> {
    /// `buffers`: Gr then the auxiliary buffers (real geometry only); `distance`: metres marched.
    pub fn new(buffers: impl IntoIterator<Item = &'a GBuffer>, distance: f32) -> Self {
        let buffers: Vec<_> = buffers
            .into_iter()
            .map(|b| (b, b.t_world_view.to_affine().inverse()))
            .collect();
        let nearest = buffers
            .iter()
            .map(|(b, _)| NearestDepth::new(&b.depth))
            .collect();
        Self {
            buffers,
            distance,
            nearest,
        }
    }

    /// Whether world point `y` is inside real geometry: hidden in every buffer with a surface
    /// at its pixel within [`MARCH_THICKNESS`] in front of it, and there is at least one.
    fn inside(&self, y: Vec3) -> bool {
        let mut hidden = false;
        for (buffer, view_from_world) in &self.buffers {
            let projection = &buffer.projection;
            let Some((uv, depth_y)) = projection.project(view_from_world.transform_point3(y))
            else {
                continue;
            };
            let at = buffer
                .depth
                .get_checked(nearest_pixel(uv.x), nearest_pixel(uv.y));
            let Some(&depth_s) = at.filter(|d| d.is_finite()) else {
                continue;
            };
            if depth_s >= depth_y - MARCH_BIAS {
                return false;
            }
            if depth_y - depth_s > MARCH_THICKNESS {
                // A surface this far in front is some other object along the view's ray (a
                // wall across the room in a side view), not one the step is inside of.
                continue;
            }
            hidden = true;
        }
        hidden
    }

    /// Whether a buffer shows every point of the segment a–b (world) in front of its surface,
    /// by more than [`MARCH_BIAS`] behind at most: then no step on it is inside real geometry
    /// ([`Self::inside`] stops at such a buffer). A straight segment projects to the
    /// one between its ends' pixels in both projections, and its depth is largest at an end;
    /// the test reads the nearest depth over the ends' bounding box with
    /// [`RUN_SLACK_PIXELS`] and [`RUN_SLACK_DEPTH`] to spare for the steps' rounding.
    fn in_front(&self, a: Vec3, b: Vec3) -> bool {
        self.buffers
            .iter()
            .zip(&self.nearest)
            .any(|((buffer, view_from_world), nearest)| {
                in_front_of(buffer, view_from_world, nearest, a, b)
            })
    }

    /// 0 when a step from surface (x, n) toward `toward` is inside real geometry, else 1;
    /// `jitter` in [0, 1) shifts the steps. Runs of steps a buffer shows in front of its
    /// surface ([`Self::in_front`]) are passed over without testing each: most of
    /// a lit march, which tests every step. The result is that of testing every step.
    pub fn visibility(&self, x: Vec3, n: Vec3, toward: Vec3, jitter: f32) -> f32 {
        let o = x + n * RAY_OFFSET;
        let span = (self.distance - MARCH_START).max(0.0);
        let steps = ((span / MARCH_STEP).ceil() as u32).clamp(1, MAX_MARCH_STEPS);
        let at = |k: u32| {
            let t = MARCH_START + span * (k as f32 + jitter) / steps as f32;
            o + toward * t
        };
        let (mut k, mut run) = (0, MIN_RUN);
        while k < steps {
            let end = (k + run).min(steps);
            if end - k > 1 && self.in_front(at(k), at(end - 1)) {
                k = end;
                run = (run * 2).min(MAX_RUN);
                continue;
            }
            if run > MIN_RUN {
                run /= 2;
                continue;
            }
            if (k..end).any(|j| self.inside(at(j))) {
                return 0.0;
            }
            k = end;
        }
        1.0
    }
}

/// [`RealMarch::in_front`] for one buffer.
fn in_front_of(
    buffer: &GBuffer,
    view_from_world: &Affine3A,
    nearest: &NearestDepth,
    a: Vec3,
    b: Vec3,
) -> bool {
    let projection = &buffer.projection;
    let ends = (
        projection.project(view_from_world.transform_point3(a)),
        projection.project(view_from_world.transform_point3(b)),
    );
    let (Some((pa, za)), Some((pb, zb))) = ends else {
        return false;
    };
    let (lo, hi) = (pa.min(pb) - RUN_SLACK_PIXELS, pa.max(pb) + RUN_SLACK_PIXELS);
    let (u0, v0) = (nearest_pixel(lo.x), nearest_pixel(lo.y));
    let (u1, v1) = (nearest_pixel(hi.x), nearest_pixel(hi.y));
    let (w, h) = (buffer.depth.width() as i64, buffer.depth.height() as i64);
    if u0 < 0 || v0 < 0 || u1 >= w || v1 >= h {
        return false;
    }
    let depth = za.max(zb) + RUN_SLACK_DEPTH;
    nearest.over(
        &buffer.depth,
        [u0 as u32, v0 as u32],
        [u1 as u32, v1 as u32],
    ) >= depth - MARCH_BIAS
}

/// A depth image's nearest depth over blocks of 2^L × 2^L pixels (L = 1, 2, … until one
/// block covers it), a pixel without a surface counting as −∞: no run over it passes.
#[derive(Debug, Clone)]
struct NearestDepth {
    levels: Vec<Image<f32>>,
}

#[inline]
fn finite_or_nearest(d: f32) -> f32 {
    if d.is_finite() {
        d
    } else {
        f32::NEG_INFINITY
    }
}

impl NearestDepth {
    fn new(depth: &Image<f32>) -> Self {
        let mut levels: Vec<Image<f32>> = Vec::new();
        let (mut w, mut h) = (depth.width(), depth.height());
        while w > 1 || h > 1 {
            let below = levels.last();
            let read = |u: u32, v: u32| match below {
                Some(level) => *level.get(u.min(w - 1), v.min(h - 1)),
                None => finite_or_nearest(*depth.get(u.min(w - 1), v.min(h - 1))),
            };
            let level = Image::from_fn(w.div_ceil(2), h.div_ceil(2), |i, j| {
                let (u, v) = (2 * i, 2 * j);
                read(u, v)
                    .min(read(u + 1, v))
                    .min(read(u, v + 1))
                    .min(read(u + 1, v + 1))
            });
            (w, h) = (level.width(), level.height());
            levels.push(level);
        }
        Self { levels }
    }

    /// At most the nearest depth over pixels `lo`..=`hi` (inside `depth`, the image it was
    /// built from): the smallest over the at most 2×2 blocks of the finest level that cover them.
    fn over(&self, depth: &Image<f32>, lo: [u32; 2], hi: [u32; 2]) -> f32 {
        let mut level = 0;
        while level < self.levels.len()
            && ((hi[0] >> level) - (lo[0] >> level) > 1 || (hi[1] >> level) - (lo[1] >> level) > 1)
        {
            level += 1;
        }
        let (lo, hi) = (
            [lo[0] >> level, lo[1] >> level],
            [hi[0] >> level, hi[1] >> level],
        );
        let mut nearest = f32::INFINITY;
        for v in lo[1]..=hi[1] {
            for u in lo[0]..=hi[0] {
                let d = match level {
                    0 => finite_or_nearest(*depth.get(u, v)),
                    l => *self.levels[l - 1].get(u, v),
                };
                nearest = nearest.min(d);
            }
        }
        nearest
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::{Intrinsics, Projection, Se3};

    /// A 96×80 camera 1 m above a floor at z = 0, looking down at 40° from the vertical from
    /// the side `yaw` (radians about z) names, with a box 25 cm tall on part of the floor and
    /// holes (no surface) in a few places.
    fn floor_view(yaw: f64) -> GBuffer {
        let k = Intrinsics::square(96, 80.0);
        let turn = glam::DQuat::from_rotation_z(yaw);
        let rotation =
            turn * glam::DQuat::from_rotation_x(std::f64::consts::PI - 40f64.to_radians());
        let t_world_view = Se3::new(rotation, turn * glam::DVec3::new(0.0, 0.8, 1.0));
        let world_from_view = t_world_view.to_affine();
        let origin = world_from_view.transform_point3(Vec3::ZERO);
        let depth = Image::from_fn(96, 80, |u, v| {
            if (u * 7 + v * 3) % 97 == 0 {
                return f32::NAN;
            }
            let ray = Vec3::new((u as f32 - 48.0) / 80.0, (v as f32 - 40.0) / 80.0, 1.0);
            let dir = world_from_view.transform_vector3(ray);
            // The floor, or the box's top at z = 0.25 over x in [0, 0.3], y in [−0.2, 0.1].
            let top = (0.25 - origin.z) / dir.z;
            let p = origin + dir * top;
            let on_box = (0.0..0.3).contains(&p.x) && (-0.2..0.1).contains(&p.y);
            if on_box {
                top
            } else {
                -origin.z / dir.z
            }
        });
        GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view,
            normals: Image::filled(96, 80, Vec3::NEG_Z),
            depth,
            weights: None,
            color: None,
            source: None,
        }
    }

    /// Passing over runs a buffer shows in front of its surface gives the march of every
    /// step, lit or shadowed, toward any light, with one view and with two.
    #[test]
    fn runs_passed_over_give_the_march_of_every_step() {
        let (gr, side) = (floor_view(0.0), floor_view(1.9));
        for buffers in [vec![&gr], vec![&gr, &side]] {
            marches_agree(RealMarch::new(buffers, 1.5));
        }
    }

    fn marches_agree(march: RealMarch) {
        let every_step = |x: Vec3, n: Vec3, toward: Vec3, jitter: f32| {
            let o = x + n * RAY_OFFSET;
            let span = march.distance - MARCH_START;
            let steps = ((span / MARCH_STEP).ceil() as u32).clamp(1, MAX_MARCH_STEPS);
            let hidden = (0..steps).any(|k| {
                let t = MARCH_START + span * (k as f32 + jitter) / steps as f32;
                march.inside(o + toward * t)
            });
            if hidden {
                0.0
            } else {
                1.0
            }
        };
        let (mut lit, mut dark) = (0, 0);
        for i in 0..4000u32 {
            let f = |k: u32| ((i * 2654435761u32).wrapping_add(k * 40503) % 10007) as f32 / 10007.0;
            let x = Vec3::new(f(1) * 1.2 - 0.6, f(2) * 1.0 - 0.6, 0.0);
            let (phi, elevation) = (f(3) * std::f32::consts::TAU, 0.15 + f(4) * 1.4);
            let toward = Vec3::new(
                elevation.cos() * phi.cos(),
                elevation.cos() * phi.sin(),
                elevation.sin(),
            );
            let jitter = f(5);
            let v = march.visibility(x, Vec3::Z, toward, jitter);
            assert_eq!(v, every_step(x, Vec3::Z, toward, jitter), "{x} {toward}");
            if v > 0.0 {
                lit += 1;
            } else {
                dark += 1;
            }
        }
        assert!(
            lit > 400 && dark > 400,
            "{lit} lit, {dark} in the box's shadow"
        );
    }
}
