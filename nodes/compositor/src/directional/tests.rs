use super::*;
use crate::config::VirtualObject;

fn ball(centre: [f32; 3], radius: f32) -> PlacedObject {
    crate::mesh::place(&VirtualObject {
        name: "b".into(),
        shape: crate::config::VirtualShape::Sphere { radius },
        albedo: [0.5; 3],
        t_world_object: crate::config::ObjectPose {
            translation: centre,
            ..Default::default()
        },
        scale: 1.0,
    })
    .unwrap()
}

/// A virtual ball fills the cone above x; the real scene lights only the cone's rays on
/// its +x side (a real penumbra): the ball takes the lit half, not the whole light.
#[test]
fn a_virtual_shadow_takes_only_the_light_the_real_scene_leaves() {
    let casters = Casters::new(&[ball([0.0, 0.0, 0.5], 0.2)]);
    let cone = Cone::new(Vec3::Z, 7.0, 16);
    let (x, n) = (Vec3::ZERO, Vec3::Z);
    let half = |_: usize, d: Vec3| d.x > 0.0;
    let share = casters
        .shared_visibility(x, n, &cone, 0.3, half)
        .expect("the ball is in the cone");
    assert!((share - 0.5).abs() <= 0.125, "{share}");
    // In the real umbra it takes nothing; fully lit, all of it.
    let dark = casters.shared_visibility(x, n, &cone, 0.3, |_, _| false);
    assert_eq!(dark, Some(0.0));
    let lit = casters.shared_visibility(x, n, &cone, 0.3, |_, _| true);
    assert_eq!(lit, Some(1.0));
    // Only the rays the ball blocks are asked about: at its shadow's edge the share is that
    // of the blocked rays, and a ray it misses may be dark without changing it.
    let edge = Vec3::new(0.2, 0.0, 0.0);
    let blocked = casters
        .ray_test(edge, n, &cone)
        .expect("the ball is in the cone");
    let missed = |i: usize| !blocked(cone.direction(i, 0.3));
    let count = (0..cone.rays()).filter(|&i| missed(i)).count();
    assert!((1..cone.rays()).contains(&count), "{count} rays miss");
    let share = casters.shared_visibility(edge, n, &cone, 0.3, |i, _| !missed(i));
    assert_eq!(share, Some(1.0));
    // Away from the ball no ray meets it and the caller keeps its own V_real.
    let aside = casters.shared_visibility(Vec3::new(2.0, 0.0, 0.0), n, &cone, 0.3, half);
    assert_eq!(aside, None);
}

/// The exact test of eq 8's virtual occluders: along the ray and within the distance only.
#[test]
fn blocks_only_along_the_ray_and_within_the_distance() {
    let casters = Casters::new(&[ball([0.0, 0.0, 1.0], 0.1)]);
    let (x, n) = (Vec3::ZERO, Vec3::Z);
    assert!(
        casters.blocks(x, n, Vec3::Z, 0.95),
        "the sphere's near side is at 0.9 m"
    );
    assert!(
        !casters.blocks(x, n, Vec3::Z, 0.85),
        "the ray stops short of it"
    );
    assert!(!casters.blocks(x, n, Vec3::X, 5.0), "beside it");
    assert!(!casters.blocks(x, n, Vec3::NEG_Z, 5.0), "away from it");
    let grazing = Vec3::new(0.15, 0.0, 1.0).normalize();
    assert!(!casters.blocks(x, n, grazing, 5.0), "past its rim");
}

