//! The runner: each sequence through the one-process pipeline (arlight-pipeline, the same stage
//! libraries and parameters as the ROS nodes), one [`FrameRecord`] per frame with the truths the
//! folder has — groundtruth.txt (pose), lights.json (light), and the noiseless depth (depth_gt/,
//! or depth/ itself when calibration.yaml says `depth_noise: none`) — or, for a bag, the
//! `ground_truth/*` topics it recorded.
use super::ar_frames::ArFrames;
use anyhow::{bail, Context, Result};
use arlight_core::config::ConfigFile;
use arlight_core::{DepthImage, Stamp};
use arlight_eval::depth::depth_errors;
use arlight_eval::metrics::angle_deg;
use arlight_eval::records::SCHEMA_VERSION;
use arlight_eval::report::folder_name;
use arlight_eval::{
    summarise, FrameRecord, LightRecord, NotProcessed, ResultsFile, SequenceResult,
};
use arlight_pipeline::{run_source, FrameResult, Pipeline, PipelineConfig};
use arlight_sensor::tum::decode::read_depth;
use arlight_sensor::TumSource;
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One sequence to evaluate: a TUM-layout folder, with scene and lamp when known (Fig. 8 groups
/// its boxes by them).
#[derive(Debug, Clone)]
pub struct Sequence {
    pub name: String,
    pub path: PathBuf,
    pub scene: Option<String>,
    pub lamp: Option<String>,
}

impl Sequence {
    /// A dataset folder named by its last path component.
    pub fn folder(path: &Path) -> Self {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        Self {
            name,
            path: path.to_owned(),
            scene: None,
            lamp: None,
        }
    }
}

/// The pipeline's parameters: `path` when given, else every stage's paper defaults.
pub fn load_config(path: Option<&Path>) -> Result<PipelineConfig> {
    match path {
        Some(p) => {
            let file = ConfigFile::load(p)?;
            Ok(PipelineConfig::from_file(&file)?)
        }
        None => Ok(PipelineConfig::default()),
    }
}

/// Where the noiseless depth of each depth stamp is: depth_gt/<same file name> when the folder has
/// that directory, depth/ itself when calibration.yaml declares `depth_noise: none`, else nothing.
fn noiseless_depth_files(source: &TumSource) -> HashMap<Stamp, PathBuf> {
    let folder = source.folder();
    let has_gt = folder.join("depth_gt").is_dir();
    let noiseless = std::fs::read_to_string(folder.join("calibration.yaml"))
        .map(|t| {
            t.lines()
                .any(|l| l.split('#').next().unwrap_or("").trim() == "depth_noise: none")
        })
        .unwrap_or(false);
    source
        .pairs()
        .iter()
        .filter_map(|p| {
            let file = folder.join(&p.depth.file);
            let path = if has_gt {
                folder.join("depth_gt").join(file.file_name()?)
            } else if noiseless {
                file
            } else {
                return None;
            };
            path.is_file().then_some((p.depth.stamp, path))
        })
        .collect()
}

/// One frame's record from everything the pipeline made of it.
fn record(index: usize, r: &FrameResult, truth_depth: Option<&DepthImage>) -> FrameRecord {
    let truth = r.frame.ground_truth.as_ref();
    let true_light = truth.and_then(|g| g.light.as_ref());
    let estimate = r.light.as_ref().ok();
    let angle = estimate
        .zip(true_light)
        .map(|(e, t)| angle_deg(e.dominant_direction_world, t.dominant_direction_world));
    FrameRecord {
        index,
        stamp: r.frame.stamp,
        t_world_camera: r.fusion.t_world_camera.into(),
        tracking: format!("{:?}", r.fusion.status).to_lowercase(),
        estimate: estimate.map(LightRecord::from),
        no_estimate: r.light.as_ref().err().cloned(),
        true_pose: truth.map(|g| g.t_world_camera.into()),
        true_light: true_light.map(LightRecord::from),
        angle_error_deg: angle.filter(|a| a.is_finite()),
        position_error_m: None,
        depth: truth_depth.map(|t| depth_errors(&r.gr.depth, &r.frame.depth, t)),
        ar: None,
        ar_true_light: None,
        ar_paper: None,
        ar_pasted: None,
    }
}

/// Runs one sequence (at most `max_frames` frames) and summarises it. With `ar` (the output
/// folder), the compositor runs too and each AR frame is checked against the dataset's truth of
/// inserting the config's virtual objects ([`ArFrames`]; pictures in `DIR/<sequence>/ar/`).
pub fn evaluate_sequence(
    seq: &Sequence,
    config: &PipelineConfig,
    max_frames: Option<usize>,
    ar: Option<&Path>,
) -> Result<SequenceResult> {
    if super::bag::is_bag(&seq.path) {
        if ar.is_some() {
            bail!(
                "{}: the AR check needs a dataset folder with rgb_ar/, not a bag",
                seq.path.display()
            );
        }
        return evaluate_bag(seq, config, max_frames);
    }
    let ar_frames = ar
        .map(|dir| ArFrames::open(&seq.path, dir.join(folder_name(&seq.name)), config))
        .transpose()?;
    let source = TumSource::open(&seq.path, &config.sensor.tum_options())
        .with_context(|| format!("opening dataset {}", seq.path.display()))?;
    let gt_depth = noiseless_depth_files(&source);
    let depth_scale = source.camera().depth_scale;
    let total = max_frames.map_or(source.pairs().len(), |m| m.min(source.pairs().len()));
    let mut pipeline = Pipeline::new(config)?;
    if ar.is_none() {
        pipeline = pipeline.without_compositor();
    }
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} frames, {elapsed}")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    bar.set_message(format!("evaluating {}", seq.name));
    let mut frames = Vec::new();
    let summary = run_source(
        Box::new(source),
        &mut pipeline,
        max_frames,
        |r| -> Result<()> {
            let truth = match gt_depth.get(&r.frame.stamp) {
                Some(p) => Some(read_depth(p, depth_scale)?),
                None => None,
            };
            let mut rec = record(frames.len(), &r, truth.as_ref());
            // No composite before the first estimate.
            if let (Some(check), Some(Ok(c))) = (&ar_frames, &r.composite) {
                check.score(&mut rec, &r, c)?;
            }
            frames.push(rec);
            bar.inc(1);
            Ok(())
        },
    )?;
    bar.finish_and_clear();
    for (stamp, why) in &summary.failed {
        say_err!("{}: frame {stamp:.6} not processed: {why}", seq.name);
    }
    let not_processed = NotProcessed {
        unreadable: summary
            .playback
            .skipped
            .iter()
            .map(|(k, n)| (k.to_string(), *n))
            .collect(),
        rejected: summary.failed,
    };
    let summary = summarise(&mut frames);
    Ok(SequenceResult {
        name: seq.name.clone(),
        path: seq.path.display().to_string(),
        scene: seq.scene.clone(),
        lamp: seq.lamp.clone(),
        summary,
        frames,
        not_processed,
    })
}

