//! The written dataset: TUM layout like the Mitsuba folder, read back by the project's own readers.
mod common;
use arlight_core::ground_truth::LightsFile;
use arlight_core::pose::read_tum_trajectory;
use arlight_synth::{write_dataset, DatasetOptions, DepthNoise, RenderSettings, Renderer, Scene};

fn opts(out: &std::path::Path, light: &str, noise: DepthNoise) -> DatasetOptions {
    DatasetOptions {
        scene: "desk_dynamic".into(),
        light: light.into(),
        frames: 4,
        settings: RenderSettings {
            intrinsics: common::small_camera(3),
            spp: 2,
            noise,
            ..RenderSettings::default()
        },
        out: out.to_owned(),
        force: false,
        ar_objects: Vec::new(),
    }
}

#[test]
fn writes_a_tum_folder_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seq");
    let o = opts(&out, "switch", DepthNoise::Kinect);
    let mut calls = Vec::new();
    write_dataset(&o, |done, total| calls.push((done, total))).unwrap();
    assert_eq!(calls, vec![(1, 4), (2, 4), (3, 4), (4, 4)]);
    for f in [
        "rgb.txt",
        "depth.txt",
        "associations.txt",
        "groundtruth.txt",
        "calibration.yaml",
        "lights.json",
        "objects.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let poses = read_tum_trajectory(&out.join("groundtruth.txt")).unwrap();
    assert_eq!(poses.len(), 4);
    let r = Renderer::new(
        Scene::load("desk_dynamic").unwrap(),
        "switch",
        4,
        o.settings.clone(),
    )
    .unwrap();
    for (i, p) in poses.iter().enumerate() {
        assert!(p.t_world_camera.translation.distance(r.pose(i).translation) < 1e-8);
        let name = format!("{:.6}.png", p.stamp);
        for d in ["rgb", "depth", "depth_gt"] {
            assert!(out.join(d).join(&name).is_file(), "{d}/{name}");
        }
    }
    let assoc = std::fs::read_to_string(out.join("associations.txt")).unwrap();
    assert_eq!(assoc.lines().count(), 4);
    let first = assoc.lines().next().unwrap();
    assert_eq!(
        first,
        "1700000000.000000 rgb/1700000000.000000.png 1700000000.000000 depth/1700000000.000000.png"
    );
    let lights = LightsFile::load(&out.join("lights.json")).unwrap();
    assert_eq!(lights.dominant_switch_frame, Some(2));
    assert_eq!(lights.frames[1].active_light, "front_left");
    assert_eq!(lights.frames[2].active_light, "front_right");
    assert_eq!(lights.lights.len(), 3);
    assert_eq!(lights.lights[0].active_frames, [0, 1]);
    let calib = std::fs::read_to_string(out.join("calibration.yaml")).unwrap();
    assert!(
        calib.contains("fx: 65.625000") && calib.contains("depth_scale: 5000.0"),
        "{calib}"
    );
    let objects: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("objects.json")).unwrap()).unwrap();
    assert_eq!(objects["dynamic"].as_array().unwrap().len(), 2);
    assert_eq!(
        objects["dynamic"][0]["offsets"].as_array().unwrap().len(),
        4
    );
    // The exact depth PNG is the renderer's noiseless depth.
    let gt = image::open(out.join("depth_gt").join("1700000000.000000.png"))
        .unwrap()
        .into_luma16();
    let exact = r.render_frame(0).depth_noiseless.to_u16(5000.0);
    assert_eq!(gt.as_raw(), &exact);
}

#[test]
fn renders_are_deterministic_per_seed() {
    let k = common::small_camera(3);
    let make = |seed| {
        let s = RenderSettings {
            intrinsics: k,
            spp: 2,
            seed,
            noise: DepthNoise::Kinect,
            ..RenderSettings::default()
        };
        Renderer::new(Scene::load("desk").unwrap(), "front", 1, s)
            .unwrap()
            .render_frame(0)
    };
    let (a, b, c) = (make(1), make(1), make(2));
    assert_eq!(a.color, b.color);
    assert_eq!(a.depth.to_u16(5000.0), b.depth.to_u16(5000.0));
    assert_ne!(a.color, c.color);
    assert_eq!(
        a.depth_noiseless.to_u16(5000.0),
        c.depth_noiseless.to_u16(5000.0)
    );
}

/// With AR objects, rgb_ar/ holds every frame again with the objects made real: the same image
/// where nothing reaches the objects (same seed, same samples), a different one where they are
/// seen, and ar_objects.json names them.
#[test]
fn ar_objects_are_rendered_beside_the_camera_frames() {
    use arlight_synth::geometry::Primitive;
    use arlight_synth::scene::Object;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seq");
    let sphere = Object {
        name: "virtual".into(),
        shape: Primitive::Sphere {
            center: [0.3, -0.25, 0.46],
            radius: 0.06,
        },
        albedo: [0.8, 0.8, 0.8],
        velocity: None,
    };
    let o = DatasetOptions {
        scene: "desk".into(),
        frames: 2,
        ar_objects: vec![sphere.clone()],
        ..opts(&out, "right", DepthNoise::None)
    };
    write_dataset(&o, |_, _| {}).unwrap();
    let read: Vec<Object> =
        serde_json::from_str(&std::fs::read_to_string(out.join("ar_objects.json")).unwrap())
            .unwrap();
    assert_eq!(read, vec![sphere]);
    for name in ["1700000000.000000.png", "1700000000.033333.png"] {
        let camera = image::open(out.join("rgb").join(name)).unwrap().into_rgb8();
        let truth = image::open(out.join("rgb_ar").join(name))
            .unwrap()
            .into_rgb8();
        let same = camera
            .pixels()
            .zip(truth.pixels())
            .filter(|(a, b)| a == b)
            .count();
        let all = camera.pixels().len();
        assert!(same < all, "{name}: the sphere is not in view");
        assert!(
            2 * same > all,
            "{name}: only {same} of {all} pixels unchanged"
        );
    }
}
