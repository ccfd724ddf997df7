//! Marches through the real buffers, not in the paper: its SSDO (eq 8) only tests sample points
//! within the sample radius r, so a real surface farther away neither shadows a virtual object
//! nor lights it.
//! - [`RealMarch`]: whether a point is inside the real scene's visual hull (Gr and the auxiliary
//!   views), for the real occluders of the direct term ([`crate::directional`]).
//! - [`FarMarch`]: the first real surface Gr shows along a direction, the source of a virtual
//!   surface's bounce light beyond r ([`crate::shading::virtual_pixels`]).
use arlight_core::GBuffer;
use arlight_illumination::transfer::surface;
use arlight_illumination::Occluder;
use glam::{Affine3A, Vec3};

/// Metres a shadow ray starts off its surface (along the normal), against self-hits.
pub const RAY_OFFSET: f32 = 2e-3;
/// Metres between the steps of the real-occluder march: a 4 cm table top crossed at 40° holds
/// three of them, so the march does not step over thin occluders.
const MARCH_STEP: f32 = 0.015;
/// Most steps of one march (bounds the cost of a long `real_shadow_distance`).
const MAX_MARCH_STEPS: u32 = 128;
/// Metres from x where the march starts (nearer, the surface hides itself).
const MARCH_START: f32 = 0.02;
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

/// Interleaved gradient noise (Jimenez 2014) in [0, 1): a per-pixel turn of the ray spiral and
/// jitter of the march, so the few rays give fine noise, not bands.
#[inline]
pub fn pixel_noise(u: u32, v: u32) -> f32 {
    (52.982_918 * (0.067_110_56 * u as f32 + 0.005_837_15 * v as f32).fract()).fract()
}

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
}

impl<'a> RealMarch<'a> {
    /// `buffers`: Gr then the auxiliary buffers (real geometry only); `distance`: metres marched.
    pub fn new(buffers: impl IntoIterator<Item = &'a GBuffer>, distance: f32) -> Self {
        Self {
            buffers: buffers
                .into_iter()
                .map(|b| (b, b.t_world_view.to_affine().inverse()))
                .collect(),
            distance,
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
                .get_checked(uv.x.round() as i64, uv.y.round() as i64);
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

    /// 0 when a step from surface (x, n) toward `toward` is inside real geometry, else 1;
    /// `jitter` in [0, 1) shifts the steps.
    pub fn visibility(&self, x: Vec3, n: Vec3, toward: Vec3, jitter: f32) -> f32 {
        let o = x + n * RAY_OFFSET;
        let span = (self.distance - MARCH_START).max(0.0);
        let steps = ((span / MARCH_STEP).ceil() as u32).clamp(1, MAX_MARCH_STEPS);
        let hidden = (0..steps).any(|k| {
            let t = MARCH_START + span * (k as f32 + jitter) / steps as f32;
            self.inside(o + toward * t)
        });
        if hidden {
            0.0
        } else {
            1.0
        }
    }
}

/// Metres the far-bounce march reaches from its surface: across a desk, where the light a
/// virtual object's lower half gets comes from.
const FAR_DISTANCE: f32 = 1.5;
/// Metres of the far march's first step; each next one is [`FAR_GROWTH`] times longer, so its
/// ~35 steps are a few millimetres apart near the object (a table 5 cm below a sphere is found
/// within a step of where it is) and a few centimetres apart across the room.
const FAR_FIRST_STEP: f32 = 0.005;
const FAR_GROWTH: f32 = 1.12;

/// The real surface a direction from a virtual surface meets beyond its SSDO sample point: the
/// source of the bounce light the samples within the sample radius do not see (eq 10's sj
/// beyond the radius r of eq 7). A virtual sphere's lower half faces the table over a solid
/// angle of nearly 2π, but its samples end within r of it, above the table, unblocked; without
/// this march those directions get l(ω), the estimate's light from below, which is nearly dark.
///
/// The march walks `o + t·ω` in growing steps and projects each point into Gr: the first step
/// that lies behind Gr's surface at its pixel by no more than the step's length crossed that
/// surface — the hit, Gr's surface point at that pixel (whose observed colour Ic is its light).
/// A step farther behind went behind something Gr shows in front (the far side of an object,
/// unseen): no source is known there and the march gives up, leaving l(ω). A step outside Gr's
/// image gives up too.
#[derive(Debug, Clone)]
pub struct FarMarch<'a> {
    gr: &'a GBuffer,
    view_from_world: Affine3A,
    world_from_view: Affine3A,
}

impl<'a> FarMarch<'a> {
    pub fn new(gr: &'a GBuffer) -> Self {
        let world_from_view = gr.t_world_view.to_affine();
        Self {
            gr,
            view_from_world: world_from_view.inverse(),
            world_from_view,
        }
    }

