//! The pipeline on the built-in synthetic desk (rendered as it plays, with ground truth): every
//! frame goes through every stage, the tracked poses follow the true ones and the light estimate
//! points near the true lamp — the one-process mode works without ROS or files.
use arlight_core::config::ConfigFile;
use arlight_pipeline::{run_source, Pipeline, PipelineConfig};
use std::path::Path;

const CONFIG: &str = "
sensor:
  source: synthetic
  path: desk
  synthetic: {light: front_left, frames: 6, spp: 4}
fusion:
  volume: {resolution: 128}
";

fn angle_deg(a: glam::Vec3, b: glam::Vec3) -> f32 {
    a.normalize()
        .dot(b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn synthetic_desk_runs_through_every_stage() {
    let file = ConfigFile::parse(CONFIG, Path::new("test.yaml")).unwrap();
    let config = PipelineConfig::from_file(&file).unwrap();
    let source = arlight_sensor::open_source(&config.sensor).unwrap();
    let mut pipeline = Pipeline::new(&config).unwrap();
    let mut results = Vec::new();
    let summary = run_source(source, &mut pipeline, None, |r| {
        results.push(r);
        Ok::<_, ()>(())
    })
    .unwrap();
    assert_eq!(summary.processed, 6);
    assert!(summary.failed.is_empty(), "{:?}", summary.failed);
    assert_eq!(pipeline.frames(), 6);
    for (i, r) in results.iter().enumerate() {
        let truth = r.frame.ground_truth.as_ref().unwrap();
        let error = r
            .fusion
            .t_world_camera
            .translation
            .distance(truth.t_world_camera.translation);
        assert!(error < 0.01, "frame {i}: tracked position {error} m off");
        assert_eq!(
            r.gr.t_world_view, r.fusion.t_world_camera,
            "Gr carries the tracked pose"
        );
        assert!(r.times.total() > std::time::Duration::ZERO);
    }
    let last = results.last().unwrap();
    let estimate = last
        .light
        .as_ref()
        .expect("a light estimate on the last frame");
    let truth = last
        .frame
        .ground_truth
        .as_ref()
        .unwrap()
        .light
        .as_ref()
        .unwrap();
    let error = angle_deg(
        estimate.dominant_direction_world,
        truth.dominant_direction_world,
    );
    assert!(error < 30.0, "light direction {error}° from the true lamp");
    assert!(estimate.confidence > 0.0 && estimate.sample_count > 100);
    // The auxiliary buffers were made on the first frame and used from then on.
    assert!(!results[0].fusion.aux.is_empty());
}

#[test]
fn an_impossible_parameter_names_the_file_and_key() {
    let file = ConfigFile::parse(
        "depth_filter:\n  merge: {k: 0}\n",
        Path::new("config/mine.yaml"),
    )
    .unwrap();
    let e = PipelineConfig::from_file(&file).unwrap_err().to_string();
    assert!(
        e.contains("config/mine.yaml") && e.contains("depth_filter.merge.k"),
        "{e}"
    );
}
