//! The direct-light shadow term of `shadows: directional` (not in the paper): the estimate's
//! dominant light shaded and shadowed explicitly, so a virtual object casts a clear, correctly
//! placed shadow instead of the 2–3 blocked SSDO directions it gets at N = 64.
//!
//! The illumination stage's `directional_ambient` readout fits one directional light of SH
//! strength a toward LD (light a·Y(LD), module `arlight_illumination::readout`) plus ambient
//! light; the estimate carries that a as `intensity` and the ambient part (its sky and ground
//! hemispheres) as `ambient_sh_world`, l_amb. The shading is that model's:
//!
//!   R(x) = T(x)·l_amb + a·max(0, n·LD)·V(x, LD),
//!
//! the first term the SSDO transfer of everything but the dominant light (as in the paper's
//! path, ambient occlusion included), the second its exact clamped cosine — which T·a·Y(LD)
//! only band-limits — times the visibility toward the light. l − a·Y(LD) in place of l_amb
//! would carry the band limit's ringing, negative beside a strong lamp (−0.03 to −0.05 of
//! irradiance on an upward face under the true light of the desk), which took a fifth of a
//! virtual object's light.
//!
//! V combines
//! - virtual occluders: rays from x through a cone of angular radius `light_radius_deg` about LD
//!   (the lamp's apparent size, `shadow_rays` rays on a Vogel spiral turned per pixel), cast
//!   exactly against the virtual meshes in the world (a bounding sphere per object, then a BVH
//!   of its triangles); the fraction that escapes.
//! - real occluders (`real_shadows`): a march from x toward LD through the real buffers (Gr and
//!   the auxiliary ones, [`RealMarch`]); 0 when a step is inside real geometry (hidden in every
//!   buffer that has a surface there). It is evaluated on Gr for Rd and reused for R′d on real
//!   pixels, so on a real pixel it only decides whether there was direct light for the virtual
//!   object to take away.
//!
//! On a virtual pixel V = V_real·V_virtual. On a real one the object takes a·max(0, n·LD)·
//! (1 − V_virtual)·s, s the share of the rays it blocks that the real march along those same
//! rays finds lit ([`real_visibility`]): where its shadow falls into a real one it takes
//! nothing, in a real penumbra only the lit part. With V_real·V_virtual there, the real
//! penumbra beside a real shadow, which one hard ray calls lit, lost the lamp's whole light
//! and turned black where a virtual shadow reached it.
use crate::field;
use crate::raster::REAL;
use arlight_core::{GBuffer, Image};
use arlight_illumination::transfer::surface;
use arlight_illumination::TransferMode;
use glam::{Affine3A, Vec3};

use crate::bvh::ObjectBvh;
use crate::mesh::PlacedObject;
use arlight_illumination::bounce::{pixel_noise, GOLDEN};
use arlight_illumination::shadow::{RealMarch, RAY_OFFSET};

/// The virtual meshes as shadow casters.
#[derive(Debug, Clone, Default)]
pub struct Casters {
    objects: Vec<ObjectBvh>,
}

impl Casters {
    /// BVHs of `objects` (built once, with the compositor).
    pub fn new(objects: &[PlacedObject]) -> Self {
        Self {
            objects: objects.iter().filter_map(ObjectBvh::new).collect(),
        }
    }

    /// Indices of the objects whose bounding sphere the cone of rays from `o` can meet, into
    /// `near`; `None` when more than it holds (then every object is a candidate).
    fn candidates(&self, o: Vec3, cone: &Cone, near: &mut [usize; 32]) -> Option<usize> {
        let mut count = 0;
        for (i, obj) in self.objects.iter().enumerate() {
            let c = obj.centre - o;
            let t = c.dot(cone.toward);
            if t < -obj.radius {
                continue;
            }
            let off_axis = (c - cone.toward * t).length();
            if off_axis <= obj.radius * (1.0 + cone.tan) + t.max(0.0) * cone.tan {
                if count == near.len() {
                    return None;
                }
                near[count] = i;
                count += 1;
            }
        }
        Some(count)
    }