    /// The first real surface along `omega` from surface (x, n) at least `from` metres away,
    /// as an occluder of Gr (view 0); `jitter` in [0, 1) shifts the steps.
    pub fn first_surface(
        &self,
        x: Vec3,
        n: Vec3,
        omega: Vec3,
        from: f32,
        jitter: f32,
    ) -> Option<Occluder> {
        let o = x + n * RAY_OFFSET;
        let mut step = FAR_FIRST_STEP;
        let mut t = from.max(MARCH_START) + jitter * step;
        while t <= FAR_DISTANCE {
            let p = self.view_from_world.transform_point3(o + omega * t);
            let (uv, depth_p) = self.gr.projection.project(p)?;
            let (u, v) = (uv.x.round() as i64, uv.y.round() as i64);
            let depth_s = *self.gr.depth.get_checked(u, v)?;
            if depth_s.is_finite() && depth_p >= depth_s - MARCH_BIAS {
                if depth_p - depth_s > step + MARCH_BIAS {
                    return None;
                }
                let pixel = (u as u32, v as u32);
                let s = surface(self.gr, &self.world_from_view, pixel.0, pixel.1)?;
                return Some(Occluder {
                    s: s.x,
                    view: 0,
                    pixel,
                });
            }
            t += step;
            step *= FAR_GROWTH;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::{Image, Intrinsics, Projection, Se3};

    /// A camera at the origin looking along +z at a wall 1 m away; the pixels left of the
    /// centre column see a slab 20 cm nearer (its front at 0.8 m), which hides the wall there.
    fn wall_with_slab() -> GBuffer {
        let k = Intrinsics {
            width: 64,
            height: 64,
            fx: 64.0,
            fy: 64.0,
            cx: 31.5,
            cy: 31.5,
        };
        GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view: Se3::IDENTITY,
            depth: Image::from_fn(64, 64, |u, _| if u < 24 { 0.8 } else { 1.0 }),
            normals: Image::filled(64, 64, Vec3::NEG_Z),
            weights: None,
            color: None,
            source: None,
        }
    }

    #[test]
    fn finds_the_surface_a_direction_meets_and_gives_up_behind_others() {
        let gr = wall_with_slab();
        let far = FarMarch::new(&gr);
        let x = Vec3::new(0.1, 0.0, 0.5);
        let hit = far
            .first_surface(x, Vec3::Z, Vec3::Z, 0.1, 0.5)
            .expect("the wall is 0.5 m ahead");
        assert_eq!(hit.view, 0);
        assert!(
            hit.s.abs_diff_eq(Vec3::new(0.1, 0.0, 1.0), 0.01),
            "{}",
            hit.s
        );
        // Slanted toward +x, the wall is met 0.5 m farther along z, 0.1 m to the side.
        let slanted = Vec3::new(0.2, 0.0, 1.0).normalize();
        let hit = far.first_surface(x, Vec3::Z, slanted, 0.1, 0.0).unwrap();
        assert!(
            hit.s.abs_diff_eq(Vec3::new(0.2, 0.0, 1.0), 0.02),
            "{}",
            hit.s
        );
        // Not before `from`: a surface nearer than the sample point is the SSDO's.
        assert!(far.first_surface(x, Vec3::Z, Vec3::Z, 0.6, 0.0).is_none());
        // Away from every surface, and out of the image: nothing.
        assert!(far
            .first_surface(x, Vec3::NEG_Z, Vec3::NEG_Z, 0.0, 0.0)
            .is_none());
        assert!(far.first_surface(x, Vec3::X, Vec3::X, 0.0, 0.0).is_none());
        // Toward the slab's hidden back: the march steps behind the slab's front face by more
        // than a step (it passes under it from the side the camera cannot see) and gives up.
        let under = Vec3::new(-1.0, 0.0, 0.55).normalize();
        let x_behind = Vec3::new(0.05, 0.0, 0.85);
        assert!(far
            .first_surface(x_behind, under, under, 0.0, 0.0)
            .is_none());
    }
}
