//! Rasterising the virtual objects into a G-buffer's view with a standard depth test (Section
//! 5.4: "geometry data for occlusion processing of real+virtual is obtained by rasterizing virtual
//! objects with a standard depth test into the filtered geometry buffers"): G′ = Gr where the real
//! surface is nearer (real geometry hides virtual), the virtual surface elsewhere. The same code
//! serves Gr's pinhole view and the orthographic auxiliary buffers, so a virtual object also
//! blocks light to real pixels from outside the camera's view.
//!
//! CPU, rayon over rows. Pixel (u, v) with integer coordinates is a pixel centre (module
//! `arlight_core::camera`). Depth and normals are interpolated perspective-correctly; triangles
//! are clipped against a near plane 1 cm in front of a pinhole camera.
use crate::mesh::PlacedObject;
use arlight_core::{GBuffer, Image, Projection, Se3};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// Label of a pixel that shows no virtual object.
pub const REAL: u16 = u16::MAX;
/// Near plane of pinhole views, metres.
const NEAR: f32 = 0.01;

/// The virtual objects alone, seen from one view.
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualLayer {
    /// Depth along the view axis, NaN where no virtual object.
    pub depth: Image<f32>,
    /// Unit normals in the view frame, facing the view.
    pub normals: Image<Vec3>,
    /// Index of the object seen, [`REAL`] where none.
    pub object: Image<u16>,
}

/// One clipped triangle in view space.
#[derive(Debug, Clone, Copy)]
struct ViewTri {
    p: [Vec3; 3],
    n: [Vec3; 3],
    object: u16,
}

/// A triangle projected into the image.
#[derive(Debug, Clone, Copy)]
struct ScreenTri {
    uv: [Vec2; 3],
    /// View-space depths (perspective-correct interpolation weights 1/z).
    z: [f32; 3],
    n: [Vec3; 3],
    object: u16,
    min: Vec2,
    max: Vec2,
}

/// Rasterises `objects` into the view of `projection` at `t_world_view`.
pub fn rasterize(
    objects: &[PlacedObject],
    projection: &Projection,
    t_world_view: &Se3,
) -> VirtualLayer {
    let (w, h) = projection.size();
    let view_from_world = t_world_view.to_affine().inverse();
    let perspective = matches!(projection, Projection::Perspective(_));
    let mut tris = Vec::new();
    for (index, o) in objects.iter().enumerate() {
        let p: Vec<Vec3> = o
            .mesh
            .positions
            .iter()
            .map(|&x| view_from_world.transform_point3(x))
            .collect();
        let n: Vec<Vec3> = o
            .mesh
            .normals
            .iter()
            .map(|&x| view_from_world.transform_vector3(x))
            .collect();
        for t in &o.mesh.triangles {
            let [a, b, c] = t.map(|i| i as usize);
            let tri = ViewTri {
                p: [p[a], p[b], p[c]],
                n: [n[a], n[b], n[c]],
                object: index.min(REAL as usize - 1) as u16,
            };
            if perspective {
                clip_near(tri, &mut |t| tris.extend(project(t, projection)));
            } else {
                tris.extend(project(tri, projection));
            }
        }
    }
    let mut layer = VirtualLayer {
        depth: Image::filled(w, h, f32::NAN),
        normals: Image::filled(w, h, Vec3::NAN),
        object: Image::filled(w, h, REAL),
    };
    if w == 0 || tris.is_empty() {
        return layer;
    }
    let bins = bin_rows(&tris, h);
    let (depth, normals, object) = (
        layer.depth.as_mut_slice(),
        layer.normals.as_mut_slice(),
        layer.object.as_mut_slice(),
    );
    let band = w as usize * BAND;
    depth
        .par_chunks_mut(band)
        .zip(normals.par_chunks_mut(band))
        .zip(object.par_chunks_mut(band))
        .zip(&bins)
        .enumerate()
        .flat_map_iter(|(b, (((d, n), o), bin))| {
            let rows = d.chunks_mut(w as usize).zip(n.chunks_mut(w as usize));
            let rows = rows.zip(o.chunks_mut(w as usize)).enumerate();
            rows.map(move |(r, row)| (b * BAND + r, row, bin))
        })
        .for_each(|(v, ((drow, nrow), orow), bin)| {
            let y = v as f32;
            let band_tris = bin.iter().map(|&i| &tris[i as usize]);
            for t in band_tris.filter(|t| t.min.y <= y && t.max.y >= y) {
                let u0 = t.min.x.ceil().max(0.0) as u32;
                let u1 = (t.max.x.floor().min(w as f32 - 1.0)).max(-1.0);
                if u1 < 0.0 {
                    continue;
                }
                for u in u0..=u1 as u32 {
                    let Some((z, n)) = shade(t, Vec2::new(u as f32, y), perspective) else {
                        continue;
                    };
                    let i = u as usize;
                    if drow[i].is_nan() || z < drow[i] {
                        drow[i] = z;
                        nrow[i] = n;
                        orow[i] = t.object;
                    }
                }
            }
        });
    layer
}

