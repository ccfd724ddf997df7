//! The report through the public interface: two sequences (one with ground truth, one without)
//! produce a report naming both with no NaN, a results.json that reads back, TUM trajectories that
//! parse, and valid, non-blank PNGs.
use arlight_core::pose::read_tum_trajectory;
use arlight_core::{LightEstimate, Se3, Stamp};
use arlight_eval::ar::ArScores;
use arlight_eval::records::{DepthErrors, SCHEMA_VERSION};
use arlight_eval::{
    report, summarise, FrameRecord, LightRecord, PoseRecord, ResultsFile, SequenceResult,
};
use glam::{DQuat, DVec3, Vec3};

fn light(d: Vec3) -> LightRecord {
    let mut l = LightEstimate {
        dominant_direction_world: d.normalize(),
        dominant_direction_camera: d.normalize(),
        intensity: 2.0,
        confidence: 0.8,
        ..Default::default()
    };
    // A light brighter toward d: band 0 plus band 1 along d (sh order y, z, x in band 1).
    l.sh_world[0] = 1.0;
    l.sh_world[1] = 0.5 * d.y;
    l.sh_world[2] = 0.5 * d.z;
    l.sh_world[3] = 0.5 * d.x;
    LightRecord::from(&l)
}

fn sequence(name: &str, with_truth: bool, n: usize) -> SequenceResult {
    let mut frames: Vec<FrameRecord> = (0..n)
        .map(|i| {
            let a = i as f64 * 0.05;
            let truth = Se3::new(
                DQuat::from_rotation_z(a),
                DVec3::new(a.cos(), a.sin(), 0.1 * a),
            );
            let est = Se3::new(
                truth.rotation,
                truth.translation + DVec3::new(0.002 * (i % 3) as f64, 0.0, 0.0),
            );
            let true_dir = if i < n / 2 {
                Vec3::new(1.0, 0.2, 0.8)
            } else {
                Vec3::new(-0.5, 1.0, 0.6)
            };
            let est_dir = Vec3::new(1.0, 0.1 + 0.02 * i as f32, 0.9);
            FrameRecord {
                index: i,
                stamp: Stamp::from_secs_f64(1000.0 + i as f64 / 30.0),
                t_world_camera: est.into(),
                tracking: "tracking".into(),
                estimate: Some(light(est_dir)),
                no_estimate: None,
                true_pose: with_truth.then(|| PoseRecord::from(truth)),
                true_light: with_truth.then(|| light(true_dir)),
                angle_error_deg: with_truth
                    .then(|| arlight_eval::metrics::angle_deg(est_dir, true_dir)),
                position_error_m: None,
                depth: with_truth.then_some(DepthErrors {
                    gr_mean_abs_m: Some(0.004),
                    dc_mean_abs_m: Some(0.008),
                    gr_common_mean_abs_m: Some(0.003),
                    dc_common_mean_abs_m: Some(0.006),
                }),
                // Every other frame of the sequence with truth has an AR check.
                ar: (with_truth && i % 2 == 0).then_some(ArScores {
                    object_pixels: 900,
                    effect_pixels: 400,
                    object: 6.0 + i as f32,
                    object_bias: -(i as f32),
                    effect: 10.0,
                    no_shadow: 40.0,
                    outside_mean: 0.01,
                    outside_max: 1.0 + i as f32,
                }),
                // Under the true light: every fourth frame, half the effect error.
                ar_true_light: (with_truth && i % 4 == 0).then_some(ArScores {
                    object_pixels: 900,
                    effect_pixels: 400,
                    object: 4.0,
                    object_bias: 1.0,
                    effect: 5.0,
                    no_shadow: 40.0,
                    outside_mean: 0.01,
                    outside_max: 1.0,
                }),
                // Through the paper's path: every AR frame, an effect no nearer than no shadow
                // and an object error that grows with the frame.
                ar_paper: (with_truth && i % 2 == 0).then_some(ArScores {
                    object_pixels: 900,
                    effect_pixels: 400,
                    object: 20.0 + i as f32,
                    object_bias: 0.0,
                    effect: 36.0,
                    no_shadow: 40.0,
                    outside_mean: 0.01,
                    outside_max: 2.0,
                }),
                // Pasted: every AR frame, a brighter object and the effect left undone.
                ar_pasted: (with_truth && i % 2 == 0).then_some(ArScores {
                    object_pixels: 900,
                    effect_pixels: 400,
                    object: 30.0,
                    object_bias: 25.0,
                    effect: 40.0,
                    no_shadow: 40.0,
                    outside_mean: 0.0,
                    outside_max: 0.0,
                }),
            }
        })
        .collect();
    let summary = summarise(&mut frames);
    SequenceResult {
        name: name.into(),
        path: format!("/data/{name}"),
        scene: with_truth.then(|| "desk".into()),
        lamp: with_truth.then(|| "switch".into()),
        summary,
        frames,
        not_processed: Default::default(),
    }
}

