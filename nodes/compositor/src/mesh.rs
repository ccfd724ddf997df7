//! Virtual objects as triangle meshes in the world frame: spheres and boxes are tessellated and
//! OBJ files loaded (tobj), so one rasteriser ([`crate::raster`]) serves every shape.
use crate::config::{VirtualObject, VirtualShape};
use crate::error::CompositorError;
use glam::{Affine3A, Quat, Vec3};
use std::f32::consts::{PI, TAU};
use std::path::Path;

/// Longitude segments of a tessellated sphere (the silhouette is within 0.12 % of the radius).
const SPHERE_SEGMENTS: u32 = 64;
/// Latitude rings of a tessellated sphere.
const SPHERE_RINGS: u32 = 32;

/// Triangles with per-vertex unit normals.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// A UV sphere of `radius` about the origin, vertices on the sphere, normals radial.
    pub fn sphere(radius: f32) -> Self {
        let mut mesh = Mesh::default();
        for r in 0..=SPHERE_RINGS {
            let theta = PI * r as f32 / SPHERE_RINGS as f32;
            for s in 0..=SPHERE_SEGMENTS {
                let phi = TAU * s as f32 / SPHERE_SEGMENTS as f32;
                let n = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                mesh.positions.push(n * radius);
                mesh.normals.push(n);
            }
        }
        let row = SPHERE_SEGMENTS + 1;
        for r in 0..SPHERE_RINGS {
            for s in 0..SPHERE_SEGMENTS {
                let (a, b) = (r * row + s, (r + 1) * row + s);
                if r > 0 {
                    mesh.triangles.push([a, b, a + 1]);
                }
                if r + 1 < SPHERE_RINGS {
                    mesh.triangles.push([a + 1, b, b + 1]);
                }
            }
        }
        mesh
    }

    /// A box with edge lengths `size` centred on the origin: 6 faces of 2 triangles, flat normals.
    pub fn cuboid(size: Vec3) -> Self {
        let h = size * 0.5;
        let mut mesh = Mesh::default();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                let (mut t, mut b) = (Vec3::ZERO, Vec3::ZERO);
                t[(axis + 1) % 3] = 1.0;
                b[(axis + 2) % 3] = 1.0;
                let base = mesh.positions.len() as u32;
                for (i, j) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    mesh.positions.push((n + t * i + b * j) * h);
                    mesh.normals.push(n);
                }
                mesh.triangles
                    .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
            }
        }
        mesh
    }

    /// All models of a Wavefront OBJ file, triangulated; vertex normals from the file, or
    /// area-weighted face normals where it has none.
    pub fn load_obj(path: &Path) -> Result<Self, String> {
        let options = tobj::LoadOptions {
            single_index: true,
            triangulate: true,
            ..Default::default()
        };
        let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| e.to_string())?;
        let mut mesh = Mesh::default();
        for model in models {
            let m = model.mesh;
            let base = mesh.positions.len() as u32;
            let positions: Vec<Vec3> = m
                .positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2]))
                .collect();
            let normals: Vec<Vec3> = m
                .normals
                .chunks_exact(3)
                .map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or_zero())
                .collect();
            let have_normals = normals.len() == positions.len();
            mesh.positions.extend(&positions);
            mesh.normals.extend(if have_normals {
                normals
            } else {
                vec![Vec3::ZERO; positions.len()]
            });
            for tri in m.indices.chunks_exact(3) {
                if tri.iter().any(|&i| i as usize >= positions.len()) {
                    return Err(format!(
                        "a face refers to vertex {tri:?} of {}",
                        positions.len()
                    ));
                }
                mesh.triangles
                    .push([base + tri[0], base + tri[1], base + tri[2]]);
            }
            if !have_normals {
                mesh.face_normals_from(base as usize);
            }
        }
        if mesh.triangles.is_empty() {
            return Err("the file holds no faces".into());
        }
        if mesh.positions.iter().any(|p| !p.is_finite()) {
            return Err("a vertex is not finite".into());
        }
        Ok(mesh)
    }

    /// Area-weighted vertex normals for the vertices from `first` on.
    fn face_normals_from(&mut self, first: usize) {
        for &[a, b, c] in &self.triangles {
            let [a, b, c] = [a, b, c].map(|i| i as usize);
            if a < first {
                continue;
            }
            let n = (self.positions[b] - self.positions[a])
                .cross(self.positions[c] - self.positions[a]);
            for i in [a, b, c] {
                self.normals[i] += n;
            }
        }
        for n in &mut self.normals[first..] {
            *n = n.normalize_or_zero();
        }
    }

    /// The mesh moved by `t` (rigid with uniform scale: normals only rotate).
    pub fn transformed(&self, t: &Affine3A) -> Self {
        Self {
            positions: self
                .positions
                .iter()
                .map(|&p| t.transform_point3(p))
                .collect(),
            normals: self
                .normals
                .iter()
                .map(|&n| t.transform_vector3(n).normalize_or_zero())
                .collect(),
            triangles: self.triangles.clone(),
        }
    }
}

