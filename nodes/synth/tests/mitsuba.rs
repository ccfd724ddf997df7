//! The `desk` scene against the Mitsuba 3 reference frames (a renderer no one here wrote):
//! depth to the millimetre at the reference poses, colour within a stated mean difference, and the
//! ground-truth light SH against the reference's lights.json.
mod common;
use arlight_core::ground_truth::LightsFile;
use arlight_core::pose::read_tum_trajectory;
use arlight_synth::render::{srgb8, srgb_to_linear};
use arlight_synth::{truth, RenderSettings, Renderer, Scene};

fn renderer(level: u32, spp: u32) -> Renderer {
    let settings = RenderSettings {
        intrinsics: common::small_camera(level),
        spp,
        ..RenderSettings::default()
    };
    Renderer::new(Scene::load("desk").unwrap(), "front_left", 30, settings).unwrap()
}

#[test]
fn depth_matches_mitsuba_to_the_millimetre() {
    let dir = common::mitsuba_dir();
    let poses = read_tum_trajectory(&dir.join("groundtruth.txt")).unwrap();
    let r = renderer(0, 1);
    for i in [0, 29] {
        let ours = r.depth_at(i, poses[i].t_world_camera).to_u16(5000.0);
        let name = format!("{:.6}.png", poses[i].stamp);
        let theirs = image::open(dir.join("depth").join(name))
            .unwrap()
            .into_luma16();
        let (mut both, mut within, mut mismatch) = (0usize, 0usize, 0usize);
        for (a, b) in ours.iter().zip(theirs.as_raw()) {
            match (*a, *b) {
                (0, 0) => {}
                (0, _) | (_, 0) => mismatch += 1,
                (a, b) => {
                    both += 1;
                    // 5 units of 1/5000 m = 1 mm.
                    within += ((a as i32 - b as i32).abs() <= 5) as usize;
                }
            }
        }
        let frac = within as f64 / both as f64;
        eprintln!(
            "frame {i}: {both} pixels with depth in both, {:.4}% within 1 mm, {mismatch} valid/missing mismatches",
            100.0 * frac
        );
        assert!(both > 150_000);
        assert!(frac > 0.995, "{frac}");
        assert!(mismatch < 300, "{mismatch}");
    }
}

/// Mean absolute difference of our 160×120 render from the reference averaged over 4×4 blocks
/// (in linear light, then sRGB): compares shading, not sampling of edges.
#[test]
fn color_is_close_to_mitsuba() {
    let dir = common::mitsuba_dir();
    let poses = read_tum_trajectory(&dir.join("groundtruth.txt")).unwrap();
    let r = renderer(2, 16);
    for i in [0, 29] {
        let ours = r.render_at(i, poses[i].t_world_camera).color;
        let name = format!("{:.6}.png", poses[i].stamp);
        let theirs = image::open(dir.join("rgb").join(name)).unwrap().into_rgb8();
        let (mut mad, mut bias) = (0f64, 0f64);
        for v in 0..ours.height() {
            for u in 0..ours.width() {
                let a = ours.get(u, v);
                for (c, ours_c) in a.iter().enumerate() {
                    let mut lin = 0.0;
                    for dv in 0..4 {
                        for du in 0..4 {
                            lin += srgb_to_linear(theirs.get_pixel(4 * u + du, 4 * v + dv).0[c]);
                        }
                    }
                    let b = srgb8(lin / 16.0) as f64;
                    mad += (*ours_c as f64 - b).abs();
                    bias += *ours_c as f64 - b;
                }
            }
        }
        let n = (ours.len() * 3) as f64;
        eprintln!(
            "frame {i}: colour mean abs difference {:.2} sRGB levels, mean bias {:+.2}",
            mad / n,
            bias / n
        );
        // Measured 1.2–1.6 levels (our 16 spp noise plus Mitsuba's 64 spp noise; Mitsuba's
        // Gaussian pixel filter vs our box filter at edges).
        assert!(mad / n < 3.0, "{}", mad / n);
        assert!((bias / n).abs() < 1.0, "{}", bias / n);
    }
}

#[test]
fn light_sh_matches_the_mitsuba_ground_truth() {
    let reference = LightsFile::load(&common::mitsuba_dir().join("lights.json")).unwrap();
    let r = renderer(3, 1);
    let frames = (0..30)
        .map(|i| r.render_at(i, r.pose(i)).light)
        .collect::<Vec<_>>();
    let ours = truth::lights_file(r.scene(), r.schedule(), 1.0, frames);
    let (a, b) = (
        ours.lights[0].area.as_ref().unwrap(),
        reference.lights[0].area.as_ref().unwrap(),
    );
    for (x, y) in a.center_world.iter().zip(&b.center_world) {
        assert!((x - y).abs() < 1e-5);
    }
    for (x, y) in a.sh_world_rgb.iter().zip(&b.sh_world_rgb) {
        assert!((x[0] - y[0]).abs() < 2e-3, "{x:?} vs {y:?}");
    }
    assert_eq!(a.power_rgb, b.power_rgb);
    assert_eq!(
        ours.lights[1].irradiance_unoccluded_rgb,
        reference.lights[1].irradiance_unoccluded_rgb
    );
    for (f, g) in ours.frames.iter().zip(&reference.frames) {
        assert_eq!(f.timestamp, g.timestamp);
        for (x, y) in f
            .dominant_light_dir_camera
            .iter()
            .zip(&g.dominant_light_dir_camera)
        {
            assert!((x - y).abs() < 1e-5, "frame {}", f.index);
        }
        for (x, y) in f.light_center_camera.iter().zip(&g.light_center_camera) {
            assert!(
                (x - y).abs() < 1e-5,
                "frame {}: {:?} vs {:?}",
                f.index,
                f.light_center_camera,
                g.light_center_camera
            );
        }
        for (x, y) in f.sh_camera_rgb.iter().zip(&g.sh_camera_rgb) {
            assert!(
                (x[1] - y[1]).abs() < 2e-3,
                "frame {}: {x:?} vs {y:?}",
                f.index
            );
        }
    }
}
