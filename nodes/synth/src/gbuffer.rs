//! The exact G-buffer of a rendered frame: the renderer's noiseless depth, the normals of the
//! surfaces its primary rays hit (facing the camera), the rendered colour. What a perfect
//! reconstruction and depth filter would hand the illumination stage and the compositor, so
//! their tests can separate their own error from the pipeline's.
use crate::geometry::Ray;
use crate::render::{RenderedFrame, Renderer};
use crate::tracer::Surface;
use arlight_core::{GBuffer, Image, Projection};
use glam::Vec3;

/// Gr of `frame` (rendered by `renderer`): true depth and normals in the camera frame, NaN
/// normals where no object is hit.
pub fn true_gbuffer(renderer: &Renderer, frame: &RenderedFrame) -> GBuffer {
    let k = renderer.settings().intrinsics;
    let (geo, origin, rot) = renderer.frame_setup(frame.index, &frame.t_world_camera);
    let normals = Image::from_fn(k.width, k.height, |u, v| {
        let d_cam = Vec3::new((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
        let dir = (rot * d_cam).normalize();
        match geo.trace(&Ray { origin, dir }) {
            Some(Surface::Object { normal, .. }) => {
                let n = if normal.dot(dir) > 0.0 {
                    -normal
                } else {
                    normal
                };
                rot.transpose() * n
            }
            _ => Vec3::NAN,
        }
    });
    GBuffer {
        view: "camera".into(),
        projection: Projection::Perspective(k),
        t_world_view: frame.t_world_camera,
        depth: frame.depth_noiseless.clone(),
        normals,
        weights: None,
        color: Some(frame.color.clone()),
        source: None,
    }
}
