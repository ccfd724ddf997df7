//! The rectangular area lamp: placement from azimuth/elevation/distance (facing the reference
//! point, as in the Mitsuba README), uniform sampling for direct light, and which placement is
//! active in which frame (`switch` = dynamic lighting, the lamp moves halfway).
use crate::error::SynthError;
use crate::geometry::{Ray, T_MIN};
use crate::scene::{Placement, Scene};
use glam::Vec3;

/// A one-sided Lambertian rectangle emitting `radiance` from its front (`normal`) side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RectLamp {
    pub center: Vec3,
    /// Unit emitting normal, pointing at the reference point.
    pub normal: Vec3,
    /// Half-edge vectors spanning the rectangle (horizontal `u`, `v = normal × u`).
    pub half_u: Vec3,
    pub half_v: Vec3,
    pub radiance: Vec3,
    pub placement: Placement,
    pub distance: f32,
}

impl RectLamp {
    /// The lamp of `scene` at `placement`: centre = reference + distance·(cos el cos az,
    /// cos el sin az, sin el), facing the reference point, one edge horizontal.
    pub fn place(scene: &Scene, placement: Placement) -> Self {
        let dir = direction(placement);
        let normal = -dir;
        let u = Vec3::Z.cross(dir).try_normalize().unwrap_or(Vec3::X);
        let v = normal.cross(u);
        let s = scene.lamp.size;
        Self {
            center: scene.reference() + dir * scene.lamp.distance,
            normal,
            half_u: u * (s[0] * 0.5),
            half_v: v * (s[1] * 0.5),
            radiance: Vec3::from(scene.lamp.radiance),
            placement,
            distance: scene.lamp.distance,
        }
    }

    pub fn area(&self) -> f32 {
        4.0 * self.half_u.length() * self.half_v.length()
    }

    /// The lamp point at (a, b) ∈ [0,1)²; uniform in area.
    #[inline]
    pub fn point(&self, a: f32, b: f32) -> Vec3 {
        self.center + self.half_u * (2.0 * a - 1.0) + self.half_v * (2.0 * b - 1.0)
    }

    /// Where a ray meets the rectangle: distance and whether it sees the emitting side.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<(f32, bool)> {
        let denom = ray.dir.dot(self.normal);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = (self.center - ray.origin).dot(self.normal) / denom;
        if !(t > T_MIN && t < t_max) {
            return None;
        }
        let p = ray.origin + ray.dir * t - self.center;
        let inside = p.dot(self.half_u).abs() <= self.half_u.length_squared()
            && p.dot(self.half_v).abs() <= self.half_v.length_squared();
        inside.then_some((t, denom < 0.0))
    }
}

/// Unit world direction of a placement (the README's (cos el cos az, cos el sin az, sin el)).
pub fn direction(p: Placement) -> Vec3 {
    let (az, el) = (p.azimuth_deg.to_radians(), p.elevation_deg.to_radians());
    Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin())
}

/// Which lamp placement lights which frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LightSchedule {
    /// The placements used, in order, by name.
    pub lamps: Vec<(String, RectLamp)>,
    /// The first frame lit by `lamps[1]`, for `switch`.
    pub switch_frame: Option<usize>,
}

impl LightSchedule {
    /// `light` is a placement name of the scene, or `switch` (halfway through `frames`).
    pub fn new(scene: &Scene, light: &str, frames: usize) -> Result<Self, SynthError> {
        let lamp = |name: &str| {
            scene
                .lamp
                .placements
                .get(name)
                .map(|p| (name.to_owned(), RectLamp::place(scene, *p)))
        };
        if light == "switch" {
            let [a, b] = &scene.lamp.switch;
            // Both names were checked against the placements when the scene was loaded.
            let lamps = [lamp(a), lamp(b)].into_iter().flatten().collect();
            return Ok(Self {
                lamps,
                switch_frame: Some(frames / 2),
            });
        }
        match lamp(light) {
            Some(l) => Ok(Self {
                lamps: vec![l],
                switch_frame: None,
            }),
            None => Err(SynthError::UnknownLight {
                name: light.into(),
                scene: scene.name.clone(),
                known: scene
                    .lamp
                    .placements
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", "),
                switch_from: scene.lamp.switch[0].clone(),
                switch_to: scene.lamp.switch[1].clone(),
            }),
        }
    }

    /// Index into `lamps` of the lamp that is on in `frame`.
    pub fn active_index(&self, frame: usize) -> usize {
        match self.switch_frame {
            Some(s) if frame >= s && self.lamps.len() > 1 => 1,
            _ => 0,
        }
    }

    pub fn active(&self, frame: usize) -> &(String, RectLamp) {
        &self.lamps[self.active_index(frame)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn front_left_matches_the_mitsuba_lamp() {
        // lights.json: center_world [-0.909039, -0.909039, 1.982089], normal [0.4545, 0.4545, -0.7660].
        let scene = Scene::load("desk").unwrap();
        let s = LightSchedule::new(&scene, "front_left", 30).unwrap();
        let l = s.active(0).1;
        for (a, b) in l
            .center
            .to_array()
            .iter()
            .zip([-0.909039, -0.909039, 1.982089])
        {
            assert_abs_diff_eq!(*a, b, epsilon = 1e-5);
        }
        assert_abs_diff_eq!(l.normal.z, -0.766044, epsilon = 1e-5);
        assert_abs_diff_eq!(l.area(), 0.25, epsilon = 1e-6);
        assert_abs_diff_eq!(l.half_u.z, 0.0);
    }

    #[test]
    fn switch_changes_lamp_halfway() {
        let scene = Scene::load("desk").unwrap();
        let s = LightSchedule::new(&scene, "switch", 10).unwrap();
        assert_eq!(s.active(4).0, "front_left");
        assert_eq!(s.active(5).0, "front_right");
        assert_eq!(s.switch_frame, Some(5));
    }
}
