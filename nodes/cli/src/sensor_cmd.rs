//! `arlight sensor record-oni`: writes a TUM RGB-D folder (or a synthetic scene) as an .oni
//! recording, so a dataset plays through OpenNI2's file driver like a device recording, and so
//! users can make .oni files without a device.
use anyhow::{bail, Context, Result};
use arlight_sensor::oni::record;
use arlight_sensor::{
    open_source, ColorCodec, DepthCodec, OniWriterOptions, SensorConfig, SourceKind,
};
use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Args)]
pub struct SensorArgs {
    #[command(subcommand)]
    command: SensorCommand,
}

#[derive(Subcommand)]
enum SensorCommand {
    /// Write a TUM folder or a synthetic scene as an .oni recording (depth in 1 mm steps).
    RecordOni(RecordOniArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum DepthArg {
    /// Raw 16-bit millimetres.
    None,
    /// OpenNI's lossless 16zT (what its recorder writes), about 4× smaller on real depth.
    #[value(name = "16zt")]
    Z16t,
}

#[derive(Args)]
struct RecordOniArgs {
    /// The TUM folder (or, with `--source synthetic`, the scene name).
    input: PathBuf,
    /// Output .oni file.
    #[arg(long)]
    out: PathBuf,
    /// What `input` is: `tum` or `synthetic`.
    #[arg(long, default_value = "tum")]
    source: String,
    /// Depth codec.
    #[arg(long, value_enum, default_value = "16zt")]
    depth: DepthArg,
    /// Store color as JPEG of this quality (1–100) instead of raw RGB.
    #[arg(long)]
    jpeg: Option<u8>,
    /// Frame rate written into the video mode (playback follows the stamps).
    #[arg(long, default_value_t = 30)]
    fps: u32,
}

pub fn run(args: SensorArgs) -> Result<()> {
    let SensorCommand::RecordOni(args) = args.command;
    let source = match args.source.as_str() {
        "tum" => SourceKind::Tum,
        "synthetic" => SourceKind::Synthetic,
        other => bail!("--source {other}: record-oni reads `tum` folders or `synthetic` scenes"),
    };
    if args.jpeg.is_some_and(|q| !(1..=100).contains(&q)) {
        bail!("--jpeg must be a quality from 1 to 100");
    }
    let cfg = SensorConfig {
        source,
        path: Some(args.input.clone()),
        ..Default::default()
    };
    let mut input =
        open_source(&cfg).with_context(|| format!("cannot open {}", args.input.display()))?;
    let options = OniWriterOptions {
        fps: args.fps,
        depth_codec: match args.depth {
            DepthArg::None => DepthCodec::Uncompressed,
            DepthArg::Z16t => DepthCodec::Z16T,
        },
        color_codec: args.jpeg.map_or(ColorCodec::Uncompressed, ColorCodec::Jpeg),
    };
    let frames = record(input.as_mut(), &args.out, options)?;
    let bytes = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    say!(
        "{}: {frames} frames, {:.1} MB",
        args.out.display(),
        bytes as f64 / 1e6
    );
    Ok(())
}
