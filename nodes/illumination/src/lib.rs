//! arlight-illumination: the illumination stage (paper Section 5.1–5.2, eqs 6–9; "RadTransfer"
//! and "LightEst" in Table 1). Image-space radiance transfer in the SSDO style with the paper's
//! continuous visibility K, projected into per-pixel SH, and the probeless least-squares estimate
//! of the distant light l from the camera image. No ROS.
//!
//! - [`estimator`]: [`LightEstimator`], the stage (`IlluminationInput` → `LightEstimate`).
//! - [`directions`]: the N jittered directions ωj, their SH weights, χ (eq 9), per-block offsets.
//! - [`hull`]: the spherical Delaunay triangulation Ψ of eq 9 (convex hull of the directions).
//! - [`normals`]: normals and edge test at a metric baseline (Gr's per-frame normals are noisy).
//! - [`planes`]: Gr's dominant planes; pixels on one take its normal.
//! - [`visibility`]: K(x, ωj) (eq 8) and the depth test against Gr and the auxiliary buffers.
//! - [`transfer`]: the transfer vectors T(x) (eqs 6–7), Full and Fast (OursFast) modes.
//! - `gpu` (private): with `backend: wgpu`, T's WGSL twin (`shaders/illumination/transfer.wgsl`),
//!   behind [`LightEstimator::transfer_image`] and the estimator's samples.
//! - [`selection`]: which pixels become rows of T·l = Ic; sRGB decoding of Ic.
//! - [`solve`]: the normal equations of T·l = Ic and their regularised solve.
//! - [`readout`]: dominant-light readouts: `band1` (the paper's) and `directional_ambient`.
//! - [`shadow`]: the dominant light's shadow march through the real buffers.
//! - [`bounce`]: first-bounce light between surfaces (eq 10) and the far march to its sources.
//! - [`direct`]: the dominant light's strength and the ambient light, with that shadow traced.
//! - [`temporal`]: exponential forgetting of the fit across frames.
//! - [`config`]: the `illumination` parameter section; [`transfer_config`]: the `transfer`
//!   section it shares with the compositor.
//! - [`error`]: why a frame was rejected.
//! - [`random`]: the deterministic jitter source.
pub mod bounce;
pub mod config;
pub mod direct;
pub mod directions;
pub mod error;
pub mod estimator;
mod gpu;
pub mod hull;
pub mod normals;
pub mod planes;
pub mod random;
pub mod readout;
pub mod selection;
pub mod shadow;
pub mod solve;
pub mod temporal;
#[cfg(test)]
mod test_views;
pub mod transfer;
pub mod transfer_config;
pub mod visibility;

pub use config::{Backend, IlluminationConfig, InvalidParameter};
pub use directions::SamplingPattern;
pub use error::IlluminationError;
pub use estimator::{IlluminationInput, LightEstimator};
/// The most views (Gr + auxiliary buffers) the `wgpu` backend tests in one dispatch.
pub use gpu::MAX_VIEWS as MAX_GPU_VIEWS;
pub use readout::{Dominant, Readout};
pub use solve::{LightSolution, NormalEquations};
pub use transfer::{RadianceTransfer, SampleVisit, Surface, TransferImage, TransferMode};
pub use transfer_config::TransferConfig;
pub use visibility::{k_eq8, Occluder, Occluders, OcclusionView, VisibilityMode};
