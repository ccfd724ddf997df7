//! Behaviour of the visibility term on analytic scenes: the continuous K/χ of eq 8 against the
//! binary depth test in a concave corner (Fig. 5c/d), and occluders that only an auxiliary buffer
//! sees (Fig. 5a, y2).
mod common;

use arlight_core::sh::basis;
use arlight_core::{GBuffer, Image, Intrinsics, Projection, Se3};
use arlight_illumination::transfer::surface;
use arlight_illumination::{RadianceTransfer, SamplingPattern, VisibilityMode};
use common::{raycast, Plane};
use glam::{DQuat, DVec3, Vec2, Vec3};

fn transfer(n: usize, radius: f32, bias: f32, mode: VisibilityMode) -> RadianceTransfer {
    RadianceTransfer::new(SamplingPattern::new(n, 1).unwrap(), radius, bias, mode)
}

/// Mean band-0 transfer (an ambient-occlusion measure: π·Y₀₀ when open) over `pixels`.
fn mean_t0(rt: &RadianceTransfer, gr: &GBuffer, pixels: &[(u32, u32)]) -> f32 {
    let occ = rt.occluders(gr, &[]);
    let a = gr.t_world_view.to_affine();
    let sum: f32 = pixels
        .iter()
        .map(|&(u, v)| rt.transfer_t(&occ, surface(gr, &a, u, v).unwrap(), (u, v))[0])
        .sum();
    sum / pixels.len() as f32
}

#[test]
fn continuous_k_makes_corners_brighter_than_the_binary_test() {
    // Camera frame = world; floor y = 0.5 (below), back wall z = 2: the crease is at row 33.5.
    let k = Intrinsics {
        width: 64,
        height: 48,
        fx: 40.0,
        fy: 40.0,
        cx: 31.5,
        cy: 23.5,
    };
    let planes = [
        Plane {
            point: Vec3::new(0.0, 0.5, 0.0),
            normal: Vec3::NEG_Y,
        },
        Plane {
            point: Vec3::new(0.0, 0.0, 2.0),
            normal: Vec3::NEG_Z,
        },
    ];
    let exact = raycast(&planes, Projection::Perspective(k), Se3::IDENTITY);
    // Sensor-like depth steps of 1 cm (a Kinect's at ~2.5 m): the staircase is what falsely
    // self-occludes under a binary test.
    let depth = exact.depth.map(|z| (z / 0.01).round() * 0.01);
    let gr = common::gbuffer(k, Se3::IDENTITY, depth, exact.color.clone().unwrap());
    let gr = GBuffer {
        normals: exact.normals,
        ..gr
    };
    let corner: Vec<(u32, u32)> = (31..=36)
        .flat_map(|v| (16..48).map(move |u| (u, v)))
        .collect();
    let open: Vec<(u32, u32)> = (4..8).flat_map(|v| (16..48).map(move |u| (u, v))).collect();
    let continuous = transfer(128, 0.3, 0.002, VisibilityMode::Continuous);
    let binary = transfer(128, 0.3, 0.002, VisibilityMode::Binary);
    let unoccluded = std::f32::consts::PI * 0.282_094_8;
    let (c, b) = (
        mean_t0(&continuous, &gr, &corner),
        mean_t0(&binary, &gr, &corner),
    );
    let (co, bo) = (
        mean_t0(&continuous, &gr, &open),
        mean_t0(&binary, &gr, &open),
    );
    eprintln!("corner T₀: continuous {c:.3}, binary {b:.3}; open wall {co:.3} / {bo:.3} (open {unoccluded:.3})");
    // Both see the corner as occluded, the binary test more so (Fig. 5c vs 5d: light reaches
    // into the corner). Measured: continuous 0.799, binary 0.787 of open 0.886 — eq 8's χ is
    // within 1% of 1 at N = 128, so only occluders almost along ωj keep K near 0.
    assert!(c < 0.97 * unoccluded, "{c}");
    assert!(c > 1.01 * b, "continuous {c} vs binary {b}");
    assert!(
        co >= bo && co > 0.98 * unoccluded,
        "open wall: continuous {co}, binary {bo}"
    );
}

#[test]
fn auxiliary_buffer_occluder_outside_the_view_blocks_light() {
    // World z up, floor z = 0; a narrow camera looks at the origin from (0, −1.5, 1.2).
    let k = Intrinsics {
        width: 64,
        height: 48,
        fx: 200.0,
        fy: 200.0,
        cx: 31.5,
        cy: 23.5,
    };
    let pose = Se3::look_at(DVec3::new(0.0, -1.5, 1.2), DVec3::ZERO, DVec3::Z).unwrap();
    let floor = [Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    }];
    let gr = raycast(&floor, Projection::Perspective(k), pose);
    // A 0.4 × 0.3 m shelf 0.25 m above the floor, beyond the target, outside the frustum.
    let (lo, hi, height) = (Vec2::new(-0.2, 0.05), Vec2::new(0.2, 0.35), 0.25);
    let centre = ((lo + hi) / 2.0).extend(height);
    let in_camera = pose.inverse().to_affine().transform_point3(centre);
    let uv = k.project(in_camera).unwrap();
    assert!(
        uv.y < 0.0 || uv.y > 48.0,
        "the shelf must be off the image: {uv}"
    );
    // Top view: orthographic, 2 × 2 m at 50 px/m from 3 m up, looking down (view y = −world y).
    let ortho = Projection::Orthographic {
        width: 100,
        height: 100,
        pixels_per_metre: Vec2::splat(50.0),
        cx: 49.5,
        cy: 49.5,
    };
    let top_pose = Se3::new(
        DQuat::from_rotation_x(std::f64::consts::PI),
        DVec3::new(0.0, 0.0, 3.0),
    );
    let world = top_pose.to_affine();
    let depth = Image::from_fn(100, 100, |u, v| {
        let p = world.transform_point3(ortho.unproject(u as f32, v as f32, 0.0));
        let over = p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y;
        if over {
            3.0 - height
        } else {
            3.0
        }
    });
    let top = GBuffer {
        view: "top".into(),
        projection: ortho,
        t_world_view: top_pose,
        depth,
        normals: Image::filled(100, 100, Vec3::NAN),
        weights: None,
        color: None,
        source: None,
    };
    let rt = transfer(256, 0.5, 0.01, VisibilityMode::Continuous);
    let x = surface(&gr, &pose.to_affine(), 32, 24).unwrap();
    assert!(
        x.x.length() < 0.02 && x.n.abs_diff_eq(Vec3::Z, 1e-3),
        "{x:?}"
    );
    let toward = basis((centre - x.x).normalize());
    let response = |aux: &[GBuffer]| -> f32 {
        let t = rt.transfer_t(&rt.occluders(&gr, aux), x, (0, 0));
        t.iter().zip(&toward).map(|(a, b)| a * b).sum()
    };
    let (without, with) = (response(&[]), response(std::slice::from_ref(&top)));
    eprintln!("transfer toward the shelf: without aux {without:.3}, with aux {with:.3}");
    assert!(with < 0.8 * without, "with {with} vs without {without}");
}
