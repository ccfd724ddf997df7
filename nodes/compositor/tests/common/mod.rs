//! Analytic test scenes: Gr ray-cast from planes and boxes, and lights from a known direction.
#![allow(dead_code)]
pub mod out_of_view;

use arlight_compositor::{CompositorConfig, ObjectPose, VirtualObject, VirtualShape};
use arlight_core::sh::{basis, COEFFS};
use arlight_core::{GBuffer, Image, Intrinsics, LightEstimate, Projection, Se3};
use glam::{DMat3, DQuat, DVec2, DVec3, Vec2, Vec3};

/// Real geometry of a test scene.
#[derive(Debug, Clone, Copy)]
pub enum Solid {
    /// Infinite plane through `point` with unit `normal`.
    Plane { point: Vec3, normal: Vec3 },
    /// Axis-aligned box.
    Aabb { min: Vec3, max: Vec3 },
}

impl Solid {
    /// Distance along the unit ray and the outward normal.
    pub fn hit(&self, o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
        match *self {
            Solid::Plane { point, normal } => {
                let den = d.dot(normal);
                let t = (point - o).dot(normal) / den;
                (den.abs() > 1e-9 && t > 1e-4).then_some((t, normal))
            }
            Solid::Aabb { min, max } => {
                let inv = d.recip();
                let (t0, t1) = ((min - o) * inv, (max - o) * inv);
                let (lo, hi) = (t0.min(t1), t0.max(t1));
                let (near, far) = (lo.max_element(), hi.min_element());
                if near > far || near <= 1e-4 {
                    return None;
                }
                let p = o + d * near;
                let c = (min + max) * 0.5;
                let q = (p - c) / ((max - min) * 0.5);
                let a = q.abs();
                let n = if a.x >= a.y && a.x >= a.z {
                    Vec3::X * q.x.signum()
                } else if a.y >= a.z {
                    Vec3::Y * q.y.signum()
                } else {
                    Vec3::Z * q.z.signum()
                };
                Some((near, n))
            }
        }
    }
}

pub fn intrinsics(w: u32, h: u32, f: f32) -> Intrinsics {
    Intrinsics {
        width: w,
        height: h,
        fx: f,
        fy: f,
        cx: (w as f32 - 1.0) / 2.0,
        cy: (h as f32 - 1.0) / 2.0,
    }
}

pub fn look_at(eye: [f64; 3], target: [f64; 3]) -> Se3 {
    Se3::look_at(DVec3::from(eye), DVec3::from(target), DVec3::Z).unwrap()
}

/// Gr of `solids` seen by `k` at `t_world_camera`, every surface the sRGB gray `gray`.
pub fn gbuffer(k: Intrinsics, t_world_camera: Se3, solids: &[Solid], gray: u8) -> GBuffer {
    let cam = t_world_camera.to_affine();
    let o = Vec3::from(cam.translation);
    let mut depth = Image::filled(k.width, k.height, f32::NAN);
    let mut normals = Image::filled(k.width, k.height, Vec3::NAN);
    for v in 0..k.height {
        for u in 0..k.width {
            let d_cam = k.unproject(u as f32, v as f32, 1.0);
            let d = cam.transform_vector3(d_cam).normalize();
            let best = solids
                .iter()
                .filter_map(|s| s.hit(o, d))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((t, n)) = best {
                depth.set(u, v, t / d_cam.length());
                let n_view = cam.inverse().transform_vector3(n);
                normals.set(u, v, if n.dot(d) > 0.0 { -n_view } else { n_view });
            }
        }
    }
    GBuffer {
        view: "camera".into(),
        projection: Projection::Perspective(k),
        t_world_view: t_world_camera,
        depth,
        normals,
        weights: None,
        color: Some(Image::filled(k.width, k.height, [gray; 3])),
        source: None,
    }
}

/// A trusted estimate of a directional light of SH strength `a` toward `toward` plus a constant
/// ambient radiance `ambient` (both in the fitted A·l units).
pub fn directional_light(toward: Vec3, a: f32, ambient: f32) -> LightEstimate {
    let toward = toward.normalize();
    let mut ambient_sh = [0.0; COEFFS];
    ambient_sh[0] = ambient * (4.0 * std::f32::consts::PI).sqrt();
    let mut sh: [f32; COEFFS] = basis(toward).map(|b| a * b);
    sh[0] += ambient_sh[0];
    LightEstimate {
        sh_world: sh,
        ambient_sh_world: ambient_sh,
        dominant_direction_world: toward,
        intensity: a,
        confidence: 1.0,
        ..LightEstimate::default()
    }
}

pub fn sphere(name: &str, centre: [f32; 3], radius: f32, albedo: [f32; 3]) -> VirtualObject {
    VirtualObject {
        name: name.into(),
        shape: VirtualShape::Sphere { radius },
        albedo,
        t_world_object: ObjectPose {
            translation: centre,
            ..ObjectPose::default()
        },
        scale: 1.0,
    }
}

pub fn config(objects: Vec<VirtualObject>) -> CompositorConfig {
    CompositorConfig {
        objects,
        ..CompositorConfig::default()
    }
}

/// The world point of Gr pixel (u, v).
pub fn world(gr: &GBuffer, u: u32, v: u32) -> Option<Vec3> {
    gr.world_point(u, v)
}

/// An auxiliary buffer like fusion's `top` (paper Section 5.1; `arlight_fusion::views`): an
/// orthographic view looking straight down (world −z) from height `eye_z` over the point
/// `centre` (world x, y), `size`×`size` pixels spanning `extent` metres, image x along world +x
/// (so image y along world −y), depth measured from its image plane along −z. Real geometry
/// `solids` is ray-cast along the view axis; normals in the view frame face the view; no color.
pub fn top_view(centre: [f64; 2], eye_z: f64, extent: f32, size: u32, solids: &[Solid]) -> GBuffer {
    let rotation = DQuat::from_mat3(&DMat3::from_cols(DVec3::X, DVec3::NEG_Y, DVec3::NEG_Z));
    let eye = DVec2::from(centre).extend(eye_z);
    let c = (size as f32 - 1.0) / 2.0;
    let projection = Projection::Orthographic {
        width: size,
        height: size,
        pixels_per_metre: Vec2::splat(size as f32 / extent),
        cx: c,
        cy: c,
    };
    ortho_gbuffer("top", projection, Se3::new(rotation, eye), solids)
}

/// An orthographic buffer of `solids` at `t_world_view`, ray-cast along its view axis.
pub fn ortho_gbuffer(
    name: &str,
    projection: Projection,
    t_world_view: Se3,
    solids: &[Solid],
) -> GBuffer {
    let (w, h) = projection.size();
    let view = t_world_view.to_affine();
    let d = view.transform_vector3(Vec3::Z).normalize();
    let mut depth = Image::filled(w, h, f32::NAN);
    let mut normals = Image::filled(w, h, Vec3::NAN);
    for v in 0..h {
        for u in 0..w {
            let o = view.transform_point3(projection.unproject(u as f32, v as f32, 0.0));
            let best = solids
                .iter()
                .filter_map(|s| s.hit(o, d))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((t, n)) = best {
                depth.set(u, v, t);
                let n_view = view.inverse().transform_vector3(n);
                normals.set(u, v, if n.dot(d) > 0.0 { -n_view } else { n_view });
            }
        }
    }
    GBuffer {
        view: name.into(),
        projection,
        t_world_view,
        depth,
        normals,
        weights: None,
        color: None,
        source: None,
    }
}