#[test]
fn report_names_every_sequence_and_writes_valid_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let results = ResultsFile {
        schema_version: SCHEMA_VERSION,
        mode: "fast".into(),
        sequences: vec![
            sequence("desk_switch", true, 20),
            sequence("no truth here", false, 8),
        ],
    };
    let s = &results.sequences[0].summary;
    assert_eq!(s.depth_ratio_gr_dc, Some(0.5));
    assert!(s.switch_stamp.is_some());
    assert!(results.sequences[1].summary.ate.is_none());
    // AR: frames 0, 2, …, 18 have scores; objects 6, 8, …, 24 average 15.
    let ar = s.ar.expect("AR summary");
    assert_eq!(ar.frames, 10);
    assert!((ar.object - 15.0).abs() < 1e-9 && (ar.effect_ratio - 0.25).abs() < 1e-9);
    // Biases 0, −2, …, −18 average −9.
    assert!((ar.object_bias + 9.0).abs() < 1e-9);
    assert_eq!(ar.outside_max, 19.0);
    assert!(results.sequences[1].summary.ar.is_none());
    let truth = s.ar_true_light.expect("AR summary under the true light");
    assert_eq!(truth.frames, 5);
    assert!((truth.effect_ratio - 0.125).abs() < 1e-9);
    // The paper's path: objects 20, 22, …, 38 average 29; effect 36 of no shadow's 40.
    let paper = s.ar_paper.expect("AR summary of the paper's path");
    assert_eq!(paper.frames, 10);
    assert!((paper.object - 29.0).abs() < 1e-9 && (paper.effect_ratio - 0.9).abs() < 1e-9);
    assert!(results.sequences[1].summary.ar_paper.is_none());
    let pasted = s.ar_pasted.expect("AR summary of the pasted objects");
    assert_eq!((pasted.frames, pasted.effect_ratio), (10, 1.0));

    let mut results = results;
    results.sequences[1].not_processed = arlight_eval::NotProcessed {
        unreadable: [("corrupt_image".to_string(), 2)].into(),
        rejected: vec![(
            Stamp::from_secs_f64(1.5),
            "fusion: depth has no valid pixel".into(),
        )],
    };
    let written = report::write_all(dir.path(), &results).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for seq in &results.sequences {
        assert!(
            md.contains(&format!("## {}", seq.name)),
            "report lacks {}",
            seq.name
        );
    }
    assert!(
        !md.contains("NaN") && !md.to_lowercase().contains(" nan "),
        "NaN in report"
    );
    // Frames without a record are named in the sequence's section, not left out quietly.
    assert!(
        md.contains("Not processed: 3 frames: unreadable (corrupt_image 2), rejected by a stage 1 (first: 1.500000: fusion: depth has no valid pixel)."),
        "{md}"
    );
    assert_eq!(md.matches("Not processed:").count(), 1, "{md}");
    let back: ResultsFile =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("results.json")).unwrap())
            .unwrap();
    assert_eq!(back.sequences[1].not_processed.count(), 3);
    let ar_row =
        "| desk_switch | 10 | 15.0 (-9.0) | 10.0 | 40.0 | 0.25 | 0.010 / 19 | 4.0 (+1.0) | 0.12 | 29.0 | 0.90 | 30.0 (+25.0) |";
    assert!(md.contains(ar_row), "{md}");
    assert!(
        md.contains(
            "| true light: effect / no shadow | paper: object | paper: effect / no shadow | pasted: object |\n"
        ),
        "{md}"
    );
    assert!(!md.contains("| no truth here | 0 |"), "{md}");

    let back: ResultsFile =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("results.json")).unwrap())
            .unwrap();
    assert_eq!(back.sequences.len(), 2);
    assert_eq!(back.sequences[0].frames.len(), 20);
    assert_eq!(back.sequences[0].summary.ar_paper, Some(paper));
    assert_eq!(back.sequences[0].summary.ar_pasted, Some(pasted));
    assert_eq!(back.sequences[0].frames[2].ar_paper.unwrap().object, 22.0);
    assert!(back.sequences[0].frames[5].position_error_m.is_some());

    let traj = read_tum_trajectory(&dir.path().join("no_truth_here/trajectory.txt")).unwrap();
    assert_eq!(traj.len(), 8);

    let pngs: Vec<_> = written
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    // boxplot + (error, environment, trajectory) for the first + (environment, trajectory).
    assert_eq!(pngs.len(), 6, "{pngs:?}");
    for p in pngs {
        let img = image::open(p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
            .to_rgb8();
        assert!(img.width() >= 300 && img.height() >= 300, "{}", p.display());
        let non_white = img.pixels().filter(|px| px.0 != [255, 255, 255]).count();
        assert!(non_white > 1000, "{} is nearly blank", p.display());
        // Text was drawn: some pure black-ish pixels exist (axis labels, captions).
        assert!(
            img.pixels().any(|px| px.0.iter().all(|&c| c < 60)),
            "{}",
            p.display()
        );
    }
}