/// Rows per band of [`bin_rows`].
const BAND: usize = 8;

/// Per band of [`BAND`] image rows (of `height`), the triangles whose rows overlap it, in their
/// order: a row then tests only its band's triangles, and ties between equally deep triangles go
/// to the first one, as over the whole list. A triangle with a NaN bound covers no row.
fn bin_rows(tris: &[ScreenTri], height: u32) -> Vec<Vec<u32>> {
    let mut bins = vec![Vec::new(); (height as usize).div_ceil(BAND)];
    let last = height as f32 - 1.0;
    for (i, t) in tris.iter().enumerate() {
        if t.min.y.is_nan() || t.max.y.is_nan() {
            continue;
        }
        let (lo, hi) = (t.min.y.ceil().max(0.0), t.max.y.floor().min(last));
        if lo <= hi {
            for bin in &mut bins[lo as usize / BAND..=hi as usize / BAND] {
                bin.push(i as u32);
            }
        }
    }
    bins
}

/// Depth and normal of `t` at image point `q`, `None` outside it.
#[inline]
fn shade(t: &ScreenTri, q: Vec2, perspective: bool) -> Option<(f32, Vec3)> {
    let [a, b, c] = t.uv;
    let area = cross2(b - a, c - a);
    if area.abs() < 1e-12 {
        return None;
    }
    let w0 = cross2(b - q, c - q) / area;
    let w1 = cross2(c - q, a - q) / area;
    let w2 = 1.0 - w0 - w1;
    const EPS: f32 = -1e-6;
    if w0 < EPS || w1 < EPS || w2 < EPS {
        return None;
    }
    let bary = if perspective {
        let p = [w0 / t.z[0], w1 / t.z[1], w2 / t.z[2]];
        let s = p[0] + p[1] + p[2];
        [p[0] / s, p[1] / s, p[2] / s]
    } else {
        [w0, w1, w2]
    };
    let z = bary[0] * t.z[0] + bary[1] * t.z[1] + bary[2] * t.z[2];
    let n = (t.n[0] * bary[0] + t.n[1] * bary[1] + t.n[2] * bary[2]).try_normalize()?;
    z.is_finite().then_some((z, n))
}

#[inline]
fn cross2(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// Projects a view-space triangle, turning its normals toward the view when its face looks away
/// (an OBJ with inward normals, or a face seen from inside).
fn project(t: ViewTri, projection: &Projection) -> Option<ScreenTri> {
    let mut uv = [Vec2::ZERO; 3];
    let mut z = [0.0; 3];
    for i in 0..3 {
        let (q, d) = projection.project(t.p[i])?;
        uv[i] = q;
        z[i] = d;
    }
    let face = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]);
    let toward_view = match projection {
        Projection::Perspective(_) => -(t.p[0] + t.p[1] + t.p[2]),
        Projection::Orthographic { .. } => Vec3::NEG_Z,
    };
    let flip = if face.dot(toward_view) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let vertex_facing = t.n.iter().map(|n| n.dot(face)).sum::<f32>();
    // Vertex normals that disagree with the winding (inward normals) follow the face instead.
    let sign = if vertex_facing < 0.0 { -flip } else { flip };
    let n = t.n.map(|n| n * sign);
    Some(ScreenTri {
        uv,
        z,
        n,
        object: t.object,
        min: uv[0].min(uv[1]).min(uv[2]),
        max: uv[0].max(uv[1]).max(uv[2]),
    })
}

/// Clips a view-space triangle against z = NEAR (Sutherland–Hodgman), emitting 0–2 triangles.
fn clip_near(t: ViewTri, emit: &mut impl FnMut(ViewTri)) {
    let inside = t.p.map(|p| p.z >= NEAR);
    if inside.iter().all(|&i| i) {
        return emit(t);
    }
    let mut poly: Vec<(Vec3, Vec3)> = Vec::with_capacity(4);
    for i in 0..3 {
        let j = (i + 1) % 3;
        let (pi, pj) = (t.p[i], t.p[j]);
        if inside[i] {
            poly.push((pi, t.n[i]));
        }
        if inside[i] != inside[j] {
            let s = (NEAR - pi.z) / (pj.z - pi.z);
            poly.push((pi.lerp(pj, s), t.n[i].lerp(t.n[j], s)));
        }
    }
    for k in 1..poly.len().saturating_sub(1) {
        emit(ViewTri {
            p: [poly[0].0, poly[k].0, poly[k + 1].0],
            n: [poly[0].1, poly[k].1, poly[k + 1].1],
            object: t.object,
        });
    }
}