    /// Whether a ray of `cone` from surface (x, n) can meet a virtual object (its bounding
    /// sphere): where not, the object casts no shadow on x.
    pub fn may_shadow(&self, x: Vec3, n: Vec3, cone: &Cone) -> bool {
        self.candidates(x + n * RAY_OFFSET, cone, &mut [0; 32]) != Some(0)
    }

    /// The exact virtual-occluder test of a ray from surface (x, n) toward direction d, for
    /// the rays of `cone`: `None` when no object's bounding sphere is within the cone (no ray
    /// is blocked).
    fn ray_test(&self, x: Vec3, n: Vec3, cone: &Cone) -> Option<impl Fn(Vec3) -> bool + '_> {
        let o = x + n * RAY_OFFSET;
        let mut near = [0usize; 32];
        // `None`: more candidates than `near` holds, every object is one.
        let count = self.candidates(o, cone, &mut near);
        if count == Some(0) {
            return None;
        }
        Some(move |d: Vec3| {
            let inv = d.recip();
            let hits = |obj: &ObjectBvh| {
                let c = obj.centre - o;
                let t = c.dot(d);
                let miss = t < -obj.radius || c.length_squared() - t * t > obj.radius.powi(2);
                !miss && obj.hit(o, d, inv, f32::INFINITY)
            };
            match count {
                Some(count) => near[..count].iter().any(|&i| hits(&self.objects[i])),
                None => self.objects.iter().any(hits),
            }
        })
    }

    /// The fraction of `cone`'s rays from surface (x, n) that miss every virtual object, the
    /// spiral turned by `turn` (radians).
    pub fn visibility(&self, x: Vec3, n: Vec3, cone: &Cone, turn: f32) -> f32 {
        let Some(blocked) = self.ray_test(x, n, cone) else {
            return 1.0;
        };
        cone.lit_share(turn, blocked)
    }

    /// The share of the rays of `cone` from surface (x, n) that a virtual object blocks which
    /// the real scene leaves lit, with `real_lit(i, d)` the real test of ray i (direction d),
    /// asked of the blocked rays only: `None` when no ray meets a virtual object (the object
    /// takes nothing there, whatever the share). Where a virtual shadow falls into a real one,
    /// the rays it blocks were already dark and it takes nothing away; in a real penumbra it
    /// takes away the lit part only.
    pub fn shared_visibility(
        &self,
        x: Vec3,
        n: Vec3,
        cone: &Cone,
        turn: f32,
        real_lit: impl Fn(usize, Vec3) -> bool,
    ) -> Option<f32> {
        let blocked = self.ray_test(x, n, cone)?;
        let (mut taken, mut covered) = (0u32, 0u32);
        for i in 0..cone.rays() {
            let d = cone.direction(i, turn);
            if blocked(d) {
                covered += 1;
                taken += u32::from(real_lit(i, d));
            }
        }
        (covered > 0).then(|| taken as f32 / covered as f32)
    }

    /// Whether a virtual object blocks direction ω from surface (x, n) within `distance`: the
    /// exact test for the virtual occluders of eq 8's samples. Screen-space occlusion (a sample
    /// point hidden from the camera counts as blocked) is right for the real scene, where Rd
    /// and R′d share it and its mistakes cancel in eq 13; a virtual object's screen-space
    /// mistakes appear in R′d alone — a dark halo on the surfaces behind its silhouette, which
    /// its rays never meet.
    pub fn blocks(&self, x: Vec3, n: Vec3, omega: Vec3, distance: f32) -> bool {
        let o = x + n * RAY_OFFSET;
        self.objects
            .iter()
            .filter_map(|obj| Within::new(obj, o, distance))
            .any(|near| near.blocks(omega))
    }

    /// Whether a ray from surface (x, n) toward one of `directions` above it (ω·n > 0) meets a
    /// virtual object's bounding sphere within `distance`: where none does, [`Self::blocks`]
    /// is false for all of them and no object changes the pixel's SSDO samples.
    pub fn may_block(&self, x: Vec3, n: Vec3, directions: &[Vec3], distance: f32) -> bool {
        let o = x + n * RAY_OFFSET;
        self.objects
            .iter()
            .filter_map(|obj| Within::new(obj, o, distance))
            .any(|near| {
                directions
                    .iter()
                    .any(|&omega| omega.dot(n) > 0.0 && near.meets_sphere(omega))
            })
    }

    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// Whether the ray o + t·d, 0 < t < `t_max` (t in units of |d|), meets a virtual object:
    /// the rasteriser's depth test at a point of a pixel other than its centre.
    pub fn hits(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        let (len, inv) = (d.length(), d.recip());
        self.objects.iter().any(|obj| {
            let c = obj.centre - o;
            let t = c.dot(d) / len;
            let miss = t < -obj.radius
                || t > t_max * len + obj.radius
                || c.length_squared() - t * t > obj.radius.powi(2);
            !miss && obj.hit(o, d, inv, t_max)
        })
    }

    /// Whether `x` is within `reach` metres of a virtual object's bounding sphere.
    pub fn near(&self, x: Vec3, reach: f32) -> bool {
        self.objects
            .iter()
            .any(|o| (o.centre - x).length_squared() <= (o.radius + reach).powi(2))
    }
}

