//! `arlight synth`: renders a built-in (or file) scene with the `arlight-synth` path tracer into a
//! TUM RGB-D folder with ground truth (poses, calibration, lights.json, objects.json; with
//! `--ar-objects`, the frames again with the virtual objects made real).
use anyhow::{Context, Result};
use arlight_synth::cache::{cached_sequence, Cached, Sequence};
use arlight_synth::{write_dataset, DatasetOptions, DatasetSummary, DepthNoise, RenderSettings};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct SynthArgs {
    /// Built-in scene (desk, sphere, clutter, desk_dynamic, plant_leaves_view) or a scene .yaml path.
    #[arg(long, default_value = "desk")]
    scene: String,
    /// Lamp placement (left, front_left, front, front_right, right) or `switch` (moves halfway).
    #[arg(long, default_value = "front_left")]
    light: String,
    /// Number of frames (30 Hz stamps).
    #[arg(long, default_value_t = 60)]
    frames: usize,
    /// Depth noise: `none` or `kinect` (the exact depth is then kept in depth_gt/).
    #[arg(long, default_value = "none")]
    noise: DepthNoise,
    /// Seed of the renderer's per-pixel random streams (same seed, same images).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Samples per pixel.
    #[arg(long, default_value_t = RenderSettings::default().spp)]
    spp: u32,
    /// Also render every frame with a compositor config's virtual objects made real, into
    /// rgb_ar/ (the truth `arlight eval --ar` scores AR frames against): `default` for the
    /// compositor's default objects, or a parameter file whose `compositor:` section has them.
    #[arg(long, value_name = "default|FILE")]
    ar_objects: Option<String>,
    /// Write into a folder that is not empty.
    #[arg(long)]
    force: bool,
    /// Output folder (TUM RGB-D layout).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: SynthArgs) -> Result<()> {
    let opts = DatasetOptions {
        scene: args.scene,
        light: args.light,
        frames: args.frames,
        settings: RenderSettings {
            spp: args.spp,
            seed: args.seed,
            noise: args.noise,
            ..RenderSettings::default()
        },
        out: args.out,
        force: args.force,
        ar_objects: match &args.ar_objects {
            Some(spec) => {
                crate::ar_objects::real_objects(&crate::ar_objects::compositor_config(spec)?)?
            }
            None => Vec::new(),
        },
    };
    let summary = render_with_progress(&opts)?;
    say!(
        "wrote {} frames to {} ({:.2} s per frame)",
        summary.frames,
        summary.out.display(),
        summary.seconds_per_frame
    );
    Ok(())
}

/// Writes the dataset `opts` describes with a progress bar.
pub fn render_with_progress(opts: &DatasetOptions) -> Result<DatasetSummary> {
    let bar = progress_bar(opts.frames, &opts.scene, &opts.light)?;
    let summary = write_dataset(opts, |done, _| bar.set_position(done as u64))?;
    bar.finish();
    Ok(summary)
}

/// The demo's cached sequence `seq` under `root`, rendered with a progress bar when absent
/// (used by `demo` and `bench`).
pub fn cached_with_progress(seq: &Sequence, root: &Path) -> Result<Cached> {
    let bar = progress_bar(seq.frames, seq.scene, seq.light)?;
    let cached = cached_sequence(seq, root, |done, _| bar.set_position(done as u64))?;
    if cached.rendered.is_some() {
        bar.finish();
    } else {
        bar.finish_and_clear();
    }
    Ok(cached)
}

fn progress_bar(frames: usize, scene: &str, light: &str) -> Result<ProgressBar> {
    let bar = ProgressBar::new(frames as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames, {elapsed} (eta {eta})")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    bar.set_message(format!("rendering {scene} / {light}"));
    Ok(bar)
}
