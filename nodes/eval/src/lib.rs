//! arlight-eval: the evaluation of the paper's Section 6.2 — how far the estimated dominant light
//! is from the true one (Fig. 8), how well the camera is tracked (TUM's ATE and RPE, computed as
//! `evo` computes them), and whether the depth filter improves on the sensor. No ROS: the runner in
//! the `arlight` program feeds it records, this crate measures, summarises and draws.
//!
//! - [`ar`]: an AR frame against the truth of inserting its objects, per region.
//! - [`metrics`]: angle between directions, timestamp association, Umeyama alignment, ATE, RPE.
//! - [`depth`]: depth error of Gr and Dc against the noiseless depth.
//! - [`records`]: the per-frame record and the results.json layout.
//! - [`summary`]: per-sequence statistics, re-convergence after a lamp switch.
//! - [`plots`]: box plots, error over time, environment pictures, trajectory (plotters → PNG).
//! - [`report`]: writes results.json, trajectory files, the pictures and report.md.
pub mod ar;
pub mod depth;
pub mod metrics;
pub mod plots;
pub mod records;
pub mod report;
pub mod summary;

pub use records::{
    FrameRecord, LightRecord, NotProcessed, PoseRecord, ResultsFile, SequenceResult,
};
pub use summary::{summarise, SequenceSummary};
