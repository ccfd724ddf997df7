//! The views V is raycast in: the camera's (Gv) and the auxiliary orthographic buffers that form a
//! partial cube map around the camera frustum (paper Section 5.1): left and right of the
//! workspace as the camera sees it, its top, and one along the dominant light when known, so the
//! illumination stage can test occluders outside the field of view.
//!
//! Every auxiliary view covers the workspace's bounding sphere: its image plane is tangent to the
//! sphere on the viewer's side, `size × size` pixels span the sphere's diameter, and depths run
//! from 0 to the diameter. Views are placed in the optical convention (x right, y down, z forward).
use crate::config::{AuxConfig, DepthRange};
use crate::raycast::RaycastView;
use crate::volume::TsdfVolume;
use arlight_core::{Intrinsics, Projection, Se3};
use glam::{DMat3, DQuat, DVec3, Vec2};

impl RaycastView {
    /// Gv's view: the camera at `t_world_camera`, searched over the sensor's depth range.
    pub fn camera(intrinsics: Intrinsics, t_world_camera: Se3, range: DepthRange) -> Self {
        Self {
            view: "camera".into(),
            projection: Projection::Perspective(intrinsics),
            t_world_view: t_world_camera,
            near: range.min,
            far: range.max,
        }
    }
}

/// An orthographic view looking along `forward` (world, unit) at the workspace, its image x axis
/// along `right` made orthogonal to `forward`. `None` when the two are parallel.
fn orthographic_view(
    name: &str,
    volume: &TsdfVolume,
    size: u32,
    forward: DVec3,
    right: DVec3,
) -> Option<RaycastView> {
    let z = forward.try_normalize()?;
    let x = (right - z * right.dot(z)).try_normalize()?;
    let y = z.cross(x);
    let centre = volume.centre().as_dvec3();
    let (lo, hi) = volume.bounds();
    let radius = 0.5 * (hi - lo).length();
    let eye = centre - z * radius as f64;
    let ppm = size as f32 / (2.0 * radius);
    let c = (size as f32 - 1.0) / 2.0;
    Some(RaycastView {
        view: name.into(),
        projection: Projection::Orthographic {
            width: size,
            height: size,
            pixels_per_metre: Vec2::splat(ppm),
            cx: c,
            cy: c,
        },
        t_world_view: Se3::new(DQuat::from_mat3(&DMat3::from_cols(x, y, z)), eye),
        near: 0.0,
        far: 2.0 * radius,
    })
}

/// The auxiliary views for a camera at `t_world_camera` (world z up): "left" looks from the
/// camera's left towards its right, "right" the opposite, "top" straight down with the camera's
/// right as image x, and "light" from `light_direction` (world, from the scene towards the light)
/// when given. A camera looking straight down takes the world x axis as its horizontal right.
pub fn aux_views(
    volume: &TsdfVolume,
    config: &AuxConfig,
    t_world_camera: &Se3,
    light_direction: Option<DVec3>,
) -> Vec<RaycastView> {
    let right = t_world_camera.transform_vector(DVec3::X);
    let right = DVec3::new(right.x, right.y, 0.0)
        .try_normalize()
        .unwrap_or(DVec3::X);
    let down = -DVec3::Z;
    let size = config.size;
    let mut views: Vec<RaycastView> = [
        ("left", right, down.cross(right)),
        ("right", -right, down.cross(-right)),
        ("top", down, right),
    ]
    .into_iter()
    .filter_map(|(name, forward, x)| orthographic_view(name, volume, size, forward, x))
    .collect();
    if let Some(l) = light_direction {
        // Image x horizontal where possible; a light straight above falls back to the camera's right.
        let forward = -l;
        let x = forward.cross(DVec3::Z);
        let x = if x.length() > 1e-6 { x } else { right };
        views.extend(orthographic_view("light", volume, size, forward, x));
    }
    views
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::VolumeConfig;

    #[test]
    fn aux_views_look_at_the_workspace_from_outside() {
        let volume = TsdfVolume::new(&VolumeConfig {
            resolution: 8,
            ..VolumeConfig::default()
        })
        .unwrap();
        let camera = Se3::look_at(
            DVec3::new(0.0, -2.0, 1.0),
            DVec3::new(0.0, 0.0, 0.5),
            DVec3::Z,
        )
        .unwrap();
        let views = aux_views(
            &volume,
            &AuxConfig::default(),
            &camera,
            Some(DVec3::new(1.0, 0.0, 1.0).normalize()),
        );
        let names: Vec<&str> = views.iter().map(|v| v.view.as_str()).collect();
        assert_eq!(names, ["left", "right", "top", "light"]);
        let centre = volume.centre().as_dvec3();
        for v in &views {
            // The view axis passes through the workspace centre at half the depth range.
            let axis_point =
                v.t_world_view
                    .transform_point(DVec3::new(0.0, 0.0, v.far as f64 / 2.0));
            assert!(axis_point.distance(centre) < 1e-5, "{}", v.view);
        }
        // "left" looks along the camera's right (+x here), "top" down.
        let fwd = |i: usize| views[i].t_world_view.transform_vector(DVec3::Z);
        assert!(fwd(0).dot(DVec3::X) > 0.999);
        assert!(fwd(2).dot(-DVec3::Z) > 0.999);
        assert!(fwd(3).dot(-DVec3::new(1.0, 0.0, 1.0).normalize()) > 0.999);
        // Image "down" of the side views is world down.
        let down = views[0].t_world_view.transform_vector(DVec3::Y);
        assert!(down.dot(-DVec3::Z) > 0.999);
    }
}