/// A virtual object ready to rasterise: its world-frame mesh and linear albedo.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedObject {
    pub name: String,
    pub mesh: Mesh,
    pub albedo: Vec3,
}

/// T_world_object of `o` with its scale.
pub fn world_from_object(o: &VirtualObject) -> Affine3A {
    let p = &o.t_world_object;
    let rotation = match p.quaternion {
        Some([x, y, z, w]) => Quat::from_xyzw(x, y, z, w).normalize(),
        None => Quat::from_rotation_z(p.yaw_deg.to_radians()),
    };
    Affine3A::from_scale_rotation_translation(Vec3::splat(o.scale), rotation, p.translation.into())
}

/// Tessellates or loads `o` and places it in the world.
pub fn place(o: &VirtualObject) -> Result<PlacedObject, CompositorError> {
    let mesh = match &o.shape {
        VirtualShape::Sphere { radius } => Mesh::sphere(*radius),
        VirtualShape::Box { size } => Mesh::cuboid(Vec3::from(*size)),
        VirtualShape::Mesh { path } => {
            Mesh::load_obj(path).map_err(|reason| CompositorError::Mesh {
                object: o.name.clone(),
                path: path.clone(),
                reason,
            })?
        }
    };
    Ok(PlacedObject {
        name: o.name.clone(),
        mesh: mesh.transformed(&world_from_object(o)),
        albedo: Vec3::from(o.albedo),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ObjectPose, VirtualObject};

    #[test]
    fn sphere_vertices_lie_on_it_and_the_mesh_is_closed() {
        let m = Mesh::sphere(0.5);
        assert!(m.positions.iter().all(|p| (p.length() - 0.5).abs() < 1e-5));
        // Closed: every edge is shared by exactly two triangles (up to the pole/seam duplicates,
        // which share positions): the signed volume is the sphere's within tessellation error.
        let volume: f32 = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        let exact = 4.0 / 3.0 * PI * 0.125;
        assert!(
            (volume.abs() / exact - 1.0).abs() < 0.01,
            "{volume} vs {exact}"
        );
    }

    #[test]
    fn cuboid_faces_point_outward() {
        let m = Mesh::cuboid(Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(m.triangles.len(), 12);
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let centre = (a + b + c) / 3.0;
            assert!(m.normals[t[0] as usize].dot(centre) > 0.0);
        }
    }

    #[test]
    fn missing_or_corrupt_obj_names_the_path_and_the_fix() {
        let o = VirtualObject {
            name: "bunny".into(),
            shape: VirtualShape::Mesh {
                path: "/nonexistent/bunny.obj".into(),
            },
            albedo: [0.5; 3],
            t_world_object: ObjectPose::default(),
            scale: 1.0,
        };
        let err = place(&o).unwrap_err().to_string();
        assert!(
            err.contains("/nonexistent/bunny.obj") && err.contains("shape.path"),
            "{err}"
        );
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.obj");
        std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nf 1 2 7\n").unwrap();
        let o = VirtualObject {
            shape: VirtualShape::Mesh { path: bad.clone() },
            ..o
        };
        let err = place(&o).unwrap_err().to_string();
        assert!(err.contains("bad.obj"), "{err}");
    }

    #[test]
    fn obj_loads_places_and_gets_face_normals() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("quad.obj");
        std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        let o = VirtualObject {
            name: "quad".into(),
            shape: VirtualShape::Mesh { path },
            albedo: [0.5; 3],
            t_world_object: ObjectPose {
                translation: [0.0, 0.0, 2.0],
                yaw_deg: 90.0,
                quaternion: None,
            },
            scale: 2.0,
        };
        let p = place(&o).unwrap();
        assert_eq!(p.mesh.triangles.len(), 2);
        assert!(p
            .mesh
            .normals
            .iter()
            .all(|n| (*n - Vec3::Z).length() < 1e-5));
        // (1, 0, 0) scaled by 2, turned 90° about z, lifted by 2.
        assert!(p.mesh.positions[1].abs_diff_eq(Vec3::new(0.0, 2.0, 2.0), 1e-5));
    }
}