/// An object whose bounding sphere a ray from `o` of at most `distance` can reach.
struct Within<'a> {
    obj: &'a ObjectBvh,
    o: Vec3,
    distance: f32,
    /// Centre − o, its squared length, and radius + distance.
    c: Vec3,
    cc: f32,
    reach: f32,
}

impl<'a> Within<'a> {
    fn new(obj: &'a ObjectBvh, o: Vec3, distance: f32) -> Option<Self> {
        let c = obj.centre - o;
        let (cc, reach) = (c.length_squared(), obj.radius + distance);
        (cc <= reach * reach).then_some(Self {
            obj,
            o,
            distance,
            c,
            cc,
            reach,
        })
    }

    /// Whether the ray toward unit `omega` can meet the object's bounding sphere.
    #[inline]
    fn meets_sphere(&self, omega: Vec3) -> bool {
        let (r, t) = (self.obj.radius, self.c.dot(omega));
        !(t < -r || t > self.reach || self.cc - t * t > r.powi(2))
    }

    /// Whether the ray toward unit `omega` meets the object within the distance: its bounding
    /// sphere first, then its triangles.
    #[inline]
    fn blocks(&self, omega: Vec3) -> bool {
        self.meets_sphere(omega) && self.obj.hit(self.o, omega, omega.recip(), self.distance)
    }
}

/// The dominant light seen as a disc of angular radius θ about LD, and the shadow-ray pattern
/// over it: `rays` points of a Vogel (golden-angle) spiral on the disc, uniform in area.
#[derive(Debug, Clone)]
pub struct Cone {
    pub toward: Vec3,
    e1: Vec3,
    e2: Vec3,
    /// tan θ.
    tan: f32,
    /// Spiral points (radius in [0, 1], angle).
    disk: Vec<(f32, f32)>,
}

/// 2π(1 − 1/φ), the golden angle.
const GOLDEN_ANGLE: f32 = 2.399_963_2;

impl Cone {
    pub fn new(toward: Vec3, radius_deg: f32, rays: u32) -> Self {
        let toward = toward.normalize();
        let (e1, e2) = toward.any_orthonormal_pair();
        let rays = if radius_deg > 0.0 { rays.max(1) } else { 1 };
        let disk = (0..rays)
            .map(|i| {
                let r = if rays == 1 {
                    0.0
                } else {
                    ((i as f32 + 0.5) / rays as f32).sqrt()
                };
                (r, i as f32 * GOLDEN_ANGLE)
            })
            .collect();
        Self {
            toward,
            e1,
            e2,
            tan: radius_deg.to_radians().tan(),
            disk,
        }
    }

    pub fn rays(&self) -> usize {
        self.disk.len()
    }

