//! Against the project's path tracer: the desk scene rendered as it is (the camera image, with
//! true depth and normals as Gr, the light estimated from it by the illumination stage) and once
//! with the virtual sphere as a real scene object (the true AR frame). In the region the sphere
//! truly shadows, the composite must be closer to the truth than a naive paste (the object
//! drawn in, the camera image untouched).
mod common;
use arlight_compositor::{Compositor, CompositorConfig, CompositorInput, ToneMap};
use arlight_core::{GBuffer, Image, Intrinsics, Projection};
use arlight_illumination::{IlluminationConfig, IlluminationInput, LightEstimator};
use arlight_synth::geometry::{Primitive, Ray};
use arlight_synth::scene::Object;
use arlight_synth::tracer::{FrameGeometry, Surface};
use arlight_synth::{RenderSettings, Renderer, Scene};
use glam::{Mat3, Vec3};

const FRAME: usize = 0;
const LAMP: &str = "left";

/// Gr of a rendered frame: true depth, true normals (traced), the rendered color.
fn gr_of(renderer: &Renderer, frame: &arlight_synth::RenderedFrame) -> GBuffer {
    let k = renderer.settings().intrinsics;
    let lamp = renderer.schedule().active(FRAME).1;
    let geo = FrameGeometry::new(renderer.scene(), lamp, 0.0);
    let cam = frame.t_world_camera.to_affine();
    let rot = Mat3::from(cam.matrix3);
    let origin = Vec3::from(cam.translation);
    let normals = Image::from_fn(k.width, k.height, |u, v| {
        let d_cam = Vec3::new((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
        let dir = (rot * d_cam).normalize();
        match geo.trace(&Ray { origin, dir }) {
            Some(Surface::Object { normal, .. }) => {
                let n = if normal.dot(dir) > 0.0 {
                    -normal
                } else {
                    normal
                };
                rot.transpose() * n
            }
            _ => Vec3::NAN,
        }
    });
    GBuffer {
        view: "camera".into(),
        projection: Projection::Perspective(k),
        t_world_view: frame.t_world_camera,
        depth: frame.depth_noiseless.clone(),
        normals,
        weights: None,
        color: Some(frame.color.clone()),
        source: None,
    }
}

fn mean_abs(a: &[u8; 3], b: &[u8; 3]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f32 - *y as f32).abs())
        .sum::<f32>()
        / 3.0
}

#[test]
fn the_composite_shadow_is_closer_to_the_path_traced_truth_than_a_naive_paste() {
    let settings = RenderSettings {
        intrinsics: Intrinsics::kinect_vga().downsampled(1),
        spp: 16,
        ..RenderSettings::default()
    };
    let object = CompositorConfig::default().objects[0].clone();
    let scene = Scene::load("desk").unwrap();
    let mut with_sphere = scene.clone();
    let radius = match object.shape {
        arlight_compositor::VirtualShape::Sphere { radius } => radius,
        _ => unreachable!("the default object is a sphere"),
    };
    with_sphere.objects.push(Object {
        name: "virtual".into(),
        shape: Primitive::Sphere {
            center: object.t_world_object.translation,
            radius,
        },
        albedo: object.albedo,
        velocity: None,
    });
    let renderer = Renderer::new(scene, LAMP, 1, settings.clone()).unwrap();
    let camera = renderer.render_frame(FRAME);
    let truth = Renderer::new(with_sphere, LAMP, 1, settings)
        .unwrap()
        .render_frame(FRAME);
    let gr = gr_of(&renderer, &camera);
    let light = LightEstimator::new(IlluminationConfig::default())
        .unwrap()
        .estimate(IlluminationInput {
            gr: gr.clone(),
            aux: vec![],
            t_world_camera: camera.t_world_camera,
            stamp: camera.stamp,
        })
        .unwrap();
    assert!(light.confidence > 0.0, "{light:?}");
    let input = CompositorInput {
        gr,
        aux: vec![],
        light,
    };
    let (w, h) = (camera.color.width(), camera.color.height());
    let mut report = Vec::new();
    for tone_map in [ToneMap::Reinhard, ToneMap::Off, ToneMap::Ratio] {
        let config = CompositorConfig {
            tone_map,
            ..CompositorConfig::default()
        };
        let out = Compositor::new(config).unwrap().composite(&input).unwrap();
        // The shadow region: real pixels (two pixels clear of the sphere's silhouette) that the
        // truth shows darker than the camera image by more than 4 levels.
        let near_virtual = |u: u32, v: u32| {
            (-2i64..=2).any(|dv| {
                (-2i64..=2).any(|du| {
                    out.virtual_mask.get_checked(u as i64 + du, v as i64 + dv) == Some(&1)
                })
            })
        };
        let (mut ours, mut naive, mut n) = (0.0f32, 0.0f32, 0usize);
        for v in 0..h {
            for u in 0..w {
                let (c, t) = (camera.color.get(u, v), truth.color.get(u, v));
                let darker = arlight_core::image::luma(*c) - arlight_core::image::luma(*t);
                if darker > 4.0 && !near_virtual(u, v) {
                    ours += mean_abs(out.image.get(u, v), t);
                    naive += mean_abs(c, t);
                    n += 1;
                }
            }
        }
        let (ours, naive) = (ours / n as f32, naive / n as f32);
        println!("{tone_map:?}: shadow region {n} pixels, mean |composite − truth| {ours:.2} levels, naive paste {naive:.2}");
        report.push((tone_map, n, ours, naive));
    }
    let (_, n, ours, naive) = report[0];
    assert!(n > 30, "the sphere casts a visible shadow: {n} pixels");
    assert!(
        ours < naive,
        "default (Reinhard) {ours} vs naive paste {naive}"
    );
}
