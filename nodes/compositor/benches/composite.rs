//! The whole compositor at 640×480 (Kinect VGA), Full and Fast (OursFast): a 10 cm virtual
//! sphere on a real floor under a directional light, indirect light on, the default
//! `shadows: directional` and the paper's `shadows: sh`:
//! `cargo bench -p arlight-compositor`.
#[path = "../tests/common/mod.rs"]
mod common;

use arlight_compositor::{Compositor, CompositorInput, Shadows};
use arlight_core::Intrinsics;
use arlight_illumination::TransferMode;
use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;

fn composite(c: &mut Criterion) {
    let floor = [Solid::Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    }];
    let input = CompositorInput {
        gr: gbuffer(
            Intrinsics::kinect_vga(),
            look_at([0.0, -1.2, 1.0], [0.0, 0.0, 0.0]),
            &floor,
            150,
        ),
        aux: Default::default(),
        light: directional_light(Vec3::new(1.0, 0.0, 1.0), 0.5, 0.03),
    };
    let mut group = c.benchmark_group("compositor 640x480");
    group.sample_size(10);
    for (name, mode) in [
        ("Full", TransferMode::Full),
        ("Fast (4x4)", TransferMode::Fast),
    ] {
        for shadows in [Shadows::Directional, Shadows::Sh] {
            let mut config = config(vec![sphere("ball", [0.0, 0.0, 0.1], 0.1, [0.8; 3])]);
            config.mode = mode;
            config.shadows = shadows;
            let compositor = Compositor::new(config).expect("valid config");
            let name = match shadows {
                Shadows::Directional => name.to_string(),
                Shadows::Sh => format!("{name} shadows=sh"),
            };
            group.bench_function(name, |b| b.iter(|| compositor.composite(&input)));
        }
    }
    group.finish();
}

criterion_group!(benches, composite);
criterion_main!(benches);