    /// The fraction of the rays, the spiral turned by `turn`, that `blocked(direction)` does
    /// not block. A first look with every fourth ray (spread over the disc): when they
    /// all agree the point is in the umbra or fully lit and the rest are not cast; the
    /// penumbra pays all.
    pub fn lit_share(&self, turn: f32, blocked: impl Fn(Vec3) -> bool) -> f32 {
        let rays = self.rays();
        let probe = if rays >= 8 { rays / 4 } else { rays };
        let step = rays / probe;
        let first = (0..probe)
            .filter(|k| blocked(self.direction(k * step, turn)))
            .count();
        if probe == rays {
            return 1.0 - first as f32 / rays as f32;
        }
        if first == 0 || first == probe {
            return if first == 0 { 1.0 } else { 0.0 };
        }
        let rest = (0..rays)
            .filter(|i| i % step != 0 || i / step >= probe)
            .filter(|&i| blocked(self.direction(i, turn)))
            .count();
        1.0 - (first + rest) as f32 / rays as f32
    }

    /// Ray `i` of the spiral turned by `turn`.
    #[inline]
    pub fn direction(&self, i: usize, turn: f32) -> Vec3 {
        let (r, phi) = self.disk[i];
        let (s, c) = (phi + turn).sin_cos();
        (self.toward + (self.e1 * c + self.e2 * s) * (r * self.tan)).normalize()
    }
}

/// The dominant light of one frame for the direct term.
pub struct Sun<'a> {
    pub cone: Cone,
    /// a, the SH strength of the directional light.
    pub intensity: f32,
    pub casters: &'a Casters,
    pub march: Option<RealMarch<'a>>,
}

/// Per `mode` over the pixels of `class` that are not [`field::NO_SURFACE`] (in `fast` on the
/// 4×4 grid, upsampled like the transfer), NaN elsewhere: V_real along LD, and the share of the
/// light the virtual objects block that the real scene leaves lit. V_real decides whether
/// there is direct light for a virtual object to take away (a march along the cone's other
/// rays calls lit what the camera sees in the umbra of a real object, where our march's
/// hull is rounder than the object); the share ([`Casters::shared_visibility`], where a
/// virtual object is within the cone) how much of it — in a real penumbra, which one hard ray
/// calls lit, only the lit part, so a virtual shadow reaching into it does not turn it black.
/// 1 and 1 without a march.
pub fn real_visibility(
    buffer: &GBuffer,
    class: &Image<u16>,
    sun: &Sun,
    mode: TransferMode,
) -> Image<[f32; 2]> {
    let _span = tracing::info_span!("real_shadows").entered();
    let world_from_view: Affine3A = buffer.t_world_view.to_affine();
    field::evaluate(mode, class, |u, v, _| {
        let s = surface(buffer, &world_from_view, u, v)?;
        let v_real = real_visibility_at(sun, s.x, s.n, u, v);
        let share = match &sun.march {
            Some(march) if v_real > 0.0 => {
                let noise = pixel_noise(u, v);
                let turn = noise * std::f32::consts::TAU;
                sun.casters
                    .shared_visibility(s.x, s.n, &sun.cone, turn, |i, d| {
                        let jitter = (noise + i as f32 * GOLDEN).fract();
                        s.n.dot(d) <= 0.0 || march.visibility(s.x, s.n, d, jitter) > 0.0
                    })
                    .unwrap_or(v_real)
            }
            _ => v_real,
        };
        Some([v_real, share])
    })
}

/// V_real of a virtual surface point (x, n) at pixel (u, v): the share of the cone's rays the
/// real march leaves lit, so a real object's shadow on a virtual one has the penumbra of a
/// light `light_radius_deg` wide, as the real shadows the camera sees have (one ray toward LD
/// draws its edge as a hard, pixel-ragged line across the virtual surface). A ray below the
/// surface's horizon counts as lit: the cosine takes the light away there. 1 facing away from
/// the light or without a march.
pub fn soft_real_visibility(sun: &Sun, x: Vec3, n: Vec3, u: u32, v: u32) -> f32 {
    match &sun.march {
        Some(march) if n.dot(sun.cone.toward) > 0.0 => {
            let noise = pixel_noise(u, v);
            let turn = noise * std::f32::consts::TAU;
            let rays = sun.cone.rays();
            let lit = (0..rays)
                .filter(|&i| {
                    let d = sun.cone.direction(i, turn);
                    n.dot(d) <= 0.0
                        || march.visibility(x, n, d, (noise + i as f32 * GOLDEN).fract()) > 0.0
                })
                .count();
            lit as f32 / rays as f32
        }
        _ => 1.0,
    }
}