#[test]
fn rays_through_a_sphere_are_blocked_and_beside_it_pass() {
    let casters = Casters::new(&[ball([0.0, 0.0, 1.0], 0.1)]);
    let hard = Cone::new(Vec3::Z, 0.0, 8);
    assert_eq!(hard.rays(), 1);
    assert_eq!(casters.visibility(Vec3::ZERO, Vec3::Z, &hard, 0.0), 0.0);
    assert_eq!(
        casters.visibility(Vec3::new(0.2, 0.0, 0.0), Vec3::Z, &hard, 0.0),
        1.0
    );
    // Behind the light's direction: no shadow.
    assert_eq!(
        casters.visibility(Vec3::new(0.0, 0.0, 2.0), Vec3::Z, &hard, 0.0),
        1.0
    );
    // A soft cone of 10° at 1 m covers a disc of radius ≈ 0.176 m: at the sphere's edge
    // (0.1 m off axis) part of the rays pass.
    let soft = Cone::new(Vec3::Z, 10.0, 64);
    let centre = casters.visibility(Vec3::ZERO, Vec3::Z, &soft, 0.3);
    let edge = casters.visibility(Vec3::new(0.1, 0.0, 0.0), Vec3::Z, &soft, 0.3);
    let far = casters.visibility(Vec3::new(0.3, 0.0, 0.0), Vec3::Z, &soft, 0.3);
    // Umbra fraction at the centre: (0.1/0.176)² ≈ 0.32 of the disc blocked.
    assert!((0.55..0.8).contains(&centre), "{centre}");
    assert!(edge > centre && edge < 1.0, "{edge}");
    assert_eq!(far, 1.0);
}

/// A camera 1 m above a floor (z = 0) looking down, 64×64 at f = 64 px, that sees a slab
/// 20 cm tall over the floor's part x < −0.2 m (pixels u < 16).
fn floor_with_slab() -> GBuffer {
    use arlight_core::{Intrinsics, Projection, Se3};
    GBuffer {
        view: "camera".into(),
        projection: Projection::Perspective(Intrinsics::square(64, 64.0)),
        t_world_view: Se3::new(
            glam::DQuat::from_rotation_x(std::f64::consts::PI),
            glam::DVec3::new(0.0, 0.0, 1.0),
        ),
        depth: Image::from_fn(64, 64, |u, _| if u < 16 { 0.8 } else { 1.0 }),
        normals: Image::filled(64, 64, Vec3::NEG_Z),
        weights: None,
        color: None,
        source: None,
    }
}

/// The slab's shadow on a virtual surface lying on the floor, lit from −x at 45° by a light 7°
/// in radius: dark under the slab's edge, lit beyond, and across the geometric edge (x = 0)
/// the share of the light's disc that passes the edge — the penumbra a real lamp casts, where
/// one ray toward the light's centre can only say 0 or 1.
#[test]
fn a_real_shadow_on_a_virtual_surface_has_the_lights_penumbra() {
    let gr = floor_with_slab();
    let casters = Casters::new(&[]);
    let sun = Sun {
        cone: Cone::new(Vec3::new(-1.0, 0.0, 1.0).normalize(), 7.0, 16),
        intensity: 1.0,
        casters: &casters,
        march: Some(RealMarch::new([&gr], 1.5)),
    };
    let at = |x: f32| soft_real_visibility(&sun, Vec3::new(x, 0.05, 0.0), Vec3::Z, 40, 30);
    assert_eq!(at(-0.1), 0.0, "umbra");
    assert_eq!(at(0.1), 1.0, "lit");
    let edge = at(0.0);
    assert!((0.25..=0.75).contains(&edge), "at the edge {edge}");
    // Across the penumbra the light grows: a few centimetres wide, not a step.
    let across: Vec<f32> = (-4..=4).map(|i| at(0.01 * i as f32)).collect();
    let between = across.iter().filter(|v| **v > 0.0 && **v < 1.0).count();
    assert!(between >= 3, "{across:?}");
    assert!(across.first() < across.last(), "{across:?}");
    // One ray toward LD: only dark or lit.
    for i in -4..=4 {
        let hard = real_visibility_at(&sun, Vec3::new(0.01 * i as f32, 0.05, 0.0), Vec3::Z, 40, 30);
        assert!(hard == 0.0 || hard == 1.0, "{hard}");
    }
    // Facing away from the light: 1 (the cosine is 0 there).
    assert_eq!(
        soft_real_visibility(&sun, Vec3::new(-0.1, 0.05, 0.0), Vec3::NEG_Z, 40, 30),
        1.0
    );
}
