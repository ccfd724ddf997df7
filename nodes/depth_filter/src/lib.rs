//! arlight-depth-filter: the image-space half of the geometry (paper Section 4, eqs 1–5, Fig. 3;
//! "DynGeo" in Table 1). Fuses the raw sensor depth Dc with the volume's raycast Gv = (Dv, Nv) so
//! that fast-moving geometry comes from the sensor at once and static geometry from the smoother
//! volume, and aligns depth edges to color edges. Produces Gr with a static/dynamic mask. No ROS.
//!
//! - [`filter`]: [`DepthFilter`], the stage (`FilterInput` → Gr), and the static/dynamic mask.
//! - [`merge`]: D′, [`DepthMerge::merge_d1`] (eqs 1–3) and the volume-weight trust term.
//! - [`denoise`]: D″, [`JointBilateralMedian::denoise_d2`] (eq 4) with the 5×5 subsampling.
//! - [`cleanup`]: D‴, [`MedianCleanup::cleanup_d3`] (eq 5).
//! - [`normals`]: Gr's normals, Nv where static, central differences elsewhere.
//! - [`window`]: the window Ωk(p) convention (radius ⌊k/2⌋), the row-parallel driver, scratch.
//! - `lanes` (private): D″'s and D‴'s medians for four pixels at once (sorting networks).
//! - [`median`]: the median (even counts take the mean of the two middle values).
//! - `gpu` (private): the `backend: wgpu` twins of D′, D″, D‴ in `shaders/depth_filter/`, behind
//!   [`DepthFilter`]; bit-identical to the CPU passes.
//! - [`config`]: the `depth_filter` parameter section, the paper's values as defaults.
//! - [`error`]: why a frame was rejected.
//!
//! Intensity Ic is [`arlight_core::image::luma`] of the color image, 0–255, so λI = 7 means what
//! the paper's 8-bit images meant.
pub mod cleanup;
pub mod config;
pub mod denoise;
pub mod error;
pub mod filter;
mod gpu;
mod lanes;
pub mod median;
pub mod merge;
pub mod normals;
pub mod window;

pub use cleanup::MedianCleanup;
pub use config::{
    Backend, CleanupConfig, DenoiseConfig, DepthFilterConfig, InvalidParameter, MergeConfig,
};
pub use denoise::JointBilateralMedian;
pub use error::{FilterError, SetupError};
pub use filter::{classify_sources, DepthFilter, FilterInput};
pub use merge::{trusted_dv, DepthMerge};
pub use window::Scratch;