/// [`soft_real_visibility`] over the virtual pixels of `class` (G′'s, with the objects'
/// labels), on the fast mode's 4×4 grid and upsampled within each object whatever the mode:
/// every ray of the cone marched at a sixteenth of the pixels costs what one ray at every
/// pixel does, and a penumbra a few centimetres wide is smooth on that grid (per-pixel
/// subsets of the rays would speckle it). NaN where the upsampling has no sample.
pub fn virtual_real_visibility(buffer: &GBuffer, class: &Image<u16>, sun: &Sun) -> Image<[f32; 1]> {
    let _span = tracing::info_span!("virtual_real_shadows").entered();
    let world_from_view: Affine3A = buffer.t_world_view.to_affine();
    field::evaluate(TransferMode::Fast, class, |u, v, _| {
        let s = surface(buffer, &world_from_view, u, v)?;
        Some([soft_real_visibility(sun, s.x, s.n, u, v)])
    })
}

/// V_real of one surface point (x, n) at pixel (u, v): 1 facing away from the light (the
/// cosine is 0 there anyway) or without a march.
#[inline]
pub fn real_visibility_at(sun: &Sun, x: Vec3, n: Vec3, u: u32, v: u32) -> f32 {
    match &sun.march {
        Some(march) if n.dot(sun.cone.toward) > 0.0 => {
            march.visibility(x, n, sun.cone.toward, pixel_noise(u, v))
        }
        _ => 1.0,
    }
}

/// The direct term a·max(0, n·LD)·V at full resolution over the pixels of `class` (G′'s, with
/// the objects' labels), as a pair: without the virtual casters (on real pixels: Rd's) and with
/// them (R′d's). `v_real`: V_real of the real pixels ([`real_visibility`]); `v_virtual`: that
/// of the virtual pixels ([`virtual_real_visibility`]; where it has no value, one ray toward
/// LD), which have no first value (NaN).
pub fn direct_terms(
    buffer: &GBuffer,
    class: &Image<u16>,
    sun: &Sun,
    v_real: &Image<[f32; 2]>,
    v_virtual: &Image<[f32; 1]>,
) -> Image<[f32; 2]> {
    let _span = tracing::info_span!("direct_term").entered();
    let (w, h) = (buffer.depth.width(), buffer.depth.height());
    let world_from_view: Affine3A = buffer.t_world_view.to_affine();
    let mut out = Image::filled(w, h, [f32::NAN; 2]);
    let toward = sun.cone.toward;
    out.par_update(|u, v, px| {
        let c = *class.get(u, v);
        if c == field::NO_SURFACE {
            return;
        }
        let Some(s) = surface(buffer, &world_from_view, u, v) else {
            return;
        };
        let real = c == REAL;
        let cos = s.n.dot(toward);
        if cos <= 0.0 {
            *px = [if real { 0.0 } else { f32::NAN }, 0.0];
            return;
        }
        let [vr, share] = if real {
            *v_real.get(u, v)
        } else {
            let [soft] = *v_virtual.get(u, v);
            let v = if soft.is_finite() {
                soft
            } else {
                real_visibility_at(sun, s.x, s.n, u, v)
            };
            [v; 2]
        }
        .map(|x| {
            if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                1.0
            }
        });
        let vv = if share > 0.0 {
            let turn = pixel_noise(u, v) * std::f32::consts::TAU;
            sun.casters.visibility(s.x, s.n, &sun.cone, turn)
        } else {
            1.0
        };
        // The virtual objects take the share of their rays the real scene leaves lit.
        let direct = sun.intensity * cos * vr;
        let direct_prime = sun.intensity * cos * (vr - (1.0 - vv) * share.min(vr)).max(0.0);
        *px = [if real { direct } else { f32::NAN }, direct_prime];
    });
    out
}

#[cfg(test)]
mod tests;
