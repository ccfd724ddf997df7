use super::*;

/// Depth alone: no photometric system.
const NO_COLOUR: Option<(fn() -> NormalEquations, f64)> = None;

#[test]
fn three_orthogonal_planes_are_well_conditioned_and_one_is_not() {
    let mut corner = NormalEquations::zero();
    let mut wall = NormalEquations::zero();
    for i in 0..20 {
        for j in 0..20 {
            let (a, b) = (i as f32 * 0.05, j as f32 * 0.05);
            corner.add_pair(Vec3::new(a, b, 1.0), Vec3::new(a, b, 1.0), Vec3::Z);
            corner.add_pair(Vec3::new(1.0, a, b), Vec3::new(1.0, a, b), Vec3::X);
            corner.add_pair(Vec3::new(a, 1.0, b), Vec3::new(a, 1.0, b), Vec3::Y);
            wall.add_pair(Vec3::new(a, b, 1.0), Vec3::new(a, b, 1.0), Vec3::Z);
        }
    }
    assert!(corner.condition() < 1e3, "{}", corner.condition());
    assert!(wall.condition() > 1e12, "{}", wall.condition());
    let (_, free, _) = corner.remapped_step(1e5, NO_COLOUR).unwrap();
    assert_eq!(free, 0);
    let (_, free, _) = wall.remapped_step(1e5, NO_COLOUR).unwrap();
    assert_eq!(free, 3, "x, y and the rotation about z are free");
}

/// A 1 × 1 m wall at z = 1 m facing the camera, the frame's points 2 cm in front of it.
fn wall_2cm_ahead() -> NormalEquations {
    let mut wall = NormalEquations::zero();
    for i in 0..20 {
        for j in 0..20 {
            let (a, b) = (i as f32 * 0.05 - 0.5, j as f32 * 0.05 - 0.5);
            wall.add_pair(Vec3::new(a, b, 0.98), Vec3::new(a, b, 1.0), Vec3::Z);
        }
    }
    wall
}

#[test]
fn a_wall_step_moves_only_along_its_normal() {
    // The frame is 2 cm in front of the model wall: the step is −2 cm along z, nothing else.
    let (xi, free, _) = wall_2cm_ahead().remapped_step(1e5, NO_COLOUR).unwrap();
    assert_eq!(free, 3);
    for (i, x) in xi.iter().enumerate() {
        let want = if i == 5 { 0.02 } else { 0.0 };
        assert!((x - want).abs() < 1e-6, "ξ = {xi:?}");
    }
}

#[test]
fn colour_pins_a_free_direction_and_leaves_the_constrained_ones_to_depth() {
    // The wall of the test above, and a photometric system that sees a 1 cm slide along x
    // (a free direction of the wall) and, wrongly, a 5 cm step along z (which depth fixes).
    let wall = wall_2cm_ahead();
    let mut photo = NormalEquations::zero();
    for _ in 0..100 {
        photo.add_row(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0], -0.01, 1.0);
        photo.add_row(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0], -0.05, 1.0);
    }
    let (xi, free, _) = wall.remapped_step(1e5, Some((|| photo, 300.0))).unwrap();
    assert_eq!(free, 2, "y and the roll stay free");
    let want = [0.0, 0.0, 0.0, 0.01, 0.0, 0.02];
    for (x, w) in xi.iter().zip(want) {
        assert!((x - w).abs() < 1e-6, "ξ = {xi:?}");
    }
    // Where depth constrains everything, colour changes nothing.
    let mut corner = NormalEquations::zero();
    for i in 0..20 {
        for j in 0..20 {
            let (a, b) = (i as f32 * 0.05, j as f32 * 0.05);
            corner.add_pair(Vec3::new(a, b, 0.99), Vec3::new(a, b, 1.0), Vec3::Z);
            corner.add_pair(Vec3::new(1.0, a, b), Vec3::new(1.0, a, b), Vec3::X);
            corner.add_pair(Vec3::new(a, 1.0, b), Vec3::new(a, 1.0, b), Vec3::Y);
        }
    }
    let alone = corner.remapped_step(1e5, NO_COLOUR).unwrap();
    let with = corner.remapped_step(1e5, Some((|| photo, 300.0))).unwrap();
    assert_eq!(with.1, 0);
    assert!(
        (alone.0 - with.0).norm() < 1e-12,
        "{:?} vs {:?}",
        alone.0,
        with.0
    );
}

#[test]
fn squared_distance_gate_decides_as_the_distance_one() {
    for gate in [0.1f32, 0.05, 0.3, 1.0, 7.77, 1e-3, 0.0] {
        let limit = largest_square_within(gate);
        assert!(limit.sqrt() <= gate, "{gate}");
        // Every f32 within 4096 ulps of the limit, and a sweep from 0 to 100 gates².
        let near = (0..8192u32).map(|i| f32::from_bits((limit.to_bits() + i).saturating_sub(4096)));
        let sweep = (0..100_000).map(|i| i as f32 * 1e-3 * gate * gate);
        for x in near.chain(sweep) {
            assert_eq!(x > limit, x.sqrt() > gate, "gate {gate}, d² {x}");
        }
    }
    assert_eq!(largest_square_within(f32::INFINITY), f32::INFINITY);
}
