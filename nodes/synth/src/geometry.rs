//! Analytic primitives and their ray intersections: a finite horizontal plane, a box turned about
//! the vertical axis (yaw), a sphere and an upright cylinder, the shapes Mitsuba's reference scene
//! is made of (`objects.json`). Exact intersections, so depth is exact to float precision.
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A primitive as the scene file describes it (world frame, z up, metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Primitive {
    /// Horizontal rectangle at height `center.z`, `size` = extent along x and y.
    Plane {
        center: [f32; 3],
        size: [f32; 2],
    },
    /// Box with edge lengths `size` (x, y, z before the yaw), turned by `yaw_deg` about +z.
    Box {
        center: [f32; 3],
        size: [f32; 3],
        #[serde(default)]
        yaw_deg: f32,
    },
    Sphere {
        center: [f32; 3],
        radius: f32,
    },
    /// Upright cylinder from `base` (centre of the bottom cap) up by `height`.
    Cylinder {
        base: [f32; 3],
        radius: f32,
        height: f32,
    },
}

impl Primitive {
    /// Rejects degenerate sizes, which would give NaN normals.
    pub fn validate(&self) -> Result<(), &'static str> {
        let positive = |v: &[f32]| v.iter().all(|x| x.is_finite() && *x > 0.0);
        let ok = match self {
            Primitive::Plane { size, .. } => positive(size),
            Primitive::Box { size, .. } => positive(size),
            Primitive::Sphere { radius, .. } => positive(&[*radius]),
            Primitive::Cylinder { radius, height, .. } => positive(&[*radius, *height]),
        };
        if ok {
            Ok(())
        } else {
            Err("sizes, radii and heights must be positive metres")
        }
    }

    /// The primitive moved by `offset`, in the form the intersection code wants.
    pub fn prepare(&self, offset: Vec3) -> Shape {
        match *self {
            Primitive::Plane { center, size } => Shape::Plane {
                center: Vec3::from(center) + offset,
                half: [size[0] * 0.5, size[1] * 0.5],
            },
            Primitive::Box {
                center,
                size,
                yaw_deg,
            } => {
                let (sin, cos) = yaw_deg.to_radians().sin_cos();
                Shape::Box {
                    center: Vec3::from(center) + offset,
                    half: Vec3::from(size) * 0.5,
                    cos,
                    sin,
                }
            }
            Primitive::Sphere { center, radius } => Shape::Sphere {
                center: Vec3::from(center) + offset,
                radius,
            },
            Primitive::Cylinder {
                base,
                radius,
                height,
            } => Shape::Cylinder {
                base: Vec3::from(base) + offset,
                radius,
                height,
            },
        }
    }
}

/// A ray `origin + t·dir`, `dir` unit length.
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

/// A primitive placed for one frame, with precomputed yaw.
#[derive(Debug, Clone, Copy)]
pub enum Shape {
    Plane {
        center: Vec3,
        half: [f32; 2],
    },
    Box {
        center: Vec3,
        half: Vec3,
        cos: f32,
        sin: f32,
    },
    Sphere {
        center: Vec3,
        radius: f32,
    },
    Cylinder {
        base: Vec3,
        radius: f32,
        height: f32,
    },
}

/// Hits closer than this are the surface the ray left (self-intersection guard, metres).
pub const T_MIN: f32 = 1e-4;

impl Shape {
    /// Nearest hit in (T_MIN, t_max): distance and outward unit normal.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<(f32, Vec3)> {
        match *self {
            Shape::Plane { center, half } => {
                if ray.dir.z.abs() < 1e-12 {
                    return None;
                }
                let t = (center.z - ray.origin.z) / ray.dir.z;
                if !(t > T_MIN && t < t_max) {
                    return None;
                }
                let p = ray.origin + ray.dir * t - center;
                (p.x.abs() <= half[0] && p.y.abs() <= half[1]).then_some((t, Vec3::Z))
            }
            Shape::Box {
                center,
                half,
                cos,
                sin,
            } => {
                // Into the box frame: rotate by −yaw about z.
                let rot = |v: Vec3| Vec3::new(cos * v.x + sin * v.y, -sin * v.x + cos * v.y, v.z);
                let o = rot(ray.origin - center);
                let d = rot(ray.dir);
                let inv = d.recip();
                let t0 = (-half - o) * inv;
                let t1 = (half - o) * inv;
                let (lo, hi) = (t0.min(t1), t0.max(t1));
                let t_near = lo.max_element();
                let t_far = hi.min_element();
                if t_near > t_far {
                    return None;
                }
                let t = if t_near > T_MIN { t_near } else { t_far };
                if !(t > T_MIN && t < t_max) {
                    return None;
                }
                let p = (o + d * t) / half;
                let a = p.abs();
                let local = if a.x >= a.y && a.x >= a.z {
                    Vec3::new(p.x.signum(), 0.0, 0.0)
                } else if a.y >= a.z {
                    Vec3::new(0.0, p.y.signum(), 0.0)
                } else {
                    Vec3::new(0.0, 0.0, p.z.signum())
                };
                let n = Vec3::new(
                    cos * local.x - sin * local.y,
                    sin * local.x + cos * local.y,
                    local.z,
                );
                Some((t, n))
            }
            Shape::Sphere { center, radius } => {
                let oc = ray.origin - center;
                let b = oc.dot(ray.dir);
                let c = oc.length_squared() - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t = if -b - s > T_MIN { -b - s } else { -b + s };
                (t > T_MIN && t < t_max).then(|| (t, (ray.origin + ray.dir * t - center) / radius))
            }
            Shape::Cylinder {
                base,
                radius,
                height,
            } => cylinder_hit(ray, base, radius, height, t_max),
        }
    }
}

