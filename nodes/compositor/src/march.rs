//! Marches through the real buffers, not in the paper: its SSDO (eq 8) only tests sample points
//! within the sample radius r, so a real surface farther away neither shadows a virtual object
//! nor lights it.
//! - [`RealMarch`] (in `arlight_illumination::shadow`, which the light fit shares): whether a
//!   point is inside the real scene's visual hull, for the real occluders of the direct term
//!   ([`crate::directional`]).
//! - [`FarMarch`]: the first real surface Gr shows along a direction, the source of a virtual
//!   surface's bounce light beyond r ([`crate::shading::virtual_pixels`]).
use arlight_core::GBuffer;
use arlight_illumination::shadow::{MARCH_BIAS, MARCH_START, RAY_OFFSET};
use arlight_illumination::transfer::surface;
use arlight_illumination::Occluder;
use glam::{Affine3A, Vec3};

/// Interleaved gradient noise (Jimenez 2014) in [0, 1): a per-pixel turn of the ray spiral and
/// jitter of the march, so the few rays give fine noise, not bands.
#[inline]
pub fn pixel_noise(u: u32, v: u32) -> f32 {
    (52.982_918 * (0.067_110_56 * u as f32 + 0.005_837_15 * v as f32).fract()).fract()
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
