//! `arlight bag info|reindex DIR`: what `ros2 bag info` prints, and `ros2 bag reindex` (which
//! also repairs the files of a killed recorder).
use anyhow::{Context as _, Result};
use arlight_bag::{info::format_info, reindex, BagReader};
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Args)]
pub struct BagArgs {
    #[command(subcommand)]
    verb: Verb,
}

#[derive(Subcommand)]
enum Verb {
    /// Files, size, duration, start and end, and per topic its type and message count.
    Info {
        /// The bag folder.
        bag: PathBuf,
    },
    /// Rebuild metadata.yaml from the .mcap files; files cut short are repaired (the original
    /// is kept as `.damaged`).
    Reindex {
        /// The bag folder.
        bag: PathBuf,
    },
}

pub fn run(args: BagArgs) -> Result<()> {
    match args.verb {
        Verb::Info { bag } => {
            // Opening checks every file is there and complete, so a damaged bag is reported
            // here rather than half-way through a replay.
            let reader = BagReader::open(&bag)?;
            let _ = crate::out::stdout(format_args!("{}", format_info(reader.metadata(), &bag)));
        }
        Verb::Reindex { bag } => {
            let report = reindex(&bag).with_context(|| format!("reindexing {}", bag.display()))?;
            for (path, recovered, reason) in &report.repaired {
                say_err!(
                    "repaired {} ({reason}): {recovered} messages recovered, original kept as {}.damaged",
                    path.display(),
                    path.display()
                );
            }
            say_err!(
                "wrote {}: {} messages on {} topic(s) in {} file(s)",
                bag.join("metadata.yaml").display(),
                report.metadata.message_count,
                report.metadata.topics_with_message_count.len(),
                report.metadata.files.len()
            );
        }
    }
    Ok(())
}
