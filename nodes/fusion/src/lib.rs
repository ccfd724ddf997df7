//! arlight-fusion: the object-space half of the geometry (paper Section 4, Fig. 2c; "Reconstruct"
//! and "Surface" in Table 1), a KinectFusion-style volume V that gives camera tracking,
//! relocalisation, the view-aligned geometry buffer Gv = (Dv, Nv, weights) the depth filter fuses
//! with the raw depth, and the auxiliary orthographic buffers the illumination stage tests
//! occluders against. No ROS.
//!
//! - [`fusion`]: [`Fusion`], the stage: depth in, pose + status + Gv + auxiliary buffers out.
//! - [`tracking`]: [`Tracker`], loss detection and relocalisation around ICP.
//! - [`icp`]: [`IcpTracker`], coarse-to-fine point-to-plane ICP with a conditioning check.
//! - [`volume`]: [`TsdfVolume`], V: truncated signed distance + weight, block-major, trilinear.
//! - [`integrate`]: [`ProjectiveIntegrator`], depth frames into V, only in the truncation band;
//!   with `backend: wgpu` its WGSL twin (`shaders/fusion/integrate.wgsl`, private `gpu`) runs it.
//! - [`pyramid`]: [`DepthPyramid`], the bilateral-filtered 3-level tracking input.
//! - [`raycast`]: [`Raycaster`], V into a G-buffer for a perspective or orthographic view;
//!   `tile_ranges` and `traverse`, its empty-space skipping over the image's tiles and the
//!   block grid.
//! - [`ray_starts`]: [`RayStarts`], where Gv's rays start: just before the predicted surface.
//! - [`light_feedback`]: [`LightFeedback`], which light estimate places the light view.
//! - [`views`]: the camera's view and the auxiliary left/right/top/light views.
//! - [`config`]: the `fusion` parameter section; [`error`]: why a frame was rejected.
// The unit tests of `gpu` share tests/common, which names this crate by its name.
#[cfg(test)]
extern crate self as arlight_fusion;

pub mod config;
pub mod error;
pub mod fusion;
mod gpu;
pub mod icp;
pub mod integrate;
pub mod light_feedback;
pub mod photometric;
mod pixel_rays;
pub mod pyramid;
pub mod ray_starts;
pub mod raycast;
mod round;
mod tile_ranges;
pub mod tracking;
mod traverse;
pub mod views;
pub mod volume;

pub use config::{FusionConfig, InvalidParameter};
pub use error::{FusionError, SetupError};
pub use fusion::{Fusion, FusionInput, FusionOutput};
pub use icp::{IcpOutcome, IcpResult, IcpTracker, Photometric};
pub use integrate::{IntegrationStats, ProjectiveIntegrator};
pub use light_feedback::LightFeedback;
pub use pyramid::DepthPyramid;
pub use raycast::{EmptySpace, RayStarts, RaycastView, Raycaster};
pub use tracking::{Tracker, TrackingReport, TrackingStatus};
pub use views::aux_views;
pub use volume::{TsdfSample, TsdfVolume, VolumeGeometry};
