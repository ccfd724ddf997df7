//! Bad input gets an error that names the problem and the fix.
use arlight_synth::{write_dataset, DatasetOptions, RenderSettings, Scene, SynthError};

#[test]
fn unknown_scene_lists_the_built_in_ones() {
    let err = Scene::load("dek").unwrap_err().to_string();
    assert!(err.contains("`dek`"), "{err}");
    for name in [
        "desk",
        "sphere",
        "clutter",
        "desk_dynamic",
        "plant_leaves_view",
    ] {
        assert!(err.contains(name), "{err}");
    }
    let err = Scene::load("/nonexistent/scene.yaml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/scene.yaml"), "{err}");
}

#[test]
fn unknown_light_lists_the_placements() {
    let scene = Scene::load("desk").unwrap();
    let err = arlight_synth::Renderer::new(scene, "behind", 10, RenderSettings::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("`behind`"), "{err}");
    for name in [
        "front_left",
        "front",
        "front_right",
        "left",
        "right",
        "switch",
    ] {
        assert!(err.contains(name), "{err}");
    }
}

#[test]
fn malformed_scene_names_the_key() {
    let base = "environment_radiance: [0.1, 0.1, 0.1]\nlamp: { size: [0.5, 0.5], radiance: [1, 1, 1], distance: 2 }\n";
    let misspelt = format!("{base}objects:\n  - {{ name: s, albedo: [0.5, 0.5, 0.5], shape: {{ type: sphere, center: [0, 0, 0], radus: 1 }} }}\n");
    let err = Scene::parse(&misspelt, "t", "t.yaml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("t.yaml") && err.contains("radus"), "{err}");
    let wrong_type = format!("{base}objects:\n  - {{ name: s, albedo: gray, shape: {{ type: sphere, center: [0, 0, 0], radius: 1 }} }}\n");
    let err = Scene::parse(&wrong_type, "t", "t.yaml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("objects[0].albedo"), "{err}");
    let top = format!("{base}objcts: []\n");
    let err = Scene::parse(&top, "t", "t.yaml").unwrap_err().to_string();
    assert!(err.contains("objcts"), "{err}");
    let negative = format!("{base}objects:\n  - {{ name: s, albedo: [0.5, 0.5, 0.5], shape: {{ type: sphere, center: [0, 0, 0], radius: -1 }} }}\n");
    let err = Scene::parse(&negative, "t", "t.yaml").unwrap_err();
    assert!(matches!(err, SynthError::SceneInvalid { .. }), "{err}");
    assert!(err.to_string().contains("object `s`"), "{err}");
    let err = Scene::parse("lamp: [1, 2", "t", "t.yaml").unwrap_err();
    assert!(matches!(err, SynthError::SceneSyntax { .. }), "{err}");
}

#[test]
fn non_empty_output_folder_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("keep.txt"), "mine").unwrap();
    let mut opts = DatasetOptions {
        scene: "sphere".into(),
        light: "front".into(),
        frames: 1,
        settings: RenderSettings {
            intrinsics: arlight_core::Intrinsics::kinect_vga().downsampled(4),
            spp: 1,
            ..RenderSettings::default()
        },
        out: dir.path().to_owned(),
        force: false,
        ar_objects: Vec::new(),
    };
    let err = write_dataset(&opts, |_, _| {}).unwrap_err();
    assert!(matches!(err, SynthError::OutputNotEmpty { .. }));
    assert!(err.to_string().contains("--force"), "{err}");
    opts.force = true;
    write_dataset(&opts, |_, _| {}).unwrap();
    assert!(dir.path().join("keep.txt").exists());
}
