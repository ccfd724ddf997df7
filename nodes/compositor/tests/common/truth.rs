//! The ground truth of inserting the default virtual sphere into the desk scene: the scene
//! rendered by the project's path tracer as the camera sees it and once with the sphere made a
//! real object, Gr from the renderer's exact depth and normals, the light estimated from the
//! camera frame and the true light in the estimate's units. Shared by tests/ar_truth.rs and the
//! `ar_truth` example.
use arlight_compositor::{CompositorConfig, VirtualShape};
use arlight_core::{ColorImage, GBuffer, Intrinsics, LightEstimate};
use arlight_illumination::{IlluminationConfig, IlluminationInput, LightEstimator};
use arlight_synth::gbuffer::true_gbuffer;
use arlight_synth::geometry::Primitive;
use arlight_synth::scene::{Object, Placement};
use arlight_synth::{RenderSettings, Renderer, Scene};
use glam::Vec3;
use std::f32::consts::PI;

/// Lamps beside, in front of (behind the camera) and behind the scene: name, azimuth and
/// elevation in degrees (the camera's orbit starts on −y looking toward +y).
pub const LAMPS: [(&str, f32, f32); 4] = [
    ("side_right", 0.0, 35.0),
    ("side_left", 180.0, 35.0),
    ("front", -90.0, 50.0),
    ("back", 90.0, 40.0),
];

/// One frame of one lamp.
pub struct TruthCase {
    pub camera: ColorImage,
    pub truth: ColorImage,
    pub gr: GBuffer,
    pub estimate: LightEstimate,
    /// The lamp and environment as the estimate would hold them exactly: l = (A_r/π)·L, the
    /// dominant direction from the sphere to the lamp and I_D = (A_r/π)·L·Ω_lamp.
    pub true_light: LightEstimate,
}

/// The desk scene with the [`LAMPS`] placements.
pub fn desk() -> Scene {
    let mut scene = Scene::load("desk").expect("built-in scene");
    for (name, azimuth_deg, elevation_deg) in LAMPS {
        scene.lamp.placements.insert(
            name.into(),
            Placement {
                azimuth_deg,
                elevation_deg,
            },
        );
    }
    scene
}

/// Frame `frame` of `lamp` at 320×240 and `spp` samples per pixel.
pub fn case(lamp: &'static str, frame: usize, spp: u32) -> TruthCase {
    let settings = RenderSettings {
        intrinsics: Intrinsics::kinect_vga().downsampled(1),
        spp,
        ..RenderSettings::default()
    };
    let config = CompositorConfig::default();
    let object = config.objects[0].clone();
    let VirtualShape::Sphere { radius } = object.shape else {
        panic!("the default object is a sphere");
    };
    let scene = desk();
    let mut with_sphere = scene.clone();
    let centre = Vec3::from(object.t_world_object.translation);
    with_sphere.objects.push(Object {
        name: "virtual".into(),
        shape: Primitive::Sphere {
            center: centre.to_array(),
            radius,
        },
        albedo: object.albedo,
        velocity: None,
    });
    let renderer = Renderer::new(scene, lamp, 30, settings.clone()).expect("lamp placement");
    let camera = renderer.render_frame(frame);
    let truth = Renderer::new(with_sphere, lamp, 30, settings)
        .expect("lamp placement")
        .render_frame(frame);
    let gr = true_gbuffer(&renderer, &camera);
    let estimate = LightEstimator::new(IlluminationConfig::default())
        .expect("default config")
        .estimate(IlluminationInput {
            gr: gr.clone().into(),
            aux: Default::default(),
            t_world_camera: camera.t_world_camera,
            stamp: camera.stamp,
        })
        .expect("a valid frame");
    let lamp_now = renderer.schedule().active(frame).1;
    let to_lamp = lamp_now.center - centre;
    let scale = config.transfer.reference_albedo / PI;
    let sh = arlight_synth::truth::incident_sh(renderer.scene(), &lamp_now, glam::DQuat::IDENTITY);
    let mut true_light = estimate.clone();
    for (c, t) in true_light.sh_world.iter_mut().zip(&sh) {
        *c = scale * t[1] as f32;
    }
    let omega =
        lamp_now.area() * lamp_now.normal.dot(-to_lamp.normalize()) / to_lamp.length_squared();
    let environment = renderer.scene().environment_radiance[1];
    true_light.ambient_sh_world = [0.0; 16];
    true_light.ambient_sh_world[0] = scale * environment * (4.0 * PI).sqrt();
    true_light.dominant_direction_world = to_lamp.normalize();
    true_light.intensity = scale * lamp_now.radiance.y * omega;
    true_light.confidence = 1.0;
    TruthCase {
        camera: camera.color,
        truth: truth.color,
        gr,
        estimate,
        true_light,
    }
}
