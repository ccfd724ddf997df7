//! `arlight replay DIR`: `ros2 bag play` for this project. Publishes the recorded bytes, so
//! header stamps are the recorded ones; the timing follows the recorded receive times.
use anyhow::{bail, Context as _, Result};
use arlight_ros::bag::replayer::{replay, ReplayOptions};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Args)]
pub struct ReplayArgs {
    /// The bag folder (with metadata.yaml).
    bag: PathBuf,
    /// Speed factor (2 = twice as fast); 0 publishes as fast as subscribers take the messages.
    #[arg(short, long, default_value_t = 1.0)]
    rate: f64,
    /// Play again from the start after the end, until Ctrl-C.
    #[arg(short = 'l', long = "loop")]
    repeat: bool,
    /// Only these topics.
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
    /// Publish a recorded topic under another name: `--remap /from:=/to` (repeatable).
    #[arg(long, value_parser = parse_remap)]
    remap: Vec<(String, String)>,
    /// Skip this many seconds at the start of the bag.
    #[arg(long, default_value_t = 0.0)]
    start_offset: f64,
    /// Hold the first message until every replayed topic has this many subscribers.
    #[arg(long, default_value_t = 0)]
    wait_for_subscribers: usize,
    /// Seconds the publishers stay up after the last message so reliable subscribers get it
    /// (more when much data was published fast: see docs/bags.md, "Player").
    #[arg(long, default_value_t = 1.0)]
    linger: f64,
    /// `--ros-args …`: remaps, namespace (read by rcl).
    #[arg(long = "ros-args", num_args = 0.., allow_hyphen_values = true)]
    ros_args: Vec<String>,
}

fn parse_remap(s: &str) -> Result<(String, String), String> {
    match s.split_once(":=") {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a.into(), b.into())),
        _ => Err(format!(
            "`{s}` is not a remap: write FROM:=TO, e.g. /camera/image:=/image"
        )),
    }
}

pub fn run(args: ReplayArgs) -> Result<()> {
    if !(args.linger >= 0.0 && args.linger.is_finite()) {
        bail!("--linger {}: give seconds >= 0", args.linger);
    }
    if args.start_offset < 0.0 {
        bail!("--start-offset {}: give seconds >= 0", args.start_offset);
    }
    let mut options = ReplayOptions::new(args.bag.clone());
    options.rate = args.rate;
    options.repeat = args.repeat;
    options.topics = args.topics;
    options.remaps = args.remap;
    options.start_offset = args.start_offset;
    options.wait_for_subscribers = args.wait_for_subscribers;
    options.linger = std::time::Duration::from_secs_f64(args.linger);
    let bar = ProgressBar::hidden();
    let mut started = false;
    let stats = replay(options, |s| {
        if !started {
            // Created on the first message, so waiting for subscribers shows no frozen bar.
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.set_length(s.per_pass);
            if let Ok(style) = ProgressStyle::with_template(
                "replaying [{bar:40}] {pos}/{len} messages, {elapsed} (eta {eta})",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            started = true;
        }
        bar.set_position(s.published - s.passes * s.per_pass);
    })
    .with_context(|| format!("replaying {}", args.bag.display()))?;
    bar.finish_and_clear();
    say_err!(
        "published {} messages ({} full pass(es)) from {}",
        stats.published,
        stats.passes,
        args.bag.display()
    );
    Ok(())
}
