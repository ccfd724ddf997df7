//! `arlight eval DATASET --out DIR` through the program: a small synthetic dataset with every
//! ground truth, and the same images without any, give a report that names both sequences with no
//! NaN, a results.json with an estimate per frame (errors only where truth exists), TUM
//! trajectories and valid PNGs.
use std::path::Path;
use std::process::Command;

fn arlight(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(args)
        .output()
        .expect("arlight runs");
    assert!(
        out.status.success(),
        "arlight {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A copy of `from` without groundtruth.txt, lights.json and depth_gt/: a dataset as a user's
/// own recording would be.
fn strip_truth(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if ["groundtruth.txt", "lights.json", "depth_gt", "objects.json"].contains(&name.as_ref()) {
            continue;
        }
        if entry.path().is_dir() {
            std::os::unix::fs::symlink(entry.path(), to.join(&*name)).unwrap();
        } else {
            std::fs::copy(entry.path(), to.join(&*name)).unwrap();
        }
    }
}

#[test]
fn eval_writes_a_report_with_and_without_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("desk_kinect");
    let d = data.to_str().unwrap();
    arlight(&[
        "synth",
        "--scene",
        "desk",
        "--light",
        "front_left",
        "--frames",
        "5",
        "--spp",
        "1",
        "--noise",
        "kinect",
        "--out",
        d,
    ]);
    let bare = dir.path().join("my_recording");
    strip_truth(&data, &bare);
    let out = dir.path().join("eval");
    let stdout = arlight(&[
        "eval",
        d,
        bare.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(stdout.contains("| desk_kinect | 5 |"), "{stdout}");

    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("## desk_kinect") && md.contains("## my_recording"),
        "{md}"
    );
    assert!(!md.contains("NaN"), "NaN in the report");

    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let seqs = results["sequences"].as_array().unwrap();
    assert_eq!(seqs.len(), 2);
    let (with, without) = (&seqs[0], &seqs[1]);
    assert_eq!(with["frames"].as_array().unwrap().len(), 5);
    assert_eq!(without["frames"].as_array().unwrap().len(), 5);
    // Every frame of both has an estimate with 16 SH coefficients and a pose.
    for f in seqs.iter().flat_map(|s| s["frames"].as_array().unwrap()) {
        let est = &f["estimate"];
        assert_eq!(est["sh_world"].as_array().map(Vec::len), Some(16), "{f}");
        assert!(est["direction_camera"].is_array() && est["direction_world"].is_array());
        assert!(f["t_world_camera"]["translation"].is_array());
    }
    // Errors where there is truth, none where there is not.
    let last = &with["frames"][4];
    let angle = last["angle_error_deg"].as_f64().expect("angle with truth");
    assert!((0.0..=180.0).contains(&angle));
    assert!(last["position_error_m"].as_f64().expect("ATE with truth") < 0.05);
    let depth = &last["depth"];
    assert!(depth["gr_mean_abs_m"].as_f64().is_some() && depth["dc_mean_abs_m"].as_f64().is_some());
    assert!(with["summary"]["angle_median_deg"].is_f64());
    assert!(without["frames"][4]["angle_error_deg"].is_null());
    assert!(without["summary"]["ate"].is_null());

    for name in ["desk_kinect", "my_recording"] {
        let traj = std::fs::read_to_string(out.join(name).join("trajectory.txt")).unwrap();
        assert_eq!(traj.lines().filter(|l| !l.starts_with('#')).count(), 5);
        for pic in ["environment.png", "trajectory.png"] {
            let p = out.join(name).join(pic);
            let img = image::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(img.width() > 300, "{}", p.display());
        }
    }
    image::open(out.join("boxplot_other.png")).expect("box plot of the sequence with truth");
    image::open(out.join("desk_kinect/error.png")).expect("error over time");

    // Every depth image 8-bit: `eval` and `run` read nothing, so both fail and say why, and
    // eval still writes what it found.
    let broken = dir.path().join("eight_bit_depth");
    strip_truth(&data, &broken);
    std::fs::remove_file(broken.join("depth")).unwrap();
    std::fs::create_dir(broken.join("depth")).unwrap();
    for entry in std::fs::read_dir(data.join("depth")).unwrap() {
        let name = entry.unwrap().file_name();
        image::GrayImage::new(640, 480)
            .save(broken.join("depth").join(name))
            .unwrap();
    }
    let b = broken.to_str().unwrap();
    let out2 = dir.path().join("eval_broken");
    let failed = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["eval", b, "--out", out2.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&failed.stderr);
    assert!(!failed.status.success(), "{err}");
    assert!(
        err.contains("no frame was processed of eight_bit_depth (5 frames: unreadable ("),
        "{err}"
    );
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("results.json")).unwrap()).unwrap();
    let unreadable = &results["sequences"][0]["not_processed"]["unreadable"];
    let total: u64 = unreadable
        .as_object()
        .unwrap()
        .values()
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert_eq!(total, 5, "{results}");
    let md = std::fs::read_to_string(out2.join("report.md")).unwrap();
    assert!(md.contains("Not processed: 5 frames: unreadable ("), "{md}");

    let config = dir.path().join("broken.yaml");
    std::fs::write(&config, format!("sensor: {{source: tum, path: {b:?}}}\n")).unwrap();
    let failed = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["run", config.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&failed.stderr);
    assert!(!failed.status.success(), "{err}");
    assert!(
        err.contains("no frame was processed (source: frames 0, skipped 5 ("),
        "{err}"
    );
}