/// A bag's frames through a fresh pipeline (no noiseless depth: bags do not carry it).
fn evaluate_bag(
    seq: &Sequence,
    config: &PipelineConfig,
    max_frames: Option<usize>,
) -> Result<SequenceResult> {
    let (intrinsics, mut frames) = super::bag::read_frames(&seq.path)?;
    frames.truncate(max_frames.unwrap_or(usize::MAX));
    let mut pipeline = Pipeline::new(config)?.without_compositor();
    let mut records = Vec::with_capacity(frames.len());
    let mut not_processed = NotProcessed::default();
    for frame in frames {
        let stamp = frame.stamp;
        match pipeline.process(frame, intrinsics) {
            Ok(r) => records.push(record(records.len(), &r, None)),
            Err(e) => {
                say_err!("{}: frame {stamp:.6} not processed: {e}", seq.name);
                not_processed.rejected.push((stamp, e.to_string()));
            }
        }
    }
    let summary = summarise(&mut records);
    Ok(SequenceResult {
        name: seq.name.clone(),
        path: seq.path.display().to_string(),
        scene: seq.scene.clone(),
        lamp: seq.lamp.clone(),
        summary,
        frames: records,
        not_processed,
    })
}

/// Every sequence, in order.
pub fn evaluate(
    sequences: &[Sequence],
    config: &PipelineConfig,
    max_frames: Option<usize>,
    mode: &str,
    ar: Option<&Path>,
) -> Result<ResultsFile> {
    let mut out = Vec::with_capacity(sequences.len());
    for seq in sequences {
        let result = evaluate_sequence(seq, config, max_frames, ar)?;
        let s = &result.summary;
        say_err!(
            "{}: {} frames, angle median {} / p90 {} °, ATE RMSE {} mm",
            result.name,
            s.frames,
            arlight_eval::report::fmt(s.angle_median_deg, 1),
            arlight_eval::report::fmt(s.angle_p90_deg, 1),
            arlight_eval::report::fmt(s.ate.map(|a| a.rmse * 1000.0), 1),
        );
        if result.not_processed.count() > 0 {
            say_err!(
                "{}: not processed: {}",
                result.name,
                result.not_processed.describe()
            );
        }
        out.push(result);
    }
    Ok(ResultsFile {
        schema_version: SCHEMA_VERSION,
        mode: mode.into(),
        sequences: out,
    })
}
