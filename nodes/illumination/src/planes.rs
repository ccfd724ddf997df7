//! Gr's dominant planes and the normals of the pixels on them. Floors, table tops and walls are
//! most of what an AR camera sees, and the fit is sensitive to their normals: every pixel of one
//! plane has the same true normal, so the per-pixel noise of the volume's Nv (median 5° on the
//! floor of the `sphere` scene) is all the fit sees of a tilt there, and it reads the plane's
//! uniform brightness as a flat irradiance around the plane's normal (errors in the regressors of
//! a least-squares fit; Gr's noisy floor put the sphere's lamp 20° too low). A plane fitted to
//! thousands of points has no such noise, so pixels on a plane take the plane's normal — what
//! ARKit's and ARCore's plane detection give their users, here for the light fit.
//!
//! Detection: RANSAC over a grid of at most [`MAX_POINTS`] of Gr's points, each hypothesis a
//! point with its own normal (one sample, not three: a large plane's inliers are found from any
//! of its points even when that point's normal is a few degrees off), scored by the points within
//! the distance and angle bounds, then refined by a least-squares plane (the smallest principal
//! axis) over its inliers, twice. The largest plane is taken and its inliers removed, up to
//! [`MAX_PLANES`] planes each holding at least `min_share` of the points.
//!
//! Bounds 1 cm (at 1 m, × z² beyond: the sensor's axial noise) and 40°: a noisy normal is seldom
//! 40° off, while a curved surface meets a plane at that angle only within the distance bound of
//! it. A tighter angle leaves the early frames' noisier floor normals unsnapped, and the temporal
//! history keeps their rows (docs/results.md, `arlight eval --suite default`).
use crate::random::SplitMix64;
use arlight_core::{Image, Intrinsics};
use glam::Vec3;
use nalgebra::{Matrix3, SymmetricEigen};

/// Most points the detection looks at (a regular grid over the image).
pub const MAX_POINTS: usize = 8000;
/// Most planes taken from one frame.
pub const MAX_PLANES: usize = 6;
/// Hypotheses tried per plane.
const HYPOTHESES: usize = 64;

/// The plane n·X = d in Gr's camera frame, n unit and facing the camera (d < 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub normal: Vec3,
    pub offset: f32,
}

/// The bounds of a pixel on a plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneBounds {
    /// Metres at 1 m depth; the bound at depth z is `distance`·max(1, z²) (a depth sensor's
    /// axial noise grows with z², Khoshelham & Elberink 2012).
    pub distance: f32,
    /// Largest angle between a pixel's normal and the plane's.
    pub max_angle_deg: f32,
    /// Smallest share of the points a plane must hold.
    pub min_share: f32,
}

impl PlaneBounds {
    fn holds(&self, plane: &Plane, x: Vec3, n: Vec3) -> bool {
        let tolerance = self.distance * (x.z * x.z).max(1.0);
        (plane.normal.dot(x) - plane.offset).abs() < tolerance
            && plane.normal.dot(n) > self.max_angle_deg.to_radians().cos()
    }
}

/// The dominant planes of the surface points `x` with normals `n` (camera frame), largest
/// first; `seed` fixes the hypotheses.
pub fn detect_planes(points: Vec<(Vec3, Vec3)>, bounds: &PlaneBounds, seed: u64) -> Vec<Plane> {
    let mut rng = SplitMix64::new(seed);
    let min_count = (bounds.min_share * points.len() as f32).ceil().max(3.0) as usize;
    let mut remaining = points;
    let mut planes = Vec::new();
    while planes.len() < MAX_PLANES && remaining.len() >= min_count {
        let on = |plane: &Plane, points: &[(Vec3, Vec3)]| {
            points
                .iter()
                .copied()
                .filter(|&(x, n)| bounds.holds(plane, x, n))
                .collect::<Vec<_>>()
        };
        let count = |plane: &Plane| {
            remaining
                .iter()
                .filter(|&&(x, n)| bounds.holds(plane, x, n))
                .count()
        };
        let seeds = (0..HYPOTHESES).map(|_| {
            let (x, n) = remaining[(rng.next_u64() % remaining.len() as u64) as usize];
            Plane {
                normal: n,
                offset: n.dot(x),
            }
        });
        let Some(mut plane) = seeds.max_by_key(count) else {
            break;
        };
        for _ in 0..2 {
            match least_squares_plane(&on(&plane, &remaining), plane.normal) {
                Some(refined) => plane = refined,
                None => break,
            }
        }
        if count(&plane) < min_count {
            break;
        }
        remaining.retain(|&(x, n)| !bounds.holds(&plane, x, n));
        planes.push(plane);
    }
    planes
}

