//! `arlight run CONFIG`: the one-process mode — every stage of the parameter file in this process
//! through `arlight-pipeline` (no DDS, no serialization), as fast as it computes. Prints a line
//! per frame and the per-stage timings; `--out` keeps the estimated trajectory, the light and the
//! AR frames.
use anyhow::{bail, Context, Result};
use arlight_core::config::ConfigFile;
use arlight_core::pose::{format_tum_trajectory, StampedPose};
use arlight_pipeline::{run_source, Pipeline, PipelineConfig};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct RunArgs {
    /// Parameter file (sections sensor, fusion, depth_filter, illumination, compositor), e.g.
    /// config/synthetic.yaml; the paper's values where it is silent.
    config: PathBuf,
    /// Override a parameter: `--set fusion.volume.resolution=128` (repeatable; YAML values).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Stop after this many frames.
    #[arg(long)]
    frames: Option<usize>,
    /// Write `trajectory.txt` (TUM), `light.jsonl` (one estimate per line) and `ar/<stamp>.png`
    /// (the compositor's AR frames) here.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The parameter file at `path` with each `KEY=VALUE` of `--set` applied.
pub(crate) fn load_with_overrides(path: &Path, set: &[String]) -> Result<ConfigFile> {
    let mut file = ConfigFile::load(path)?;
    for kv in set {
        let (key, value) = kv
            .split_once('=')
            .with_context(|| format!("--set {kv}: expected KEY=VALUE"))?;
        file.set(key, value)?;
    }
    Ok(file)
}

pub fn run(args: RunArgs) -> Result<()> {
    let file = load_with_overrides(&args.config, &args.set)?;
    let config = PipelineConfig::from_file(&file)?;
    let source = arlight_sensor::open_source(&config.sensor)?;
    let total = args.frames.or(source.len_hint());
    let mut pipeline = Pipeline::new(&config)?;
    let bar = total.map_or_else(ProgressBar::new_spinner, |n| ProgressBar::new(n as u64));
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} frames {msg} [{elapsed}]")
            .expect("a valid template"),
    );
    let (mut poses, mut lights) = (Vec::new(), String::new());
    let ar_dir = args.out.as_ref().map(|o| o.join("ar"));
    if let Some(dir) = &ar_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let started = Instant::now();
    let summary = run_source(source, &mut pipeline, args.frames, |r| -> Result<()> {
        let stamp = r.frame.stamp;
        poses.push(StampedPose {
            stamp,
            t_world_camera: r.fusion.t_world_camera,
        });
        let line = match &r.light {
            Ok(l) => {
                lights += &serde_json::to_string(&light_json(l))?;
                lights.push('\n');
                let d = l.dominant_direction_world;
                format!(
                    "light ({:+.3} {:+.3} {:+.3}) confidence {:.2}",
                    d.x, d.y, d.z, l.confidence
                )
            }
            Err(e) => format!("no light estimate: {e}"),
        };
        match (&r.composite, &ar_dir) {
            (Some(Ok(c)), Some(dir)) => {
                let path = dir.join(format!("{stamp:.6}.png"));
                crate::demo::save_png(&c.image, &path)?;
            }
            (Some(Err(e)), _) => bar.suspend(|| say_err!("{stamp:.6}: no AR frame: {e}")),
            _ => {}
        }
        let ms = r.times.total().as_secs_f64() * 1e3;
        bar.suspend(|| say!("{stamp:.6} {:?} {line} ({ms:.0} ms)", r.fusion.status));
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    let n = summary.processed.max(1) as u32;
    let ms = |d: Duration| (d / n).as_secs_f64() * 1e3;
    say!(
        "{} frames in {:.1} s ({} failed, source: {}); mean per frame: fusion {:.1} ms, depth_filter {:.1} ms, illumination {:.1} ms, compositor {:.1} ms",
        summary.processed,
        started.elapsed().as_secs_f64(),
        summary.failed.len(),
        summary.playback,
        ms(summary.times.fusion),
        ms(summary.times.depth_filter),
        ms(summary.times.illumination),
        ms(summary.times.compositor),
    );
    if let Some(out) = args.out {
        std::fs::create_dir_all(&out)
            .with_context(|| format!("cannot create {}", out.display()))?;
        let write = |name: &str, text: &str| {
            let path = out.join(name);
            std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
        };
        write("trajectory.txt", &format_tum_trajectory(&poses))?;
        write("light.jsonl", &lights)?;
        say!(
            "wrote {}/trajectory.txt, light.jsonl and ar/",
            out.display()
        );
    }
    if summary.processed == 0 {
        let first = summary
            .failed
            .first()
            .map_or(String::new(), |(stamp, why)| {
                format!("; first rejected frame {stamp:.6}: {why}")
            });
        bail!(
            "no frame was processed (source: {}{first}); the log above names each skipped file",
            summary.playback
        );
    }
    Ok(())
}

/// One estimate as a JSON object, the fields of arlight_msgs/LightEstimate.
fn light_json(l: &arlight_core::LightEstimate) -> serde_json::Value {
    serde_json::json!({
        "stamp": l.stamp,
        "dominant_direction_world": l.dominant_direction_world.to_array(),
        "dominant_direction_camera": l.dominant_direction_camera.to_array(),
        "sh_coefficients": l.sh_world,
        "ambient_sh_rgb": l.ambient_sh_rgb.to_vec(),
        "intensity": l.intensity,
        "intensity_rgb": l.intensity_rgb,
        "ambient_sh_coefficients": l.ambient_sh_world,
        "residual": l.residual,
        "confidence": l.confidence,
        "sample_count": l.sample_count,
    })
}
