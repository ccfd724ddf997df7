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
    /// Longest wait (s) after the last message for every reliable subscriber to acknowledge
    /// all of it; the replay ends as soon as they have, and fails naming any topic they had not.
    #[arg(long, alias = "linger", default_value_t = 10.0)]
    ack_timeout: f64,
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
    if !(args.ack_timeout >= 0.0 && args.ack_timeout.is_finite()) {
        bail!("--ack-timeout {}: give seconds >= 0", args.ack_timeout);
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
    options.ack_timeout = std::time::Duration::from_secs_f64(args.ack_timeout);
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
    if !stats.unacknowledged.is_empty() {
        let topics: Vec<String> = stats
            .unacknowledged
            .iter()
            .map(|u| format!("{} ({} published; {})", u.topic, u.published, u.reason))
            .collect();
        bail!(
            "the subscribers of {} did not acknowledge every message, so the last ones may be \
             lost to them: give a subscriber that is slower than the replay more time with \
             --ack-timeout S, or replay at a rate > 0",
            topics.join(", ")
        );
    }
    Ok(())
}
