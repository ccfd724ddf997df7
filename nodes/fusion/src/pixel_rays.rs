//! The per-pixel inverse projection of the projective passes (ICP's association, the ray-start
//! prediction) with its divisions done once per column and row: [`Projection::unproject`] divides
//! twice per pixel, and on those passes' dependency chain that was a visible part of their time.

use arlight_core::{Intrinsics, Projection};
use glam::Vec3;

/// [`Projection::unproject`] of integer pixels, bit for bit: per column (u − cx)/fx (or /sx
/// for an orthographic view) and per row (v − cy)/fy, times the depth when perspective.
#[derive(Debug, Clone)]
pub(crate) struct PixelRays {
    columns: Vec<f32>,
    rows: Vec<f32>,
    perspective: bool,
}

impl PixelRays {
    pub(crate) fn new(projection: &Projection) -> Self {
        let (w, h) = projection.size();
        let (cx, cy, sx, sy, perspective) = match *projection {
            Projection::Perspective(k) => (k.cx, k.cy, k.fx, k.fy, true),
            Projection::Orthographic {
                pixels_per_metre: s,
                cx,
                cy,
                ..
            } => (cx, cy, s.x, s.y, false),
        };
        Self {
            columns: (0..w).map(|u| (u as f32 - cx) / sx).collect(),
            rows: (0..h).map(|v| (v as f32 - cy) / sy).collect(),
            perspective,
        }
    }

    /// Those of a perspective camera.
    pub(crate) fn perspective(k: Intrinsics) -> Self {
        Self::new(&Projection::Perspective(k))
    }

    /// The view-frame point of pixel (u, v) at depth `d` along the view axis.
    #[inline]
    pub(crate) fn point(&self, u: usize, v: usize, d: f32) -> Vec3 {
        let (x, y) = (self.columns[u], self.rows[v]);
        if self.perspective {
            Vec3::new(x * d, y * d, d)
        } else {
            Vec3::new(x, y, d)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn points_are_unproject_bit_for_bit() {
        let k = Intrinsics::kinect_vga().downsampled(2);
        let ortho = Projection::Orthographic {
            width: 37,
            height: 23,
            pixels_per_metre: Vec2::new(91.3, 77.7),
            cx: 18.5,
            cy: 11.25,
        };
        for projection in [Projection::Perspective(k), ortho] {
            let rays = PixelRays::new(&projection);
            let (w, h) = projection.size();
            for (v, u) in (0..h).flat_map(|v| (0..w).map(move |u| (v, u))) {
                let d = 0.4 + 0.0137 * (u + 3 * v) as f32;
                let expected = projection.unproject(u as f32, v as f32, d);
                let got = rays.point(u as usize, v as usize, d);
                assert_eq!(
                    got.to_array().map(f32::to_bits),
                    expected.to_array().map(f32::to_bits)
                );
            }
        }
    }
}
