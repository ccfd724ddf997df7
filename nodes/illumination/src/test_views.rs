//! Test fixtures shared by the unit tests of the marches and the fits.
use arlight_core::{GBuffer, Image, Intrinsics, Projection, Se3};
use glam::Vec3;

/// A 64×64 camera buffer (f = 64 px) at `t_world_view` that sees a plane 1 m ahead, facing it,
/// and a step 20 cm nearer (its front at 0.8 m) on the pixels left of column `step_column`.
pub(crate) fn stepped_view(t_world_view: Se3, step_column: u32) -> GBuffer {
    let k = Intrinsics::square(64, 64.0);
    GBuffer {
        view: "camera".into(),
        projection: Projection::Perspective(k),
        t_world_view,
        depth: Image::from_fn(64, 64, |u, _| if u < step_column { 0.8 } else { 1.0 }),
        normals: Image::filled(64, 64, Vec3::NEG_Z),
        weights: None,
        color: None,
        source: None,
    }
}
