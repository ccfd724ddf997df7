//! arlight-core: the types every stage of the pipeline shares, and nothing that knows about ROS.
//!
//! The pipeline follows Fig. 2b of Gruber, Ventura, Schmalstieg, "Image-Space Illumination for
//! Augmented Reality in Dynamic Environments" (IEEE VR 2015): sensor → fusion (volume V, Gv) →
//! depth filter (D′, D″, D‴ → Gr) → illumination (Rd, Ri, SH light l) → compositor (Id, Ii).
//!
//! - [`camera`]: pinhole intrinsics and the REP 103 optical frame convention.
//! - [`image`]: planar image containers, depth in metres with NaN for "no measurement" (REP 118).
//! - [`gbuffer`]: the geometry buffers Gv, Gr and the auxiliary orthographic buffers.
//! - [`pose`]: SE(3) poses named `t_a_b` (maps points from frame b into frame a) and TUM files.
//! - [`sh`]: the real spherical-harmonics basis (4 bands, 16 coefficients) used end to end.
//! - [`sh_rotation`]: SH coefficients turned into another frame (world → camera, robot).
//! - [`ground_truth`]: the `lights.json` ground-truth light files (Mitsuba and our renderer).
//! - [`light`]: the lighting estimate the illumination stage produces.
//! - [`light_view`]: the estimate shown: the arrow toward the light, its colour, the light frame.
//! - [`config`]: YAML parameter files with errors that name the offending key.
//! - [`stage`]: the typed-inputs → typed-outputs interface every stage library implements.
//! - [`skip`]: how a test without its hardware skips, and fails instead under `CI=true`.
//! - [`yaml_limits`]: size and nesting bounds checked before YAML is parsed.
pub mod camera;
pub mod config;
pub mod frames;
pub mod gbuffer;
pub mod ground_truth;
pub mod image;
pub mod light;
pub mod light_view;
pub mod pose;
pub mod sh;
pub mod sh_rotation;
pub mod shading_input;
pub mod skip;
pub mod stage;
pub mod stamp;
pub mod test_data;
pub mod yaml_limits;

pub use camera::Intrinsics;
pub use gbuffer::{GBuffer, PixelSource, Projection};
pub use image::{ColorImage, DepthImage, Image};
pub use light::{LightEstimate, LightValidity};
pub use pose::Se3;
pub use stage::Stage;
pub use stamp::Stamp;