/// G′ of one view: `real` with the virtual surfaces of `layer` wherever they are nearer than the
/// real surface (or where there is none), and the label of every pixel ([`REAL`] or the object).
pub fn merge(real: &GBuffer, layer: &VirtualLayer) -> (GBuffer, Image<u16>) {
    let mut merged = real.clone();
    let mut label = Image::filled(real.depth.width(), real.depth.height(), REAL);
    let wins = real
        .depth
        .as_slice()
        .iter()
        .zip(layer.depth.as_slice())
        .enumerate()
        .filter(|(_, (r, v))| v.is_finite() && (r.is_nan() || **v < **r))
        .map(|(i, _)| i);
    for i in wins {
        merged.depth.as_mut_slice()[i] = layer.depth.as_slice()[i];
        merged.normals.as_mut_slice()[i] = layer.normals.as_slice()[i];
        label.as_mut_slice()[i] = layer.object.as_slice()[i];
    }
    (merged, label)
}

/// The virtual objects of `layer` alone as a G-buffer of `real`'s view (no surface where none
/// is), and the object seen at each pixel: the occluders of the compositor's virtual-only depth
/// tests.
pub fn layer_buffer(real: &GBuffer, layer: VirtualLayer) -> (GBuffer, Image<u16>) {
    let buffer = GBuffer {
        view: real.view.clone(),
        projection: real.projection,
        t_world_view: real.t_world_view,
        depth: layer.depth,
        normals: layer.normals,
        weights: None,
        color: None,
        source: None,
    };
    (buffer, layer.object)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use arlight_core::Intrinsics;

    fn camera(w: u32, h: u32, f: f32) -> Projection {
        Projection::Perspective(Intrinsics {
            width: w,
            height: h,
            fx: f,
            fy: f,
            cx: (w as f32 - 1.0) / 2.0,
            cy: (h as f32 - 1.0) / 2.0,
        })
    }

    fn ball(centre: Vec3, radius: f32) -> PlacedObject {
        let m = Mesh::sphere(radius);
        PlacedObject {
            name: "ball".into(),
            mesh: m.transformed(&glam::Affine3A::from_translation(centre)),
            albedo: Vec3::ONE,
        }
    }

    #[test]
    fn sphere_depth_and_normal_at_the_centre_pixel() {
        let p = camera(65, 65, 60.0);
        let layer = rasterize(&[ball(Vec3::new(0.0, 0.0, 2.0), 0.5)], &p, &Se3::IDENTITY);
        let z = *layer.depth.get(32, 32);
        assert!((z - 1.5).abs() < 2e-3, "{z}");
        assert!(layer.normals.get(32, 32).abs_diff_eq(Vec3::NEG_Z, 0.02));
        assert_eq!(*layer.object.get(32, 32), 0);
        assert_eq!(*layer.object.get(0, 0), REAL);
    }

    #[test]
    fn orthographic_view_sees_the_disk_at_its_true_size() {
        let p = Projection::Orthographic {
            width: 41,
            height: 41,
            pixels_per_metre: Vec2::splat(20.0),
            cx: 20.0,
            cy: 20.0,
        };
        let layer = rasterize(&[ball(Vec3::new(0.0, 0.0, 3.0), 0.5)], &p, &Se3::IDENTITY);
        let area = layer.depth.valid_count() as f32 / 400.0;
        assert!(
            (area / (std::f32::consts::PI * 0.25) - 1.0).abs() < 0.05,
            "{area}"
        );
    }

    #[test]
    fn each_band_lists_the_triangles_over_its_rows_in_order() {
        let tri = |y0: f32, y1: f32| ScreenTri {
            uv: [Vec2::new(0.0, y0), Vec2::new(5.0, y0), Vec2::new(0.0, y1)],
            z: [1.0; 3],
            n: [Vec3::Z; 3],
            object: 0,
            min: Vec2::new(0.0, y0),
            max: Vec2::new(5.0, y1),
        };
        // Rows 5..=20, rows 7.2..7.8 (none: no row centre), rows 30..=45 (clipped to 39),
        // above the image, NaN, and rows 0..=8.
        let tris = [
            tri(5.0, 20.0),
            tri(7.2, 7.8),
            tri(29.5, 45.0),
            tri(-9.0, -1.0),
            tri(f32::NAN, 3.0),
            tri(-0.5, 8.0),
        ];
        let bins = bin_rows(&tris, 40);
        assert_eq!(bins, [vec![0, 5], vec![0, 5], vec![0], vec![2], vec![2]]);
    }

    #[test]
    fn near_plane_clips_a_sphere_around_the_camera() {
        let p = camera(33, 33, 30.0);
        let layer = rasterize(&[ball(Vec3::ZERO, 1.0)], &p, &Se3::IDENTITY);
        // From inside, the far half of the sphere fills the view at depth ≤ 1.
        assert_eq!(layer.depth.valid_count(), 33 * 33);
        assert!(layer
            .depth
            .as_slice()
            .iter()
            .all(|&z| z > 0.5 && z <= 1.0 + 1e-3));
    }
}