/// The AR check end to end: `synth --ar-objects default` renders the truth of inserting the
/// compositor's default sphere, `eval --ar` runs the compositor and scores every AR frame per
/// region (results.json, report.md, a picture per frame), under the estimate, the true light and
/// through the paper's path; a dataset without that truth is refused with the command that makes
/// it.
#[test]
fn eval_ar_scores_the_ar_frames_against_the_truth_of_inserting_the_objects() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("desk_right_ar");
    let d = data.to_str().unwrap();
    let synth = |extra: &[&str], out: &str| {
        let mut args = vec![
            "synth", "--scene", "desk", "--light", "right", "--frames", "3", "--spp", "2", "--out",
            out,
        ];
        args.extend_from_slice(extra);
        arlight(&args);
    };
    synth(&["--ar-objects", "default"], d);
    let out = dir.path().join("eval");
    let stdout = arlight(&["eval", "--ar", d, "--out", out.to_str().unwrap()]);
    assert!(stdout.contains("| desk_right_ar | 3 |"), "{stdout}");

    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let seq = &results["sequences"][0];
    let scored: Vec<&serde_json::Value> = seq["frames"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| !f["ar"].is_null())
        .collect();
    assert!(!scored.is_empty(), "no AR frame was scored: {seq}");
    for f in &scored {
        let ar = &f["ar"];
        // The 6 cm sphere covers about a thousand pixels 2 px inside its outline.
        assert!(ar["object_pixels"].as_u64().unwrap() > 500, "{ar}");
        assert!(ar["object"].as_f64().unwrap() < 80.0, "{ar}");
        // Away from the sphere and its effect the AR frame is the camera frame.
        assert!(ar["outside_mean"].as_f64().unwrap() < 0.25, "{ar}");
        let index = f["index"].as_u64().unwrap();
        let p = out.join("desk_right_ar/ar").join(format!("{index:04}.png"));
        let img = image::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(img.width() > 4 * img.height() / 2, "{}", p.display());
        // The same frame under the dataset's true light: the same regions (they depend on the
        // geometry only), and its own picture.
        let truth = &f["ar_true_light"];
        assert_eq!(truth["object_pixels"], ar["object_pixels"], "{truth}");
        assert_eq!(truth["effect_pixels"], ar["effect_pixels"], "{truth}");
        let p = out
            .join("desk_right_ar/ar_true_light")
            .join(format!("{index:04}.png"));
        assert!(p.is_file(), "{}", p.display());
        // The paper's path with the same estimate: the same regions, finite scores, its own
        // picture.
        let paper = &f["ar_paper"];
        assert_eq!(paper["object_pixels"], ar["object_pixels"], "{paper}");
        assert_eq!(paper["effect_pixels"], ar["effect_pixels"], "{paper}");
        for key in [
            "object",
            "effect",
            "no_shadow",
            "outside_mean",
            "outside_max",
        ] {
            let v = paper[key].as_f64();
            assert!(v.is_some_and(f64::is_finite), "ar_paper.{key}: {paper}");
        }
        assert_eq!(paper["no_shadow"], ar["no_shadow"], "{paper}");
        let p = out
            .join("desk_right_ar/ar_paper")
            .join(format!("{index:04}.png"));
        assert!(p.is_file(), "{}", p.display());
        // The pasted objects: the same regions, the real pixels left as the camera saw them
        // (outside and effect as the camera frame: the effect error is the no-shadow one).
        let pasted = &f["ar_pasted"];
        assert_eq!(pasted["object_pixels"], ar["object_pixels"], "{pasted}");
        assert_eq!(pasted["outside_mean"].as_f64(), Some(0.0), "{pasted}");
        assert_eq!(pasted["effect"], pasted["no_shadow"], "{pasted}");
        assert!(
            pasted["object"].as_f64().is_some_and(f64::is_finite),
            "{pasted}"
        );
        let p = out
            .join("desk_right_ar/ar_pasted")
            .join(format!("{index:04}.png"));
        assert!(p.is_file(), "{}", p.display());
    }
    // Under the true light, a side lamp's virtual shadow is nearer the truth than no shadow.
    let truth = &seq["summary"]["ar_true_light"];
    assert!(truth["effect_ratio"].as_f64().unwrap() < 1.0, "{truth}");
    let summary = &seq["summary"]["ar"];
    assert_eq!(
        summary["frames"].as_u64(),
        Some(scored.len() as u64),
        "{summary}"
    );
    // The paper's SSDO shadow and Reinhard's operator are another method than the default's
    // shadow rays and differential tone mapping: their effect ratios differ.
    let paper = &seq["summary"]["ar_paper"];
    assert_eq!(paper["frames"], summary["frames"], "{paper}");
    let (ours, theirs) = (
        summary["effect_ratio"].as_f64().unwrap(),
        paper["effect_ratio"].as_f64().unwrap(),
    );
    assert!(
        theirs.is_finite() && (ours - theirs).abs() > 0.05,
        "default {ours} vs paper {theirs}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("AR frames against the truth") && !md.contains("NaN"),
        "{md}"
    );
    let mut table = md
        .lines()
        .skip_while(|l| !l.starts_with("| sequence | AR frames |"));
    let header = table.next().unwrap_or_else(|| panic!("no AR table: {md}"));
    assert!(
        header.ends_with("| paper: object | paper: effect / no shadow | pasted: object |"),
        "{header}"
    );
    let row = table.nth(1).unwrap();
    let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
    assert_eq!(cells.len(), 12, "{row}");
    assert_eq!(
        cells[9],
        format!("{:.1}", paper["object"].as_f64().unwrap()),
        "{row}"
    );
    assert_eq!(cells[10], format!("{theirs:.2}"), "{row}");

    let plain = dir.path().join("desk_right");
    synth(&[], plain.to_str().unwrap());
    let refused = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["eval", "--ar", plain.to_str().unwrap(), "--out"])
        .arg(dir.path().join("eval2"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("arlight synth --ar-objects"),
        "{err}"
    );
}

