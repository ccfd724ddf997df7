//! First-bounce light between surfaces (eq 10), as the light fit (module [`crate::direct`]) and
//! the compositor's indirect light both shade it: a sample direction ωj of x blocked by a surface
//! point sj makes sj a small diffuse emitter toward x, and one that nothing blocks within the
//! sample radius r is followed on through Gr ([`FarMarch`]) to the real surface it meets, whose
//! observed colour is its light. The fit must explain Ic with the bounce the compositor adds to
//! a virtual surface, or its ambient terms absorb the real surfaces' bounce light between each
//! other and the compositor adds it to a virtual object twice.
//!
//! Eq 10 per source, in the units of Rd = T·l (the intensity of a real surface of the reference
//! albedo A_r): (A_r/π)·(1 − K)·Is(sj)·max(0, n(x)·tj)·ΔΩj ([`source_weight`]).
use crate::selection::linear_intensity;
use crate::shadow::{MARCH_BIAS, MARCH_START, RAY_OFFSET};
use crate::solve::CHANNELS;
use crate::transfer::{surface, RadianceTransfer, SampleVisit, Surface};
use crate::visibility::{nearest_pixel, Occluder, Occluders};
use arlight_core::sh::{ShCoeffs, COEFFS};
use arlight_core::GBuffer;
use glam::{Affine3A, Vec3};
use std::f32::consts::PI;

/// The golden ratio's fractional part: successive directions' march jitters, offset by it from
/// the pixel's noise, spread evenly over [0, 1).
pub const GOLDEN: f32 = 0.618_034;

/// Eq 10's weight of source sj (at `s`, unit normal `n_s`) toward surface (x, n), times its
/// intensity Is the bounce light: (A_r/π)·blocked·max(0, n·tj)·ΔΩ with tj = (sj − x)/|sj − x|;
/// `None` unless x faces sj and sj faces x (eq 12's G, read as "sj faces x": Fig. 5b's s1
/// "faces away from x and hence does not reflect light").
#[inline]
pub fn source_weight(
    (x, n): (Vec3, Vec3),
    (s, n_s): (Vec3, Vec3),
    blocked: f32,
    solid_angle: f32,
    reference_albedo: f32,
) -> Option<f32> {
    let t = (s - x).try_normalize()?;
    let (cos_x, cos_s) = (n.dot(t), -n_s.dot(t));
    (cos_x > 0.0 && cos_s > 0.0 && blocked > 0.0)
        .then(|| reference_albedo / PI * blocked * cos_x * solid_angle)
}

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

/// The real surface a direction the SSDO found unblocked meets: the source of the bounce light
/// its sample did not see (eq 10's sj beyond the radius r of eq 7, or nearer than the depth
/// bias of eq 8). A virtual sphere's lower half faces the table over a solid angle of nearly
/// 2π, but its samples end within r of it, above the table or less than the bias below it,
/// unblocked; without this march those directions get l(ω), the estimate's light from below,
/// which is nearly dark. The march starts at the surface, not at the sample point: a sample
/// point less than the bias behind the table passed the SSDO's test, and a march from there
/// would start behind the table and give up.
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

    /// The first real surface along `omega` from surface (x, n),
    /// as an occluder of Gr (view 0); `jitter` in [0, 1) shifts the steps.
    pub fn first_surface(&self, x: Vec3, n: Vec3, omega: Vec3, jitter: f32) -> Option<Occluder> {
        let o = x + n * RAY_OFFSET;
        let mut step = FAR_FIRST_STEP;
        let mut t = MARCH_START + jitter * step;
        while t <= FAR_DISTANCE {
            let p = self.view_from_world.transform_point3(o + omega * t);
            let (uv, depth_p) = self.gr.projection.project(p)?;
            let (u, v) = (nearest_pixel(uv.x), nearest_pixel(uv.y));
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

    /// The source of unblocked sample `j` (1-based, its jitter turned from `noise`) of surface
    /// `s`: the real surface its direction meets ([`Self::first_surface`]), with the
    /// direction's share of T (eq 6's Y(ω)·cos·ΔΩ) added to `t_far`, since the light x gets
    /// from there is that surface's bounce, not l(ω).
    #[inline]
    pub fn source(
        &self,
        s: Surface,
        sample: &SampleVisit,
        (noise, j): (f32, u32),
        t_far: &mut ShCoeffs,
    ) -> Option<Occluder> {
        let jitter = (noise + j as f32 * GOLDEN).fract();
        let occluder = self.first_surface(s.x, s.n, sample.omega, jitter)?;
        for (tz, yz) in t_far.iter_mut().zip(sample.weight) {
            *tz += sample.cosine * yz;
        }
        Some(occluder)
    }
}

/// A real surface's light split as the light fit needs it ([`RealBounce::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceBounce {
    /// The bounce light from sources the camera sees (blocked samples whose occluder is Gr's,
    /// and the far march's hits): their observed Ic, [`CHANNELS`] order, image units.
    pub observed: [f32; CHANNELS],
    /// The bounce light per unit of the dominant light's strength a from sources only an
    /// auxiliary view shows: eq 10's model source, a surface of albedo A_r lit by the light
    /// toward ω without a further visibility test, max(0, n(sj)·ω).
    pub per_strength: f32,
    /// T(x) without the directions the far march found a real surface along: the directions
    /// in which l itself reaches x.
    pub t_open: ShCoeffs,
}

