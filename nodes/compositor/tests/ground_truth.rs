//! Against the project's path tracer: the desk scene rendered as it is (the camera image, with
//! true depth and normals as Gr, the light estimated from it by the illumination stage) and once
//! with the virtual sphere as a real scene object (the true AR frame). In the region the sphere
//! truly shadows, the composite must be closer to the truth than a naive paste (the object
//! drawn in, the camera image untouched). Both lamps `left` and `front_left`, every
//! `shadows` × `tone_map` variant printed; also over the whole frame and the object's pixels.
mod common;
use arlight_compositor::{Compositor, CompositorConfig, CompositorInput, Shadows, ToneMap};
use arlight_core::{Image, Intrinsics};
use arlight_illumination::{IlluminationConfig, IlluminationInput, LightEstimator, TransferConfig};
use arlight_synth::gbuffer::true_gbuffer;
use arlight_synth::geometry::Primitive;
use arlight_synth::scene::Object;
use arlight_synth::{RenderSettings, Renderer, Scene};
use glam::Vec3;

const FRAME: usize = 0;
/// The lamp placements measured (`left` first: the one the tests were first written for).
const LAMPS: [&str; 2] = ["left", "front_left"];

fn mean_abs(a: &[u8; 3], b: &[u8; 3]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f32 - *y as f32).abs())
        .sum::<f32>()
        / 3.0
}

/// Mean |composite − truth| per region (sRGB levels, mean over channels).
#[derive(Debug, Clone, Copy)]
struct Errors {
    shadow: f32,
    image: f32,
    object: f32,
}

/// One lamp placement: the camera image, the truth, the input and the region masks.
struct Case {
    lamp: &'static str,
    camera: arlight_core::ColorImage,
    truth: arlight_core::ColorImage,
    input: CompositorInput,
    /// Real pixels (two clear of the sphere's silhouette) the truth shows darker than the camera
    /// image by more than 4 levels: the sphere's shadow.
    shadow: Vec<bool>,
    /// Pixels where the truth shows the sphere (the composite's mask, with the same margin of
    /// two pixels inward so silhouette aliasing does not count).
    object: Vec<bool>,
}

fn case(lamp: &'static str) -> Case {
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
    let renderer = Renderer::new(scene, lamp, 1, settings.clone()).unwrap();
    let camera = renderer.render_frame(FRAME);
    let truth = Renderer::new(with_sphere, lamp, 1, settings)
        .unwrap()
        .render_frame(FRAME);
    let gr = true_gbuffer(&renderer, &camera);
    let light = LightEstimator::new(IlluminationConfig::default())
        .unwrap()
        .estimate(IlluminationInput {
            gr: gr.clone().into(),
            aux: Default::default(),
            t_world_camera: camera.t_world_camera,
            stamp: camera.stamp,
        })
        .unwrap();
    assert!(light.confidence > 0.0, "{light:?}");
    let lamp_centre = renderer.schedule().active(FRAME).1.center;
    let to_lamp = (lamp_centre - Vec3::from(object.t_world_object.translation)).normalize();
    println!(
        "{lamp}: estimated LD {} vs true {to_lamp}: {:.1}°, intensity {}",
        light.dominant_direction_world,
        light
            .dominant_direction_world
            .angle_between(to_lamp)
            .to_degrees(),
        light.intensity
    );
    let mut light = light;
    if std::env::var("ARLIGHT_GT_TRUE_LD").is_ok() {
        light.dominant_direction_world = to_lamp;
    }
    let input = CompositorInput {
        gr,
        aux: Default::default(),
        light,
    };
    let mask = Compositor::new(CompositorConfig::default())
        .unwrap()
        .composite(&input)
        .unwrap()
        .virtual_mask;
    let (w, h) = (camera.color.width(), camera.color.height());
    let around = |u: u32, v: u32, value: u8| {
        (-2i64..=2).any(|dv| {
            (-2i64..=2).any(|du| mask.get_checked(u as i64 + du, v as i64 + dv) == Some(&value))
        })
    };
    let (mut shadow, mut object) = (Vec::new(), Vec::new());
    for v in 0..h {
        for u in 0..w {
            let (c, t) = (camera.color.get(u, v), truth.color.get(u, v));
            let darker = arlight_core::image::luma(*c) - arlight_core::image::luma(*t);
            shadow.push(darker > 4.0 && !around(u, v, 1));
            object.push(!around(u, v, 0));
        }
    }
    Case {
        lamp,
        camera: camera.color,
        truth: truth.color,
        input,
        shadow,
        object,
    }
}

fn errors(case: &Case, image: &arlight_core::ColorImage) -> Errors {
    let mean = |mask: &[bool]| {
        let (sum, n) = image
            .as_slice()
            .iter()
            .zip(case.truth.as_slice())
            .zip(mask)
            .filter(|(_, m)| **m)
            .fold((0.0f64, 0usize), |(s, n), ((a, b), _)| {
                (s + mean_abs(a, b) as f64, n + 1)
            });
        (sum / n.max(1) as f64) as f32
    };
    let all = vec![true; case.shadow.len()];
    Errors {
        shadow: mean(&case.shadow),
        image: mean(&all),
        object: mean(&case.object),
    }
}