/// Nearest hit of an upright cylinder: its side (a quadratic in the xy plane) or one of its caps.
fn cylinder_hit(
    ray: &Ray,
    base: Vec3,
    radius: f32,
    height: f32,
    t_max: f32,
) -> Option<(f32, Vec3)> {
    let o = ray.origin - base;
    let d = ray.dir;
    let mut best: Option<(f32, Vec3)> = None;
    let mut consider = |t: f32, n: Vec3| {
        if t > T_MIN && t < best.map_or(t_max, |b| b.0) {
            best = Some((t, n));
        }
    };
    let a = d.x * d.x + d.y * d.y;
    if a > 1e-12 {
        let b = o.x * d.x + o.y * d.y;
        let c = o.x * o.x + o.y * o.y - radius * radius;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let s = disc.sqrt();
            for t in [(-b - s) / a, (-b + s) / a] {
                let p = o + d * t;
                if (0.0..=height).contains(&p.z) {
                    consider(t, Vec3::new(p.x / radius, p.y / radius, 0.0));
                }
            }
        }
    }
    if d.z.abs() > 1e-12 {
        for (z, n) in [(0.0, -Vec3::Z), (height, Vec3::Z)] {
            let t = (z - o.z) / d.z;
            let p = o + d * t;
            if p.x * p.x + p.y * p.y <= radius * radius {
                consider(t, n);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray {
            origin: Vec3::from(o),
            dir: Vec3::from(d).normalize(),
        }
    }

    #[test]
    fn sphere_hit_distance_and_normal() {
        let s = Primitive::Sphere {
            center: [0.0, 0.0, 1.0],
            radius: 0.5,
        }
        .prepare(Vec3::ZERO);
        let (t, n) = s
            .intersect(&ray([0.0, -3.0, 1.0], [0.0, 1.0, 0.0]), 10.0)
            .unwrap();
        assert_abs_diff_eq!(t, 2.5, epsilon = 1e-6);
        assert_abs_diff_eq!(n.y, -1.0, epsilon = 1e-6);
        assert!(s
            .intersect(&ray([0.0, -3.0, 2.0], [0.0, 1.0, 0.0]), 10.0)
            .is_none());
    }

    #[test]
    fn yawed_box_hits_its_rotated_face() {
        // A 45°-yawed unit box seen along −x: the first hit is its corner edge at x = √2/2.
        let b = Primitive::Box {
            center: [0.0, 0.0, 0.0],
            size: [1.0, 1.0, 1.0],
            yaw_deg: 45.0,
        }
        .prepare(Vec3::ZERO);
        let (t, _) = b
            .intersect(&ray([3.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), 10.0)
            .unwrap();
        assert_abs_diff_eq!(t, 3.0 - 0.5f32.sqrt(), epsilon = 1e-5);
        let (t, n) = b
            .intersect(&ray([3.0, 0.1, 0.0], [-1.0, 0.0, 0.0]), 10.0)
            .unwrap();
        assert!(t > 3.0 - 0.5f32.sqrt());
        assert_abs_diff_eq!(n.x, 0.5f32.sqrt(), epsilon = 1e-5);
        assert_abs_diff_eq!(n.y, 0.5f32.sqrt(), epsilon = 1e-5);
    }

    #[test]
    fn cylinder_side_and_cap() {
        let c = Primitive::Cylinder {
            base: [0.0, 0.0, 0.0],
            radius: 0.1,
            height: 0.5,
        }
        .prepare(Vec3::new(1.0, 0.0, 0.0));
        let (t, n) = c
            .intersect(&ray([0.0, 0.0, 0.25], [1.0, 0.0, 0.0]), 10.0)
            .unwrap();
        assert_abs_diff_eq!(t, 0.9, epsilon = 1e-6);
        assert_abs_diff_eq!(n.x, -1.0, epsilon = 1e-6);
        let (t, n) = c
            .intersect(&ray([1.0, 0.0, 2.0], [0.0, 0.0, -1.0]), 10.0)
            .unwrap();
        assert_abs_diff_eq!(t, 1.5, epsilon = 1e-6);
        assert_eq!(n, Vec3::Z);
    }

    #[test]
    fn plane_is_finite() {
        let p = Primitive::Plane {
            center: [0.0, 0.0, 0.0],
            size: [2.0, 2.0],
        }
        .prepare(Vec3::ZERO);
        assert!(p
            .intersect(&ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]), 10.0)
            .is_some());
        assert!(p
            .intersect(&ray([1.5, 0.5, 1.0], [0.0, 0.0, -1.0]), 10.0)
            .is_none());
    }
}
