//! The virtual meshes' triangles for exact shadow rays (module `directional`): per object a
//! bounding sphere and a bounding-volume hierarchy (median split on the longest axis), so a ray
//! tests a few leaves instead of every triangle.
use crate::mesh::PlacedObject;
use glam::Vec3;

/// Triangles per BVH leaf.
const LEAF: usize = 4;

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle; inner: index of the second child (the first follows the node).
    index: u32,
    /// Triangles of a leaf, 0 for an inner node.
    count: u32,
}

/// One object's triangles for shadow rays: a bounding sphere and a BVH.
#[derive(Debug, Clone)]
pub struct ObjectBvh {
    pub centre: Vec3,
    pub radius: f32,
    nodes: Vec<Node>,
    /// Vertex a and edges b − a, c − a.
    tris: Vec<[Vec3; 3]>,
}

impl ObjectBvh {
    pub fn new(object: &PlacedObject) -> Option<Self> {
        let m = &object.mesh;
        let mut tris: Vec<[Vec3; 3]> = m
            .triangles
            .iter()
            .map(|t| t.map(|i| m.positions[i as usize]))
            .filter(|t| t.iter().all(|p| p.is_finite()))
            .collect();
        if tris.is_empty() {
            return None;
        }
        let (lo, hi) = bounds(&tris);
        let centre = (lo + hi) * 0.5;
        let radius = tris
            .iter()
            .flatten()
            .map(|p| p.distance(centre))
            .fold(0.0, f32::max);
        let mut nodes = Vec::new();
        build(&mut tris, 0, &mut nodes);
        let tris = tris
            .into_iter()
            .map(|[a, b, c]| [a, b - a, c - a])
            .collect();
        Some(Self {
            centre,
            radius,
            nodes,
            tris,
        })
    }

    /// Whether the ray o + t·d, 0 < t < `t_max`, meets a triangle (any hit); `d` need not be
    /// a unit vector (t is in units of |d|).
    pub fn hit(&self, o: Vec3, d: Vec3, inv: Vec3, t_max: f32) -> bool {
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let i = stack[top];
            let node = self.nodes[i as usize];
            if !slab(node.min, node.max, o, inv) {
                continue;
            }
            if node.count > 0 {
                let first = node.index as usize;
                if self.tris[first..first + node.count as usize]
                    .iter()
                    .any(|t| triangle(t, o, d, t_max))
                {
                    return true;
                }
            } else {
                // The first child directly follows its parent ([`build`]).
                stack[top] = node.index;
                stack[top + 1] = i + 1;
                top += 2;
            }
        }
        false
    }
}

fn bounds(tris: &[[Vec3; 3]]) -> (Vec3, Vec3) {
    tris.iter()
        .flatten()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        })
}

/// Builds the subtree of `tris` (a slice starting at triangle `first`) into `nodes`, median
/// split on the longest axis of the centroids; returns the subtree's root index.
fn build(tris: &mut [[Vec3; 3]], first: u32, nodes: &mut Vec<Node>) -> u32 {
    let (min, max) = bounds(tris);
    let me = nodes.len() as u32;
    nodes.push(Node {
        min,
        max,
        index: first,
        count: tris.len() as u32,
    });
    if tris.len() <= LEAF {
        return me;
    }
    let centroid = |t: &[Vec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
    let (clo, chi) = tris
        .iter()
        .map(centroid)
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), c| {
            (lo.min(c), hi.max(c))
        });
    let extent = chi - clo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = tris.len() / 2;
    tris.select_nth_unstable_by(mid, |a, b| centroid(a)[axis].total_cmp(&centroid(b)[axis]));
    let (left, right) = tris.split_at_mut(mid);
    build(left, first, nodes);
    let second = build(right, first + mid as u32, nodes);
    nodes[me as usize].index = second;
    nodes[me as usize].count = 0;
    me
}

#[inline]
fn slab(min: Vec3, max: Vec3, o: Vec3, inv: Vec3) -> bool {
    let t0 = (min - o) * inv;
    let t1 = (max - o) * inv;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element();
    near <= far
}

/// Möller–Trumbore, any t > 0, both sides.
#[inline]
fn triangle(t: &[Vec3; 3], o: Vec3, d: Vec3, t_max: f32) -> bool {
    let [a, e1, e2] = *t;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = e2.dot(q) * inv;
    t > 1e-5 && t < t_max
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bvh_agrees_with_brute_force() {
        let object = crate::mesh::place(&crate::config::VirtualObject {
            name: "b".into(),
            shape: crate::config::VirtualShape::Sphere { radius: 0.3 },
            albedo: [0.5; 3],
            t_world_object: Default::default(),
            scale: 1.0,
        })
        .unwrap();
        let bvh = ObjectBvh::new(&object).unwrap();
        let mut mismatches = 0;
        for i in 0..400 {
            let a = i as f32 * 0.731;
            let o = Vec3::new(a.cos(), a.sin(), (a * 0.37).sin()) * 0.8;
            let target = Vec3::new((a * 1.3).sin(), (a * 0.7).cos(), (a * 2.1).sin()) * 0.35;
            let d = (target - o).normalize();
            // Unbounded, and bounded short of the sphere's far side (0.8 m away at most).
            for t_max in [f32::INFINITY, 0.5 + 0.1 * (i % 5) as f32] {
                let brute = bvh.tris.iter().any(|t| triangle(t, o, d, t_max));
                if brute != bvh.hit(o, d, d.recip(), t_max) {
                    mismatches += 1;
                }
            }
        }
        assert_eq!(mismatches, 0);
        // From outside toward the centre 0.8 m away the first hit is at 0.5 m: not within 0.45.
        let o = Vec3::new(0.8, 0.0, 0.0);
        assert!(bvh.hit(o, Vec3::NEG_X, Vec3::NEG_X.recip(), 0.55));
        assert!(!bvh.hit(o, Vec3::NEG_X, Vec3::NEG_X.recip(), 0.45));
    }
}
