//! The path tracer: the scene's primitives placed for one frame plus the active lamp, and the
//! radiance estimate of one camera sample. Diffuse surfaces only; next-event estimation toward the
//! area lamp (ray-traced soft shadows), cosine-weighted bounces that pick up the constant
//! environment when they escape (visibility included), up to `max_depth` path segments counted as
//! Mitsuba counts them (2 = direct light only, at least 2 here; Mitsuba's reference used 4).
use crate::geometry::{Ray, Shape, T_MIN};
use crate::lamp::RectLamp;
use crate::rng::Rng;
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, TAU};

/// What a ray meets first.
#[derive(Debug, Clone, Copy)]
pub enum Surface {
    /// A scene object: distance, outward normal, albedo.
    Object { t: f32, normal: Vec3, albedo: Vec3 },
    /// The lamp rectangle: distance, and whether its emitting side faces the ray.
    Lamp { t: f32, front: bool },
}

impl Surface {
    pub fn t(&self) -> f32 {
        match *self {
            Surface::Object { t, .. } | Surface::Lamp { t, .. } => t,
        }
    }
}

/// The scene as it stands in one frame.
#[derive(Debug, Clone)]
pub struct FrameGeometry {
    shapes: Vec<Shape>,
    albedo: Vec<Vec3>,
    pub lamp: RectLamp,
    pub environment: Vec3,
}

impl FrameGeometry {
    /// Objects moved to time `time` (seconds after frame 0), lit by `lamp`.
    pub fn new(scene: &Scene, lamp: RectLamp, time: f32) -> Self {
        Self {
            shapes: scene
                .objects
                .iter()
                .map(|o| o.shape.prepare(o.offset_at(time)))
                .collect(),
            albedo: scene.objects.iter().map(|o| Vec3::from(o.albedo)).collect(),
            lamp,
            environment: Vec3::from(scene.environment_radiance),
        }
    }

    /// Nearest object hit (the lamp is not an object).
    fn nearest_object(&self, ray: &Ray, t_max: f32) -> Option<(f32, Vec3, usize)> {
        let mut best: Option<(f32, Vec3, usize)> = None;
        for (i, s) in self.shapes.iter().enumerate() {
            if let Some((t, n)) = s.intersect(ray, best.map_or(t_max, |b| b.0)) {
                best = Some((t, n, i));
            }
        }
        best
    }

    /// What the ray meets first, the lamp included (it occludes like any shape, as in Mitsuba).
    pub fn trace(&self, ray: &Ray) -> Option<Surface> {
        let obj = self.nearest_object(ray, f32::INFINITY);
        let lamp = self.lamp.intersect(ray, obj.map_or(f32::INFINITY, |o| o.0));
        match (obj, lamp) {
            (_, Some((t, front))) => Some(Surface::Lamp { t, front }),
            (Some((t, normal, i)), None) => Some(Surface::Object {
                t,
                normal,
                albedo: self.albedo[i],
            }),
            (None, None) => None,
        }
    }

    /// Whether any object blocks the segment from `origin` along `dir` up to `t_max`.
    fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.shapes
            .iter()
            .any(|s| s.intersect(ray, t_max).is_some())
    }

    /// Direct light from the lamp at `x` (normal `n`, facing the viewer), one lamp sample at
    /// (a, b): L·(ρ/π)·cosθₓ·cosθₗ·A/r² · V (area-measure estimator).
    fn lamp_light(&self, x: Vec3, n: Vec3, albedo: Vec3, a: f32, b: f32) -> Vec3 {
        let p = self.lamp.point(a, b);
        let w = p - x;
        let d2 = w.length_squared();
        let d = d2.sqrt();
        let w = w / d;
        let cos_x = n.dot(w);
        let cos_l = -self.lamp.normal.dot(w);
        if cos_x <= 0.0 || cos_l <= 0.0 {
            return Vec3::ZERO;
        }
        let shadow = Ray {
            origin: x + n * T_MIN,
            dir: w,
        };
        if self.occluded(&shadow, d - 2.0 * T_MIN) {
            return Vec3::ZERO;
        }
        self.lamp.radiance * albedo * (FRAC_1_PI * cos_x * cos_l * self.lamp.area() / d2)
    }

    /// Radiance arriving at the camera along `ray` whose first hit is `first`; `lamp_uv` is the
    /// stratified lamp sample of the first vertex (later vertices draw theirs from `rng`).
    pub fn radiance(
        &self,
        ray: &Ray,
        first: Option<Surface>,
        lamp_uv: (f32, f32),
        max_depth: u32,
        rng: &mut Rng,
    ) -> Vec3 {
        let mut hit = first;
        let mut dir = ray.dir;
        let mut origin = ray.origin;
        let mut throughput = Vec3::ONE;
        let mut sum = Vec3::ZERO;
        for vertex in 1..max_depth {
            let (t, normal, albedo) = match hit {
                None => return sum + throughput * self.environment,
                Some(Surface::Lamp { front, .. }) => {
                    // Only camera rays count the lamp's emission: later vertices took it by
                    // next-event estimation already.
                    return if vertex == 1 && front {
                        self.lamp.radiance
                    } else {
                        sum
                    };
                }
                Some(Surface::Object { t, normal, albedo }) => (t, normal, albedo),
            };
            let x = origin + dir * t;
            let n = if normal.dot(dir) > 0.0 {
                -normal
            } else {
                normal
            };
            let (a, b) = if vertex == 1 {
                lamp_uv
            } else {
                (rng.next_f32(), rng.next_f32())
            };
            sum += throughput * self.lamp_light(x, n, albedo, a, b);
            throughput *= albedo;
            dir = cosine_sample(n, rng.next_f32(), rng.next_f32());
            origin = x + n * T_MIN;
            hit = self.trace(&Ray { origin, dir });
        }
        // The last bounce direction still sees the environment (path length = max_depth).
        match hit {
            None => sum + throughput * self.environment,
            _ => sum,
        }
    }
}

/// A direction about `n` with density cos θ / π (Malley's method), so the diffuse estimator's
/// weight ρ·cos θ/π / pdf is just ρ.
#[inline]
fn cosine_sample(n: Vec3, u1: f32, u2: f32) -> Vec3 {
    let r = u1.sqrt();
    let phi = TAU * u2;
    let (t, b) = n.any_orthonormal_pair();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_samples_stay_in_the_hemisphere_with_mean_cos_two_thirds() {
        let n = Vec3::new(0.3, -0.4, 0.866).normalize();
        let mut rng = Rng::new(0, 0, 0, 0);
        let m = 20_000;
        let mut sum = 0.0;
        for _ in 0..m {
            let d = cosine_sample(n, rng.next_f32(), rng.next_f32());
            assert!(d.dot(n) >= -1e-6);
            sum += d.dot(n);
        }
        assert!((sum / m as f32 - 2.0 / 3.0).abs() < 0.01);
    }
}
