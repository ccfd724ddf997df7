//! arlight-pipeline: the stages of Fig. 2b chained in one process — sensor source → fusion →
//! depth filter → illumination → compositor — passing buffers by value, with no DDS and no
//! serialization.
//! It is the benchmark path and the path for users without ROS; it drives the same stage
//! libraries with the same parameters as the nodes, and pairs their inputs the way the nodes do
//! (so its light estimates equal the graph's frame for frame; `tests/graph_pipeline.rs` holds
//! the two together).
//!
//! - [`config`]: [`PipelineConfig`], every stage's section of one parameter file.
//! - [`pipeline`]: [`Pipeline`], one frame in, every stage's output ([`FrameResult`]) out, or
//!   frames pushed with consecutive ones overlapped.
//! - [`run`]: [`run_source`], a whole source through the pipeline as fast as it computes.
//! - [`bench`]: [`SpanClock`], the paper's Table 1 rows from the stages' `tracing` spans.
//! - [`error`]: [`PipelineError`], which stage failed and why.
pub mod bench;
pub mod config;
pub mod error;
pub mod pipeline;
pub mod run;

pub use bench::{FrameTimes, Row, RowStats, SpanClock};
pub use config::PipelineConfig;
pub use error::PipelineError;
pub use pipeline::{FrameResult, Pipeline, Rejected, StageTimes};
pub use run::{run_source, RunSummary};