/// The dataset's frames written as a bag the way the sensor node publishes them (color rgb8,
/// depth 32FC1, camera_info, ground_truth/pose and ground_truth/light; namespaced as a
/// recording under `/robot1` would be).
fn write_bag(folder: &Path, bag: &Path) {
    use arlight_bag::{
        definitions::DefinitionSource, BagWriter, QosProfile, TopicSpec, WriterOptions,
    };
    use arlight_ros::convert;
    use arlight_ros::r2r::WrappedTypesupport;
    use arlight_sensor::{FrameSource, TumOptions, TumSource};

    let mut source = TumSource::open(folder, &TumOptions::default()).unwrap();
    let k = source.intrinsics();
    let mut defs = DefinitionSource::from_env();
    let mut w = BagWriter::create(bag, WriterOptions::default()).unwrap();
    let topics = [
        ("/robot1/camera/color/image_raw", "sensor_msgs/msg/Image"),
        ("/robot1/camera/depth/image", "sensor_msgs/msg/Image"),
        (
            "/robot1/camera/color/camera_info",
            "sensor_msgs/msg/CameraInfo",
        ),
        ("/robot1/ground_truth/pose", "geometry_msgs/msg/PoseStamped"),
        (
            "/robot1/ground_truth/light",
            "arlight_msgs/msg/LightEstimate",
        ),
    ];
    for (name, type_name) in topics {
        w.add_topic(TopicSpec {
            name: name.into(),
            type_name: type_name.into(),
            offered_qos_profiles: vec![QosProfile::default()],
            definition: defs.full_text(type_name),
        })
        .unwrap();
    }
    let mut t = 1_000_000_000u64;
    let mut put = |w: &mut BagWriter, topic: &str, bytes: Vec<u8>| {
        t += 1000;
        w.write(topic, t, t, &bytes).unwrap();
    };
    while let Some(f) = source.next_frame().unwrap() {
        let s = f.stamp;
        let gt = f.ground_truth.clone().expect("synthetic truth");
        let light = gt.light.clone().expect("light truth");
        put(
            &mut w,
            topics[3].0,
            convert::pose_stamped_msg(&gt.t_world_camera, s, "world")
                .to_serialized_bytes()
                .unwrap(),
        );
        put(
            &mut w,
            topics[4].0,
            convert::light_msg(&light, "world", "camera")
                .to_serialized_bytes()
                .unwrap(),
        );
        put(
            &mut w,
            topics[2].0,
            convert::camera_info_msg(&k, s, "camera")
                .to_serialized_bytes()
                .unwrap(),
        );
        put(
            &mut w,
            topics[0].0,
            convert::color_msg(&f.color, s, "camera")
                .to_serialized_bytes()
                .unwrap(),
        );
        put(
            &mut w,
            topics[1].0,
            convert::depth_m_msg(&f.depth, s, "camera")
                .to_serialized_bytes()
                .unwrap(),
        );
    }
    w.finish().unwrap();
}

