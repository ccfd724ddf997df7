//! `arlight record [TOPIC…|--all] -o DIR`: `ros2 bag record` for this project (rosbag2's CLI is
//! not on PyPI). Writes a rosbag2 MCAP bag that ros2 bag, rosbags and Foxglove open.
use anyhow::{Context as _, Result};
use arlight_bag::WriterOptions;
use arlight_ros::bag::recorder::{record, RecordOptions};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Clone, Copy, ValueEnum)]
enum Compression {
    /// Chunks stored as they are (rosbag2's default).
    None,
    /// Chunks compressed with zstd (rosbag2's `zstd_fast` preset).
    Zstd,
}

#[derive(Args)]
pub struct RecordArgs {
    /// Topics to record; subscribed as soon as they have a publisher.
    topics: Vec<String>,
    /// Record every topic on the graph, also those that appear while recording.
    #[arg(short, long, conflicts_with = "topics")]
    all: bool,
    /// With --all, also record hidden topics (a name component starting with `_`).
    #[arg(long, requires = "all")]
    include_hidden: bool,
    /// The bag folder to create (must not exist or be empty); default
    /// `rosbag2_YYYY_MM_DD-HH_MM_SS` (UTC) in the current folder, as rosbag2 names it.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Chunk compression.
    #[arg(long, value_enum, default_value_t = Compression::None)]
    compression: Compression,
    /// Start a new .mcap file when the current one reaches this many bytes (0: never).
    #[arg(short = 'b', long, default_value_t = 0)]
    max_bag_size: u64,
    /// Start a new .mcap file when the current one spans this many seconds (0: never).
    #[arg(short = 'd', long, default_value_t = 0.0)]
    max_bag_duration: f64,
    /// Uncompressed bytes per MCAP chunk.
    #[arg(long, default_value_t = 768 * 1024)]
    chunk_size: u64,
    /// Stop by itself after this many messages (0: until Ctrl-C).
    #[arg(long, default_value_t = 0)]
    max_messages: u64,
    /// `--ros-args …`: remaps, namespace (read by rcl).
    #[arg(long = "ros-args", num_args = 0.., allow_hyphen_values = true)]
    ros_args: Vec<String>,
}

pub fn run(args: RecordArgs) -> Result<()> {
    let output = args.output.clone().unwrap_or_else(|| {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        PathBuf::from(arlight_bag::info::default_bag_name(now))
    });
    let mut options = RecordOptions::new(output.clone());
    options.topics = args.topics;
    options.all = args.all;
    options.include_hidden = args.include_hidden;
    options.writer = WriterOptions {
        zstd: matches!(args.compression, Compression::Zstd),
        chunk_size: args.chunk_size,
        max_file_size: (args.max_bag_size > 0).then_some(args.max_bag_size),
        max_file_duration_ns: (args.max_bag_duration > 0.0)
            .then_some((args.max_bag_duration * 1e9) as u64),
        ..WriterOptions::default()
    };
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} recording {msg} [{elapsed}] (Ctrl-C to stop)")
            .context("progress bar template")?,
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    let started = Instant::now();
    let max = args.max_messages;
    let (metadata, stats) = record(
        options,
        |s| max > 0 && s.received >= max,
        |s| {
            bar.set_message(format!(
                "{} topic(s): {} messages, {}",
                s.topics,
                s.received,
                arlight_bag::info::format_size(s.bytes)
            ))
        },
    )
    .with_context(|| format!("recording into {}", output.display()))?;
    bar.finish_and_clear();
    let secs = started.elapsed().as_secs_f64();
    say_err!(
        "wrote {} of {} received messages ({}, {:.1} MB/s over {:.1} s) on {} topic(s) to {}",
        metadata.message_count,
        stats.received,
        arlight_bag::info::format_size(stats.bytes),
        stats.bytes as f64 / 1e6 / secs.max(1e-9),
        secs,
        metadata.topics_with_message_count.len(),
        output.display()
    );
    Ok(())
}
