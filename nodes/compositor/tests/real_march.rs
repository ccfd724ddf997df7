//! The real-shadow march of `shadows: directional` on a virtual object: a step toward the light
//! is in a real shadow only where it is inside real geometry, hidden in every buffer with a
//! surface there. A real box beside the object hides the march in a side view but not in the
//! camera's, so the object stays lit; a real box between the object and the light shadows it.
mod common;
use arlight_compositor::{Compositor, CompositorConfig, CompositorInput, Shadows};
use arlight_core::image::luma;
use arlight_core::{GBuffer, Projection, Se3};
use common::*;
use glam::{DMat3, DQuat, DVec3, Vec2, Vec3};

/// An orthographic view from +x looking along −x over the origin, 1 m wide.
fn side_view(solids: &[Solid]) -> GBuffer {
    let rotation = DQuat::from_mat3(&DMat3::from_cols(DVec3::Y, DVec3::NEG_Z, DVec3::NEG_X));
    let size = 96;
    let c = (size as f32 - 1.0) / 2.0;
    let projection = Projection::Orthographic {
        width: size,
        height: size,
        pixels_per_metre: Vec2::splat(size as f32),
        cx: c,
        cy: c,
    };
    ortho_gbuffer(
        "right",
        projection,
        Se3::new(rotation, DVec3::new(1.0, 0.0, 0.2)),
        solids,
    )
}

/// Mean luma of the virtual sphere's pixels, seen from −x and lit from up and −y.
fn sphere_luma(solids: &[Solid], real_shadows: bool) -> f32 {
    let floor = Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    };
    let scene: Vec<Solid> = std::iter::once(floor)
        .chain(solids.iter().copied())
        .collect();
    let gr = gbuffer(
        intrinsics(96, 72, 90.0),
        look_at([-1.0, -0.3, 0.6], [0.0, 0.0, 0.05]),
        &scene,
        128,
    );
    let aux = vec![
        top_view([0.0, 0.0], 1.0, 1.0, 96, &scene),
        side_view(&scene),
    ];
    let config = CompositorConfig {
        shadows: Shadows::Directional,
        real_shadows,
        indirect: false,
        ..config(vec![sphere("ball", [0.0, 0.0, 0.06], 0.06, [0.8; 3])])
    };
    let light = directional_light(Vec3::new(0.0, -1.0, 1.0), 1.0, 0.1);
    let c = Compositor::new(config)
        .unwrap()
        .composite(&CompositorInput {
            gr,
            aux: aux.into(),
            light,
        })
        .unwrap();
    let (sum, n) = c
        .virtual_mask
        .as_slice()
        .iter()
        .zip(c.image.as_slice())
        .filter(|(m, _)| **m == 1)
        .fold((0.0, 0), |(s, n), (_, px)| (s + luma(*px), n + 1));
    assert!(n > 50, "the sphere covers {n} pixels");
    sum / n as f32
}

#[test]
fn a_real_box_beside_the_object_casts_no_shadow_on_it() {
    // Right of the sphere, between it and the side view, clear of the light's path.
    let beside = Solid::Aabb {
        min: Vec3::new(0.2, -0.3, 0.0),
        max: Vec3::new(0.4, 0.3, 0.3),
    };
    let (lit, marched) = (sphere_luma(&[beside], false), sphere_luma(&[beside], true));
    assert!(
        (marched - lit).abs() <= 0.02 * lit,
        "{marched} against {lit}"
    );
}

#[test]
fn a_real_box_toward_the_light_shadows_the_object() {
    // Up the light's ray from the sphere (toward −y and +z).
    let above = Solid::Aabb {
        min: Vec3::new(-0.15, -0.3, 0.15),
        max: Vec3::new(0.15, -0.12, 0.4),
    };
    let (lit, marched) = (sphere_luma(&[above], false), sphere_luma(&[above], true));
    assert!(marched < 0.8 * lit, "{marched} against {lit}");
}