#[test]
fn a_bag_evaluates_like_the_folder_it_was_made_from() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("sphere");
    arlight(&[
        "synth",
        "--scene",
        "sphere",
        "--light",
        "front",
        "--frames",
        "4",
        "--spp",
        "1",
        "--out",
        data.to_str().unwrap(),
    ]);
    let bag = dir.path().join("sphere_bag");
    write_bag(&data, &bag);
    let out = dir.path().join("eval");
    arlight(&[
        "eval",
        data.to_str().unwrap(),
        bag.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let seqs = results["sequences"].as_array().unwrap();
    let (folder, bagged) = (&seqs[0]["frames"], &seqs[1]["frames"]);
    assert_eq!(
        bagged.as_array().unwrap().len(),
        4,
        "every frame of the bag"
    );
    for i in 0..4 {
        let (a, b) = (&folder[i], &bagged[i]);
        assert!((a["stamp"].as_f64().unwrap() - b["stamp"].as_f64().unwrap()).abs() < 1e-6);
        let (ea, eb) = (
            a["angle_error_deg"].as_f64().unwrap(),
            b["angle_error_deg"].as_f64().unwrap(),
        );
        assert!(
            (ea - eb).abs() < 1e-3,
            "frame {i}: folder {ea}° vs bag {eb}°"
        );
        assert!(b["true_pose"].is_object() && b["true_light"].is_object());
        for j in 0..3 {
            let pa = a["t_world_camera"]["translation"][j].as_f64().unwrap();
            let pb = b["t_world_camera"]["translation"][j].as_f64().unwrap();
            assert!((pa - pb).abs() < 1e-6, "frame {i}: tracked pose differs");
        }
    }
    assert!(seqs[1]["summary"]["ate"]["rmse"].is_f64());
}
