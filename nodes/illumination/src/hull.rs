//! The spherical Delaunay triangulation Ψ of the sampling directions (eq 9): for points on the unit
//! sphere it is exactly their convex hull, computed here by the incremental algorithm (add one
//! point at a time, delete the faces it sees, close the horizon with new faces). O(N²) for N
//! points, which is microseconds for the tens to hundreds of directions the transfer uses, and it
//! runs once per configuration.
use glam::{DVec3, Vec3};
use std::collections::HashSet;

/// Why no hull could be built.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum HullError {
    #[error("a convex hull needs at least 4 points, got {0}")]
    TooFewPoints(usize),
    #[error("the points are coplanar (or coincide): no 3-D hull")]
    Degenerate,
}

/// Hull triangles as point indices, counter-clockwise seen from outside (outward normals).
pub fn convex_hull(points: &[Vec3]) -> Result<Vec<[usize; 3]>, HullError> {
    if points.len() < 4 {
        return Err(HullError::TooFewPoints(points.len()));
    }
    let p: Vec<DVec3> = points.iter().map(|v| v.as_dvec3()).collect();
    let scale = p.iter().map(|v| v.length()).fold(0.0, f64::max).max(1e-300);
    let eps = 1e-12 * scale;
    let seed = initial_tetrahedron(&p, eps).ok_or(HullError::Degenerate)?;
    let centre = seed.iter().map(|&i| p[i]).sum::<DVec3>() / 4.0;
    let [a, b, c, d] = seed;
    let mut faces: Vec<[usize; 3]> = [[a, b, c], [a, b, d], [a, c, d], [b, c, d]]
        .into_iter()
        .map(|f| {
            if signed_distance(&p, f, centre) > 0.0 {
                [f[0], f[2], f[1]]
            } else {
                f
            }
        })
        .collect();
    for i in (0..p.len()).filter(|i| !seed.contains(i)) {
        let (visible, kept): (Vec<_>, Vec<_>) = faces
            .into_iter()
            .partition(|&f| signed_distance(&p, f, p[i]) > eps);
        faces = kept;
        let edges: HashSet<(usize, usize)> = visible.iter().flat_map(|&f| directed(f)).collect();
        faces.extend(
            edges
                .iter()
                .filter(|&&(u, v)| !edges.contains(&(v, u)))
                .map(|&(u, v)| [u, v, i]),
        );
    }
    Ok(faces)
}

/// The undirected edges of a triangulation, each once as (low index, high index).
pub fn edges(triangles: &[[usize; 3]]) -> Vec<(usize, usize)> {
    let set: HashSet<(usize, usize)> = triangles
        .iter()
        .flat_map(|&f| directed(f))
        .map(|(u, v)| (u.min(v), u.max(v)))
        .collect();
    let mut out: Vec<_> = set.into_iter().collect();
    out.sort_unstable();
    out
}

fn directed([a, b, c]: [usize; 3]) -> [(usize, usize); 3] {
    [(a, b), (b, c), (c, a)]
}

/// Distance of `q` from the plane of face `f` along its (unnormalised) outward normal.
fn signed_distance(p: &[DVec3], [a, b, c]: [usize; 3], q: DVec3) -> f64 {
    (p[b] - p[a]).cross(p[c] - p[a]).dot(q - p[a])
}

/// Four points spanning a tetrahedron of non-zero volume: the first point, the farthest from it,
/// the farthest from their line, the farthest from their plane.
fn initial_tetrahedron(p: &[DVec3], eps: f64) -> Option<[usize; 4]> {
    let argmax = |f: &dyn Fn(DVec3) -> f64| {
        (0..p.len())
            .map(|i| (i, f(p[i])))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .filter(|&(_, v)| v > eps)
            .map(|(i, _)| i)
    };
    let a = 0;
    let b = argmax(&|q| q.distance(p[a]))?;
    let ab = p[b] - p[a];
    let c = argmax(&|q| ab.cross(q - p[a]).length())?;
    let normal = ab.cross(p[c] - p[a]);
    let d = argmax(&|q| normal.dot(q - p[a]).abs())?;
    Some([a, b, c, d])
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::sh::fibonacci_sphere;

    #[test]
    fn octahedron_has_eight_faces_and_twelve_edges() {
        let pts = [
            Vec3::X,
            Vec3::NEG_X,
            Vec3::Y,
            Vec3::NEG_Y,
            Vec3::Z,
            Vec3::NEG_Z,
        ];
        let hull = convex_hull(&pts).unwrap();
        assert_eq!(hull.len(), 8);
        assert_eq!(edges(&hull).len(), 12);
        // Outward orientation: every face's normal points away from the origin.
        let p: Vec<DVec3> = pts.iter().map(|v| v.as_dvec3()).collect();
        assert!(hull
            .iter()
            .all(|&f| signed_distance(&p, f, DVec3::ZERO) < 0.0));
    }

    #[test]
    fn sphere_points_all_lie_on_the_hull_euler() {
        let pts = fibonacci_sphere(200);
        let hull = convex_hull(&pts).unwrap();
        assert_eq!(hull.len(), 2 * 200 - 4);
        assert_eq!(edges(&hull).len(), 3 * 200 - 6);
    }

    #[test]
    fn interior_points_are_skipped_and_degenerate_input_rejected() {
        let mut pts = fibonacci_sphere(20);
        pts.push(Vec3::ZERO);
        pts.push(Vec3::splat(0.1));
        let hull = convex_hull(&pts).unwrap();
        assert_eq!(hull.len(), 2 * 20 - 4);
        assert!(hull.iter().flatten().all(|&i| i < 20));
        assert_eq!(
            convex_hull(&[Vec3::X, Vec3::Y, Vec3::Z]),
            Err(HullError::TooFewPoints(3))
        );
        let flat = [Vec3::X, Vec3::Y, Vec3::NEG_X, Vec3::NEG_Y, Vec3::ZERO];
        assert_eq!(convex_hull(&flat), Err(HullError::Degenerate));
    }
}
