//! Light ground truth and shading agree on where the lamp is: the brightest normal of a diffuse
//! sphere points at the lamp, and the written SH is largest toward the lamp.
mod common;
use arlight_core::sh::{self, fibonacci_sphere};
use arlight_synth::lamp::direction;
use arlight_synth::{truth, RenderSettings, Renderer, Scene};
use glam::{DQuat, Vec3};

#[test]
fn brightest_sphere_normal_points_at_the_lamp() {
    let scene = Scene::load("sphere").unwrap();
    let k = common::small_camera(1);
    let settings = RenderSettings {
        intrinsics: k,
        spp: 8,
        ..RenderSettings::default()
    };
    let centre = Vec3::new(0.0, 0.0, 0.45);
    for light in ["front_left", "front"] {
        let r = Renderer::new(scene.clone(), light, 1, settings.clone()).unwrap();
        let lamp_centre = r.schedule().active(0).1.center;
        let f = r.render_frame(0);
        let cam = f.t_world_camera;
        // Sphere pixels: back-projected points on the sphere's surface; their normals and luma.
        let mut lit: Vec<(f32, Vec3)> = Vec::new();
        for v in 0..k.height {
            for u in 0..k.width {
                let z = *f.depth.get(u, v);
                if !z.is_finite() {
                    continue;
                }
                let p = cam
                    .transform_point(k.unproject(u as f32, v as f32, z).as_dvec3())
                    .as_vec3();
                if ((p - centre).length() - 0.3).abs() < 2e-3 {
                    lit.push((
                        arlight_core::image::luma(*f.color.get(u, v)),
                        (p - centre) / 0.3,
                    ));
                }
            }
        }
        lit.sort_by(|a, b| b.0.total_cmp(&a.0));
        // Mean normal of the brightest 2 % (robust to render noise).
        let top = &lit[..lit.len() / 50];
        let n: Vec3 = top.iter().map(|t| t.1).sum::<Vec3>().normalize();
        let to_lamp = (lamp_centre - centre).normalize();
        let angle = n.dot(to_lamp).clamp(-1.0, 1.0).acos().to_degrees();
        eprintln!(
            "{light}: brightest normal {angle:.2}° from the lamp ({} sphere pixels)",
            lit.len()
        );
        assert!(lit.len() > 1500);
        assert!(angle < 5.0, "{light}: {angle}°");
    }
}

#[test]
fn light_sh_is_largest_toward_the_lamp() {
    let scene = Scene::load("desk").unwrap();
    for light in scene.lamp.placements.keys() {
        let r = Renderer::new(scene.clone(), light, 1, RenderSettings::default()).unwrap();
        let lamp = &r.schedule().active(0).1;
        let coeffs = truth::incident_sh(&scene, lamp, DQuat::IDENTITY);
        let c: sh::ShCoeffs = std::array::from_fn(|i| coeffs[i][0] as f32);
        let d = direction(lamp.placement);
        let toward = sh::evaluate(&c, d);
        let (best, best_dir) = fibonacci_sphere(20_000)
            .into_iter()
            .map(|w| (sh::evaluate(&c, w), w))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap();
        let off = best_dir.dot(d).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(toward >= best - 1e-4, "{light}: {toward} < {best}");
        assert!(off < 2.0, "{light}: maximum {off}° from the lamp");
        // Lamp + environment: the mean radiance is the environment's plus the lamp's share.
        assert!(c[0] > 0.08 * (4.0 * std::f32::consts::PI).sqrt());
    }
}