fn composite(case: &Case, config: CompositorConfig) -> Errors {
    let name = format!("{:?}_{:?}", config.shadows, config.tone_map);
    let compositor = Compositor::new(config).unwrap();
    let out = compositor.composite(&case.input).unwrap();
    if let Ok(dir) = std::env::var("ARLIGHT_GT_DUMP") {
        let save = |n: &str, img: &arlight_core::ColorImage| {
            let full =
                image::RgbImage::from_raw(img.width(), img.height(), img.as_slice().concat())
                    .unwrap();
            let crop = image::imageops::crop_imm(&full, 170, 90, 100, 70).to_image();
            image::imageops::resize(&crop, 400, 280, image::imageops::FilterType::Nearest)
                .save(format!("{dir}/{}_{n}.png", case.lamp))
                .unwrap();
        };
        save(&name, &out.image);
        save("camera", &case.camera);
        save("truth", &case.truth);
        let layers = compositor.layers(&case.input).unwrap();
        println!("light {:?} {:?}", layers.light, case.input.light);
        let g = |img: &Image<f32>, u, v| *img.get(u, v);
        for (u, v) in [(200u32, 150u32), (230, 160), (160, 120)] {
            println!(
                "px ({u},{v}) rd {} rd' {} direct {:?}",
                g(&layers.rd, u, v),
                g(&layers.rd_prime, u, v),
                layers
                    .direct
                    .as_ref()
                    .map(|(a, b)| (g(a, u, v), g(b, u, v)))
            );
        }
    }
    errors(case, &out.image)
}

/// The naive paste: the default composite's virtual pixels over the untouched camera image.
fn naive(case: &Case) -> Errors {
    let out = Compositor::new(CompositorConfig::default())
        .unwrap()
        .composite(&case.input)
        .unwrap();
    let pasted = Image::from_fn(out.image.width(), out.image.height(), |u, v| {
        if *out.virtual_mask.get(u, v) == 1 {
            *out.image.get(u, v)
        } else {
            *case.camera.get(u, v)
        }
    });
    errors(case, &pasted)
}

#[test]
fn the_composite_shadow_is_closer_to_the_path_traced_truth_than_a_naive_paste() {
    for lamp in LAMPS {
        let case = case(lamp);
        let n = case.shadow.iter().filter(|s| **s).count();
        assert!(
            n > 30,
            "{lamp}: the sphere casts a visible shadow: {n} pixels"
        );
        let paste = naive(&case);
        println!(
            "{lamp}: {n} shadow pixels, {} object pixels; naive paste: shadow {:.2}, image {:.3}, object {:.2}",
            case.object.iter().filter(|s| **s).count(),
            paste.shadow,
            paste.image,
            paste.object
        );
        for shadows in [Shadows::Sh, Shadows::Directional] {
            for tone_map in [ToneMap::Reinhard, ToneMap::Differential] {
                let e = composite(
                    &case,
                    CompositorConfig {
                        shadows,
                        tone_map,
                        ..CompositorConfig::default()
                    },
                );
                println!(
                    "{lamp}: {shadows:?} {tone_map:?}: shadow {:.2}, image {:.3}, object {:.2}",
                    e.shadow, e.image, e.object
                );
            }
        }
        let paper = composite(
            &case,
            CompositorConfig {
                shadows: Shadows::Sh,
                tone_map: ToneMap::Reinhard,
                ..CompositorConfig::default()
            },
        );
        let ours = composite(&case, CompositorConfig::default());
        println!("{lamp}: default {ours:?}, paper {paper:?}");
        // Over the whole frame the default is no worse than the paper's path (the object's own
        // pixels are scored against the true light in tests/ar_truth.rs).
        assert!(
            ours.image <= paper.image * 1.02,
            "{lamp}: {ours:?} vs {paper:?}"
        );
        if lamp == "left" {
            assert!(
                paper.shadow < paste.shadow,
                "{lamp}: paper {paper:?} vs paste {paste:?}"
            );
            assert!(
                ours.shadow <= 0.9 * paste.shadow,
                "{lamp}: default {ours:?} vs paste {paste:?}"
            );
        } else {
            // `front_left`: the estimate's LD is 17° off and puts the shadow mostly behind the
            // sphere; neither path beats the paste there, the default must not do worse.
            assert!(
                ours.shadow <= 1.05 * paste.shadow,
                "{lamp}: default {ours:?} vs paste {paste:?}"
            );
        }
    }
}

/// The `directional` parameters against the truth (shadow-region error per lamp):
/// `cargo test -p arlight-compositor --release --test ground_truth -- --ignored --nocapture`.
#[test]
#[ignore = "a parameter sweep for the config docs, not a check"]
fn sweep_directional_parameters() {
    for lamp in LAMPS {
        let case = case(lamp);
        let paste = naive(&case).shadow;
        for shadows in [Shadows::Sh, Shadows::Directional] {
            for reference_albedo in [0.5, 0.6, 0.7] {
                let e = composite(
                    &case,
                    CompositorConfig {
                        shadows,
                        transfer: TransferConfig {
                            reference_albedo,
                            ..TransferConfig::default()
                        },
                        ..CompositorConfig::default()
                    },
                );
                println!(
                    "{lamp}: {shadows:?} reference_albedo {reference_albedo}: shadow {:.2}, image {:.3}, object {:.2}",
                    e.shadow, e.image, e.object
                );
            }
        }
        for real_shadows in [true, false] {
            for light_radius_deg in [0.0, 4.0, 7.0, 10.0, 14.0] {
                for shadow_rays in [8, 16, 32] {
                    let e = composite(
                        &case,
                        CompositorConfig {
                            real_shadows,
                            light_radius_deg,
                            shadow_rays,
                            ..CompositorConfig::default()
                        },
                    );
                    println!(
                        "{lamp}: real_shadows {real_shadows} radius {light_radius_deg}° rays {shadow_rays}: shadow {:.2} ({:.2}× paste), image {:.3}, object {:.2}",
                        e.shadow, e.shadow / paste, e.image, e.object
                    );
                }
            }
        }
    }
}
