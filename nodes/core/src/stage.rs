//! The interface every stage library implements: typed inputs → typed outputs, no I/O, no ROS.
//! The ROS node runner (arlight-ros) and the one-process pipeline both drive stages through it, so
//! a stage behaves the same in the graph and without DDS, and a user can swap in their own.

/// One stage of the pipeline (Fig. 2b of the paper).
pub trait Stage {
    /// What the stage consumes per frame (e.g. Dc + Gv for the depth filter).
    type Input;
    /// What it produces per frame (e.g. Gr).
    type Output;
    /// Why a frame could not be processed. The caller logs it and keeps serving.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The stage's name, as used for its node, config section and log spans.
    fn name(&self) -> &'static str;

    /// Processes one frame. A stage may keep state across frames (the volume V, temporal
    /// filtering of l), so this takes `&mut self`.
    fn process(&mut self, input: Self::Input) -> Result<Self::Output, Self::Error>;
}
