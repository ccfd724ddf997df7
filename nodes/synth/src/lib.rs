//! arlight-synth: built-in synthetic RGB-D scenes with ground truth, the project's default input
//! when no sensor exists (issue [synth]). A small path tracer over analytic primitives and one
//! rectangular area lamp, independent of the pipeline's own image-space approximations, held to a
//! Mitsuba 3 rendering of the same scene by its tests. No ROS.
//!
//! - [`scene`]: the YAML scene files (`config/scenes/*.yaml`, embedded) and lamp placements.
//! - [`geometry`]: primitives (plane, yawed box, sphere, cylinder) and exact ray intersection.
//! - [`lamp`]: the area lamp, its placement and the `switch` schedule.
//! - [`trajectory`]: orbit-and-bob and static camera paths, 30 Hz stamps.
//! - [`tracer`]: the path tracer (direct light with soft shadows, diffuse bounces, environment).
//! - [`render`]: one frame: exact z-depth, colour, sRGB, the frame's ground truth.
//! - [`noise`]: Kinect-like depth noise.
//! - [`gbuffer`]: the exact G-buffer of a rendered frame (true depth and normals).
//! - [`truth`]: `lights.json` (true SH at the reference point) and `objects.json`.
//! - [`dataset`]: the TUM-layout writer.
//! - [`cache`]: the demo's renderings, kept under `target/demo-cache/` and rendered when absent.
//! - [`rng`]: the per-pixel counter-based RNG that makes renders deterministic per seed.
pub mod cache;
pub mod dataset;
pub mod error;
pub mod gbuffer;
pub mod geometry;
pub mod lamp;
pub mod noise;
pub mod render;
pub mod rng;
pub mod scene;
pub mod tracer;
pub mod trajectory;
pub mod truth;

pub use dataset::{write_dataset, DatasetOptions, DatasetSummary};
pub use error::SynthError;
pub use noise::DepthNoise;
pub use render::{RenderSettings, RenderedFrame, Renderer};
pub use scene::Scene;