/// The plane through `points` in the least-squares sense (normal = the covariance's smallest
/// eigenvector), its normal on the side of `toward`; None for fewer than 3 points.
fn least_squares_plane(points: &[(Vec3, Vec3)], toward: Vec3) -> Option<Plane> {
    if points.len() < 3 {
        return None;
    }
    let count = points.len() as f64;
    let mean = points
        .iter()
        .map(|(x, _)| x.as_dvec3())
        .sum::<glam::DVec3>()
        / count;
    let mut cov = Matrix3::<f64>::zeros();
    for (x, _) in points {
        let d = x.as_dvec3() - mean;
        let d = nalgebra::Vector3::new(d.x, d.y, d.z);
        cov += d * d.transpose();
    }
    let eig = SymmetricEigen::new(cov);
    let smallest = eig.eigenvalues.imin();
    let axis = eig.eigenvectors.column(smallest);
    let mut normal = Vec3::new(axis[0] as f32, axis[1] as f32, axis[2] as f32).try_normalize()?;
    if normal.dot(toward) < 0.0 {
        normal = -normal;
    }
    Some(Plane {
        normal,
        offset: normal.dot(mean.as_vec3()),
    })
}

/// `normals` with every pixel on one of the dominant planes of `depth` and `normals` given that
/// plane's normal (the first plane that holds it); others unchanged. Updated in place: the
/// image is the stage's own refit (no second per-frame copy).
pub fn snap_to_planes(
    depth: &Image<f32>,
    mut normals: Image<Vec3>,
    k: &Intrinsics,
    bounds: &PlaneBounds,
    seed: u64,
) -> Image<Vec3> {
    let (w, h) = (depth.width(), depth.height());
    let point = |u: u32, v: u32, n: Vec3| {
        let z = *depth.get(u, v);
        (z.is_finite() && z > 0.0 && n.is_finite()).then(|| (k.unproject(u as f32, v as f32, z), n))
    };
    let stride = ((w as f32 * h as f32 / MAX_POINTS as f32).sqrt().ceil() as u32).max(1);
    let grid: Vec<(Vec3, Vec3)> = (0..h)
        .step_by(stride as usize)
        .flat_map(|v| (0..w).step_by(stride as usize).map(move |u| (u, v)))
        .filter_map(|(u, v)| point(u, v, *normals.get(u, v)))
        .collect();
    let planes = detect_planes(grid, bounds, seed);
    if !planes.is_empty() {
        normals.par_update(|u, v, n| {
            if let Some((x, pixel_n)) = point(u, v, *n) {
                if let Some(p) = planes.iter().find(|p| bounds.holds(p, x, pixel_n)) {
                    *n = p.normal;
                }
            }
        });
    }
    normals
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;

    const BOUNDS: PlaneBounds = PlaneBounds {
        distance: 0.01,
        max_angle_deg: 15.0,
        min_share: 0.05,
    };

    /// A unit vector within `deg` degrees of `n` (deterministic from `rng`).
    fn jitter(n: Vec3, deg: f32, rng: &mut SplitMix64) -> Vec3 {
        let (a, b) = n.any_orthonormal_pair();
        let t = (rng.next_f32() * deg).to_radians().tan();
        let phi = rng.next_f32() * std::f32::consts::TAU;
        (n + t * (phi.cos() * a + phi.sin() * b)).normalize()
    }

    #[test]
    fn a_floor_under_a_ball_is_found_and_its_noisy_normals_snapped() {
        // Camera 1.5 m above a floor, looking down at 45°; a ball on it. Normals with up to 10°
        // of noise; the floor's snap to within 0.5° of up, the ball's keep their own.
        let k = Intrinsics::kinect_vga().downsampled(2);
        let up = Vec3::new(0.0, -1.0, -1.0).normalize(); // floor normal in the camera frame
        let floor = Plane {
            normal: up,
            offset: -1.5, // 1.5 m from the camera
        };
        let ball = (Vec3::new(0.0, 0.0, 2.0), 0.3);
        let mut rng = SplitMix64::new(3);
        let mut depth = Image::filled(k.width, k.height, f32::NAN);
        let mut normals = Image::filled(k.width, k.height, Vec3::NAN);
        let mut truth = Image::filled(k.width, k.height, Vec3::NAN);
        for v in 0..k.height {
            for u in 0..k.width {
                let ray = k.unproject(u as f32, v as f32, 1.0);
                let (c, r) = ball;
                let b = ray.dot(c) / ray.length_squared();
                let disc = b * b - (c.length_squared() - r * r) / ray.length_squared();
                let (z, n) = if disc > 0.0 {
                    let x = ray * (b - disc.sqrt());
                    (x.z, (x - c).normalize())
                } else {
                    let t = floor.offset / floor.normal.dot(ray);
                    if t <= 0.0 {
                        continue;
                    }
                    (t, floor.normal)
                };
                depth.set(u, v, z + 0.002 * (rng.next_f32() - 0.5));
                truth.set(u, v, n);
                normals.set(u, v, jitter(n, 10.0, &mut rng));
            }
        }
        let snapped = snap_to_planes(&depth, normals.clone(), &k, &BOUNDS, 1);
        let (mut floor_px, mut ball_kept) = (0, 0);
        for v in 0..k.height {
            for u in 0..k.width {
                let t = *truth.get(u, v);
                if !t.is_finite() {
                    continue;
                }
                let s = *snapped.get(u, v);
                if t == up {
                    floor_px += 1;
                    assert!(s.angle_between(up).to_degrees() < 0.5, "{u},{v}: {s}");
                } else if s == *normals.get(u, v) {
                    ball_kept += 1;
                }
            }
        }
        let ball_px = (0..k.height)
            .flat_map(|v| (0..k.width).map(move |u| (u, v)))
            .filter(|&(u, v)| truth.get(u, v).is_finite() && *truth.get(u, v) != up)
            .count();
        assert!(floor_px > 1000 && ball_px > 200);
        assert!(
            ball_kept as f32 > 0.95 * ball_px as f32,
            "{ball_kept} of {ball_px} ball pixels kept"
        );
    }

    #[test]
    fn two_walls_are_two_planes_and_scattered_points_none() {
        let mut rng = SplitMix64::new(9);
        let a = Vec3::new(0.6, 0.0, -0.8);
        let b = Vec3::new(-0.6, 0.0, -0.8);
        let mut points = Vec::new();
        for i in 0..2000 {
            let (n, d) = if i % 2 == 0 { (a, -1.0) } else { (b, -1.2) };
            let (e1, e2) = n.any_orthonormal_pair();
            let x = n * d + e1 * (rng.next_f32() - 0.5) + e2 * (rng.next_f32() - 0.5);
            points.push((x, jitter(n, 5.0, &mut rng)));
        }
        let planes = detect_planes(points, &BOUNDS, 2);
        assert_eq!(planes.len(), 2, "{planes:?}");
        for (n, d) in [(a, -1.0), (b, -1.2)] {
            assert!(planes
                .iter()
                .any(|p| p.normal.angle_between(n).to_degrees() < 0.3
                    && (p.offset - d).abs() < 0.002));
        }
        let scattered: Vec<_> = (0..500)
            .map(|_| {
                let x = Vec3::new(rng.next_f32(), rng.next_f32(), 1.0 + rng.next_f32());
                let n = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, -1.0).normalize();
                (x, n)
            })
            .collect();
        assert!(detect_planes(scattered, &BOUNDS, 2).is_empty());
    }
}
