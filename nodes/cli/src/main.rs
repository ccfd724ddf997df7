//! `arlight`: one program for every node and tool, so a user needs one binary on PATH and the
//! launcher can start any stage as `arlight node <stage>`. Each subcommand lives in its own module.
#[macro_use]
mod out;
mod ament_cmd;
mod ar_objects;
mod bag_cmd;
mod bench_cmd;
mod bench_graph;
mod bench_peer;
mod config_cmd;
mod container_cmd;
mod demo;
mod eval_cmd;
mod launch;
mod node_cmd;
mod record_cmd;
mod replay_cmd;
mod results_doc;
mod run_cmd;
mod sensor_cmd;
mod synth_cmd;
mod topic_cmd;

use clap::{Parser, Subcommand};

/// Frame-sized buffers from the heap, not from mmap: every frame allocates and frees a few
/// dozen 1–4 MB images, which glibc by default maps for each allocation, unmaps when freed and
/// faults in again page by page on the next frame — a few percent of a frame's CPU time spent
/// in the kernel. Above the threshold (64 MiB: the volume's planes) allocations are still
/// mapped; freed heap memory is trimmed only past 256 MiB.
fn keep_frame_buffers() {
    #[cfg(target_env = "gnu")]
    // SAFETY: mallopt only changes glibc's allocation policy; called first in main, before
    // any thread exists. A refused option leaves the default policy.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
}

#[derive(Parser)]
#[command(
    name = "arlight",
    version,
    about = "Image-space illumination for AR from one RGB-D sensor (Gruber et al., IEEE VR 2015)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Install arlight as the ament package `arlight` (lib/arlight/<exec>, share/arlight/launch)
    /// so `ros2 run` and `ros2 launch` find its executables.
    AmentInstall(ament_cmd::AmentArgs),
    /// Inspect a rosbag2 bag folder (info) or rebuild its metadata.yaml (reindex).
    Bag(bag_cmd::BagArgs),
    /// Time the demo's sequence through the one-process pipeline as the paper's Table 1.
    Bench(bench_cmd::BenchArgs),
    /// Host several stage nodes in one process (a composable-node container).
    Container(container_cmd::ContainerArgs),
    /// Check a parameter file: every section and key, with the paper's defaults filled in.
    Config(config_cmd::ConfigArgs),
    /// The demo: render the default synthetic sequence, run the graph, write pictures and a report.
    Demo(demo::DemoArgs),
    /// Evaluate: datasets or the generated suite against ground truth, or ATE/RPE of two TUM files.
    Eval(eval_cmd::EvalArgs),
    /// Run a launch file (launch/*.launch.yaml): every node its own process; Ctrl-C stops all.
    Launch(launch::LaunchArgs),
    /// Run one stage of the pipeline as a ROS 2 node.
    Node(node_cmd::NodeArgs),
    /// One-process mode: every stage of a parameter file in this process, no DDS.
    Run(run_cmd::RunArgs),
    /// Record topics into a rosbag2 bag (MCAP), like `ros2 bag record`.
    Record(record_cmd::RecordArgs),
    /// Publish a recorded bag with its original timing, like `ros2 bag play`.
    Replay(replay_cmd::ReplayArgs),
    /// Sensor tools: `record-oni` writes a TUM folder or synthetic scene as an .oni recording.
    Sensor(sensor_cmd::SensorArgs),
    /// Render a synthetic RGB-D scene with ground truth into a TUM folder.
    Synth(synth_cmd::SynthArgs),
    /// Inspect live ROS topics (ros2cli is not on PyPI): list them or print their messages.
    Topic(topic_cmd::TopicArgs),
}

fn main() -> std::process::ExitCode {
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    use tracing_subscriber::Layer;
    keep_frame_buffers();
    let cli = Cli::parse();
    // The bench's timer sees every span of arlight's crates, whatever ARLIGHT_LOG prints.
    let clock = matches!(cli.command, Command::Bench(_)).then(arlight_pipeline::SpanClock::new);
    tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                // Colour codes only for a person at a terminal, not in logs or a launcher's pipes.
                .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
                .with_filter(
                    tracing_subscriber::EnvFilter::try_from_env("ARLIGHT_LOG")
                        .unwrap_or_else(|_| "info".into()),
                ),
        )
        .with(clock.clone().map(|c| {
            c.with_filter(tracing_subscriber::filter::filter_fn(|m| {
                m.is_span() && m.target().starts_with("arlight")
            }))
        }))
        .init();
    let result = match cli.command {
        Command::AmentInstall(args) => ament_cmd::run(args),
        Command::Bag(args) => bag_cmd::run(args),
        Command::Bench(args) => bench_cmd::run(args, clock.unwrap_or_default()),
        Command::Config(args) => config_cmd::run(args),
        Command::Container(args) => container_cmd::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Eval(args) => eval_cmd::run(args),
        Command::Launch(args) => launch::run(args),
        Command::Node(args) => node_cmd::run(args),
        Command::Run(args) => run_cmd::run(args),
        Command::Record(args) => record_cmd::run(args),
        Command::Replay(args) => replay_cmd::run(args),
        Command::Sensor(args) => sensor_cmd::run(args),
        Command::Synth(args) => synth_cmd::run(args),
        Command::Topic(args) => topic_cmd::run(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            say_err!("arlight: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    /// clap's own consistency check of every subcommand (no two options share a short flag, …),
    /// which release builds skip at run time.
    #[test]
    fn command_line_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
