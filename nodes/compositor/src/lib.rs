//! arlight-compositor: the compositing stage (paper Sections 5.3–5.4, eqs 10–15, "differential
//! rendering"). Virtual objects are rasterised with a depth test into Gr and the auxiliary
//! buffers (G′), the illumination stage's radiance transfer is evaluated on both (Rd real, R′d
//! real + virtual), and their tone-mapped difference modulates the camera image (Id, eq 13); the
//! one-bounce indirect light that involves virtual geometry is added (Ii, eqs 10–12, 14–15).
//! No ROS.
//!
//! - [`bvh`]: the virtual meshes' triangles for shadow rays (bounding sphere + BVH).
//! - [`compositor`]: [`Compositor`], the stage (`CompositorInput` → `Composite`).
//! - [`config`]: the `compositor` parameter section and the virtual objects.
//! - [`mesh`]: spheres and boxes tessellated, OBJ files loaded, placed in the world.
//! - [`raster`]: the depth-tested rasteriser (pinhole and orthographic views) → G′ and labels.
//! - [`shading`]: Rd = T·l, R′d = T′·l and R′i from the same SSDO samples; the light used.
//! - [`silhouette`]: the objects' outlines mixed by the share of each pixel they cover.
//! - [`indirect`]: the indirect light of one sample (eqs 10–12) and albedo estimates.
//! - [`field`]: per-pixel evaluation, full or on the 4×4 grid with joint bicubic upsampling.
//! - [`directional`]: `shadows: directional`, the dominant light's shading with shadow rays.
//! - [`tonemap`]: eq 13's tone mapper (Reinhard's global operator), `off`, `ratio`.
//! - [`differential`]: eqs 13–15 in linear light, sRGB in and out.
//! - [`error`]: why a frame was rejected.
pub mod bvh;
pub mod compositor;
pub mod config;
pub mod differential;
pub mod directional;
pub mod error;
pub mod field;
pub mod indirect;
pub mod mesh;
pub mod raster;
pub mod shading;
pub mod silhouette;
pub mod tonemap;

pub use compositor::{Composite, Compositor, CompositorInput, Layers};
pub use config::{
    CompositorConfig, ObjectPose, Shadows, ToneMap, VirtualObject, VirtualShape, SECTION,
};
pub use error::CompositorError;
pub use shading::LightUsed;
