use super::*;

fn small() -> TsdfVolume {
    TsdfVolume::new(&VolumeConfig {
        resolution: 16,
        size_m: 1.6,
        centre: [0.0, 0.0, 0.0],
        ..VolumeConfig::default()
    })
    .unwrap()
}

#[test]
fn placement_follows_the_config() {
    let v = small();
    assert_eq!(v.voxel_size(), 0.1);
    assert_eq!(v.bounds(), (Vec3::splat(-0.8), Vec3::splat(0.8)));
    assert!((v.truncation() - 0.4).abs() < 1e-6);
    assert!(v.is_empty());
    assert_eq!(v.geometry().block_of(Vec3::splat(0.79)), Some(7));
    assert_eq!(v.geometry().block_of(Vec3::new(0.0, 0.0, 0.81)), None);
}

#[test]
fn corner_indices_are_the_storage_indices_across_block_faces() {
    let v = small();
    let g = *v.geometry();
    // Inside a block, and straddling block faces on one, two and three axes.
    for base in [
        UVec3::new(2, 9, 4),
        UVec3::new(7, 9, 4),
        UVec3::new(2, 7, 7),
        UVec3::new(7, 7, 7),
        UVec3::new(0, 14, 8),
    ] {
        let indices = v.corner_indices(base);
        for (corner, &i) in indices.iter().enumerate() {
            assert_eq!(i, g.index(base + corner_offset(corner)), "{base} {corner}");
        }
    }
}

#[test]
fn block_layout_round_trips() {
    let g = *small().geometry();
    for v in [UVec3::ZERO, UVec3::new(15, 3, 9), UVec3::new(8, 8, 7)] {
        let i = g.index(v);
        assert_eq!(g.block_voxel(i / BLOCK_VOXELS, i % BLOCK_VOXELS), v);
    }
}

#[test]
fn gradient_is_the_central_difference_of_the_trilinear_field() {
    let mut v = small();
    let g = *v.geometry();
    // A curved field, so every corner of every cell matters.
    for i in 0..v.tsdf.len() {
        let p = g.voxel_centre(g.block_voxel(i / BLOCK_VOXELS, i % BLOCK_VOXELS));
        v.tsdf[i] = (3.0 * p.x).sin() + p.y * p.z - 0.5 * p.z * p.z;
    }
    // The definition: F trilinear at p ± one voxel along each axis, each its own lookup.
    let f = |q: Vec3| -> f32 {
        v.corners(q)
            .unwrap()
            .iter()
            .map(|&(i, k)| k * v.tsdf[i])
            .sum()
    };
    let h = g.voxel_size;
    for p in [
        Vec3::new(0.13, -0.2, 0.31),
        Vec3::new(-0.42, 0.37, -0.05),
        Vec3::new(0.55, 0.6, -0.61),
    ] {
        let d = |axis: Vec3| f(p + axis * h) - f(p - axis * h);
        let reference = Vec3::new(d(Vec3::X), d(Vec3::Y), d(Vec3::Z)).normalize();
        let n = v.gradient(p).unwrap();
        assert!(n.dot(reference) > 1.0 - 1e-6, "{n} vs {reference}");
    }
    // The central differences need a voxel beyond the cell on every side.
    assert!(v.gradient(Vec3::new(0.0, 0.0, 0.68)).is_none());
}

#[test]
fn normal_and_weight_are_the_gradient_and_the_sampled_weight_bit_for_bit() {
    let mut v = small();
    let g = *v.geometry();
    // A curved field with varying weights and an unobserved slab at 0.2 < x < 0.35.
    for i in 0..v.tsdf.len() {
        let p = g.voxel_centre(g.block_voxel(i / BLOCK_VOXELS, i % BLOCK_VOXELS));
        v.tsdf[i] = (3.0 * p.x).sin() + p.y * p.z - 0.5 * p.z * p.z;
        v.weight[i] = if (0.2..0.35).contains(&p.x) {
            0.0
        } else {
            1.0 + p.y.abs()
        };
    }
    let mut found = [0; 2];
    for n in 0..2000 {
        // A sweep of points across the grid, block faces and the slab included.
        let t = n as f32 / 2000.0;
        let p = Vec3::new(
            1.55 * t - 0.78,
            (40.0 * t).sin() * 0.7,
            (23.0 * t).cos() * 0.7,
        );
        let reference = v.gradient(p).zip(v.sample(p).map(|s| s.weight));
        let merged = v.normal_and_weight(p);
        assert_eq!(
            merged.map(|(n, w)| (n.to_array().map(f32::to_bits), w.to_bits())),
            reference.map(|(n, w)| (n.to_array().map(f32::to_bits), w.to_bits())),
            "{p}"
        );
        found[usize::from(merged.is_some())] += 1;
    }
    assert!(found[0] > 500 && found[1] > 500, "{found:?}");
}

#[test]
fn trilinear_sample_is_exact_on_a_linear_field_and_none_where_unobserved() {
    let mut v = small();
    assert!(v.sample(Vec3::ZERO).is_none());
    let g = *v.geometry();
    // F = x / µ, a plane at x = 0 facing +x.
    for i in 0..v.tsdf.len() {
        let p = g.voxel_centre(g.block_voxel(i / BLOCK_VOXELS, i % BLOCK_VOXELS));
        v.tsdf[i] = p.x / g.truncation;
        v.weight[i] = 3.0;
    }
    let s = v.sample(Vec3::new(0.13, -0.2, 0.31)).unwrap();
    assert!((s.tsdf - 0.13 / 0.4).abs() < 1e-5, "{s:?}");
    assert!((s.weight - 3.0).abs() < 1e-5);
    let n = v.gradient(Vec3::new(0.05, 0.1, 0.0)).unwrap();
    assert!(n.dot(Vec3::X) > 0.9999, "{n}");
    // Outside the outermost voxel centres there is nothing to interpolate.
    assert!(v.sample(Vec3::splat(0.79)).is_none());
}