/// The first-bounce light of real surfaces in one frame: the light fit's transfer and
/// occluders (Gr, then the auxiliary views), Gr's colours and the far march through Gr.
pub struct RealBounce<'a> {
    transfer: &'a RadianceTransfer,
    occluders: Occluders<'a>,
    views: Vec<(&'a GBuffer, Affine3A)>,
    far: FarMarch<'a>,
    reference_albedo: f32,
    solid_angle: f32,
}

impl<'a> RealBounce<'a> {
    /// `gr` (with colour) and `aux` as the fit's transfer tests them; `reference_albedo`: A_r.
    pub fn new(
        transfer: &'a RadianceTransfer,
        gr: &'a GBuffer,
        aux: &'a [GBuffer],
        reference_albedo: f32,
    ) -> Self {
        let views = std::iter::once(gr)
            .chain(aux)
            .map(|b| (b, b.t_world_view.to_affine()))
            .collect();
        Self {
            transfer,
            occluders: transfer.occluders(gr, aux),
            views,
            far: FarMarch::new(gr),
            reference_albedo,
            solid_angle: 4.0 * PI / transfer.pattern().omega().len() as f32,
        }
    }

    /// The bounce light of surface `s` at transfer block `block` with the dominant light toward
    /// `omega`; `noise` in [0, 1) turns the far march's jitter (one value per pixel).
    pub fn at(&self, s: Surface, block: (u32, u32), omega: Vec3, noise: f32) -> SurfaceBounce {
        let mut observed = [0.0f32; CHANNELS];
        let mut per_strength = 0.0f32;
        let mut t_far = [0.0f32; COEFFS];
        let mut j = 0u32;
        let mut t = self
            .transfer
            .transfer_t_visiting(&self.occluders, s, block, |sample| {
                j += 1;
                let (occluder, blocked) = match sample.occluder {
                    Some(o) if sample.k < 1.0 => (o, 1.0 - sample.k),
                    _ if sample.k >= 1.0 => {
                        let Some(o) = self.far.source(s, sample, (noise, j), &mut t_far) else {
                            return;
                        };
                        (o, 1.0)
                    }
                    _ => return,
                };
                let (view, world_from_view) = self.views[occluder.view];
                let (u, v) = occluder.pixel;
                let Some(n_s) = world_from_view
                    .transform_vector3(*view.normals.get(u, v))
                    .try_normalize()
                else {
                    return;
                };
                let Some(weight) = source_weight(
                    (s.x, s.n),
                    (occluder.s, n_s),
                    blocked,
                    self.solid_angle,
                    self.reference_albedo,
                ) else {
                    return;
                };
                match (occluder.view, &view.color) {
                    (0, Some(color)) => {
                        let is = linear_intensity(*color.get(u, v));
                        for (o, i) in observed.iter_mut().zip(is) {
                            *o += weight * i;
                        }
                    }
                    _ => per_strength += weight * n_s.dot(omega).max(0.0),
                }
            });
        for (tz, fz) in t.iter_mut().zip(&t_far) {
            *tz -= fz;
        }
        SurfaceBounce {
            observed,
            per_strength,
            t_open: t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::{Image, Se3};

    /// A camera at the origin looking along +z at a wall 1 m away; the pixels left of the
    /// centre column see a slab 20 cm nearer (its front at 0.8 m), which hides the wall there.
    fn wall_with_slab() -> GBuffer {
        crate::test_views::stepped_view(Se3::IDENTITY, 24)
    }

    #[test]
    fn finds_the_surface_a_direction_meets_and_gives_up_behind_others() {
        let gr = wall_with_slab();
        let far = FarMarch::new(&gr);
        let x = Vec3::new(0.1, 0.0, 0.5);
        let hit = far
            .first_surface(x, Vec3::Z, Vec3::Z, 0.5)
            .expect("the wall is 0.5 m ahead");
        assert_eq!(hit.view, 0);
        assert!(
            hit.s.abs_diff_eq(Vec3::new(0.1, 0.0, 1.0), 0.01),
            "{}",
            hit.s
        );
        // Slanted toward +x, the wall is met 0.5 m farther along z, 0.1 m to the side.
        let slanted = Vec3::new(0.2, 0.0, 1.0).normalize();
        let hit = far.first_surface(x, Vec3::Z, slanted, 0.0).unwrap();
        assert!(
            hit.s.abs_diff_eq(Vec3::new(0.2, 0.0, 1.0), 0.02),
            "{}",
            hit.s
        );
        // From 4 cm away the wall is found too, nearer than a sample point 5 cm out that the
        // SSDO's 3 cm bias let pass.
        let near = Vec3::new(0.1, 0.0, 0.96);
        let hit = far.first_surface(near, Vec3::Z, Vec3::Z, 0.0);
        assert!(hit.is_some_and(|h| (h.s.z - 1.0).abs() < 0.01), "{hit:?}");
        // Away from every surface, and out of the image: nothing.
        assert!(far
            .first_surface(x, Vec3::NEG_Z, Vec3::NEG_Z, 0.0)
            .is_none());
        assert!(far.first_surface(x, Vec3::X, Vec3::X, 0.0).is_none());
        // Toward the slab's hidden back: the march steps behind the slab's front face by more
        // than a step (it passes under it from the side the camera cannot see) and gives up.
        let under = Vec3::new(-1.0, 0.0, 0.55).normalize();
        let x_behind = Vec3::new(0.05, 0.0, 0.85);
        assert!(far.first_surface(x_behind, under, under, 0.0).is_none());
    }

    /// A point 10 cm in front of the wall of [`wall_with_slab`], facing it, with the wall's
    /// right part (u ≥ 24) grey at linear 0.2: it receives the wall's bounce, A_r·Ic times the
    /// cosine-weighted share of its hemisphere the wall covers, and l from no direction the
    /// wall fills.
    #[test]
    fn a_surface_facing_a_wall_gets_its_observed_light_in_place_of_l() {
        let mut gr = wall_with_slab();
        let grey = arlight_core::image::linear_to_srgb8(0.2);
        gr.color = Some(Image::filled(64, 64, [grey; 3]));
        let pattern = crate::SamplingPattern::new(400, 7).unwrap();
        let transfer =
            RadianceTransfer::new(pattern, 0.05, 0.01, crate::VisibilityMode::Continuous);
        let bounce = RealBounce::new(&transfer, &gr, &[], 0.5);
        let s = Surface {
            x: Vec3::new(0.25, 0.0, 0.9),
            n: Vec3::Z,
        };
        let b = bounce.at(s, (0, 0), Vec3::X, 0.3);
        // Seen from 10 cm, the wall's visible part (x from 0.05 m on, y within ±0.5 m) fills
        // nearly the whole hemisphere toward it: the bounce is close to A_r·Ic = 0.1.
        let ic = arlight_core::image::srgb_to_linear(grey);
        let lum = b.observed[0];
        assert!(lum > 0.8 * 0.5 * ic && lum <= 0.5 * ic * 1.05, "{lum}");
        // The open transfer keeps only the directions the wall leaves: a constant radiance of
        // 1 reaches x with π·(uncovered share), a tenth of π or less.
        let open = open_irradiance(&b.t_open);
        assert!(open.abs() < 0.1 * PI, "{open}");
        // No auxiliary view: no source is lit by the model.
        assert_eq!(b.per_strength, 0.0);
        // Facing away from the wall, nothing bounces onto it and l comes from everywhere.
        let away = bounce.at(
            Surface {
                n: Vec3::NEG_Z,
                ..s
            },
            (0, 0),
            Vec3::X,
            0.3,
        );
        assert_eq!(away.observed, [0.0; CHANNELS]);
        let open = open_irradiance(&away.t_open);
        assert!((open - PI).abs() < 0.05 * PI, "{open}");
    }

    /// T·l for a constant radiance of 1 over the sphere (sky plus ground).
    fn open_irradiance(t: &ShCoeffs) -> f32 {
        let [sky, ground] = crate::readout::ambient_terms();
        t.iter()
            .zip(sky.iter().zip(&ground))
            .map(|(t, (a, g))| t * (a + g))
            .sum()
    }
}
