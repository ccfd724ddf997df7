//! Pinhole camera model. Pixel (u, v) with integer coordinates is a pixel centre; the 3-D point of
//! pixel (u, v) at z-depth z is z·((u−cx)/fx, (v−cy)/fy, 1) in the optical frame (REP 103:
//! x right, y down, z forward). Depth is z along the optical axis, not ray length (REP 118).
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// Intrinsics of a pinhole camera without distortion (depth registered to color).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f32,
    pub fy: f32,
    pub cx: f32,
    pub cy: f32,
}

/// Why a set of intrinsics cannot describe a camera.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IntrinsicsError {
    #[error("camera size {width}x{height} is empty: width and height must be at least 1")]
    EmptySize { width: u32, height: u32 },
    #[error("focal length {name} = {value} must be finite and positive (pixels)")]
    BadFocal { name: &'static str, value: f32 },
    #[error("principal point {name} = {value} must be finite")]
    BadPrincipal { name: &'static str, value: f32 },
}

impl Default for Intrinsics {
    /// Kinect v1 / PrimeSense VGA defaults (TUM RGB-D's "ROS default" calibration).
    fn default() -> Self {
        Self::kinect_vga()
    }
}

impl Intrinsics {
    /// A `size`×`size` pinhole with fx = fy = `f` pixels and the principal point at the image
    /// centre (small synthetic views in tests and examples).
    pub const fn square(size: u32, f: f32) -> Self {
        let c = (size as f32 - 1.0) / 2.0;
        Self {
            width: size,
            height: size,
            fx: f,
            fy: f,
            cx: c,
            cy: c,
        }
    }

    /// 640×480, fx = fy = 525, principal point at the image centre (319.5, 239.5).
    pub const fn kinect_vga() -> Self {
        Self {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
        }
    }

    /// Rejects intrinsics that would produce NaN or infinite geometry downstream.
    pub fn validate(&self) -> Result<(), IntrinsicsError> {
        if self.width == 0 || self.height == 0 {
            return Err(IntrinsicsError::EmptySize {
                width: self.width,
                height: self.height,
            });
        }
        for (name, value) in [("fx", self.fx), ("fy", self.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(IntrinsicsError::BadFocal { name, value });
            }
        }
        for (name, value) in [("cx", self.cx), ("cy", self.cy)] {
            if !value.is_finite() {
                return Err(IntrinsicsError::BadPrincipal { name, value });
            }
        }
        Ok(())
    }

    /// Number of pixels, the length of every planar buffer of this camera.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The optical-frame point of pixel (u, v) at z-depth `z`.
    #[inline]
    pub fn unproject(&self, u: f32, v: f32, z: f32) -> Vec3 {
        Vec3::new((u - self.cx) / self.fx * z, (v - self.cy) / self.fy * z, z)
    }

    /// The pixel an optical-frame point projects to, or `None` behind the camera.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        (p.z > 0.0).then(|| Vec2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// The same camera at a pyramid level `level` (each level halves the size), as ICP's
    /// coarse-to-fine pyramid needs: pixel centres map as u' = (u + 0.5)/2 − 0.5.
    pub fn downsampled(&self, level: u32) -> Self {
        let s = (1u32 << level) as f32;
        Self {
            width: (self.width >> level).max(1),
            height: (self.height >> level).max(1),
            fx: self.fx / s,
            fy: self.fy / s,
            cx: (self.cx + 0.5) / s - 0.5,
            cy: (self.cy + 0.5) / s - 0.5,
        }
    }

    /// Row-major 3×3 K matrix, as sensor_msgs/CameraInfo's `k` holds it.
    pub fn k_matrix(&self) -> [f64; 9] {
        let (fx, fy, cx, cy) = (
            self.fx as f64,
            self.fy as f64,
            self.cx as f64,
            self.cy as f64,
        );
        [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    }

    /// Reads fx, fy, cx, cy back from a row-major K (the inverse of [`Self::k_matrix`]).
    pub fn from_k_matrix(width: u32, height: u32, k: &[f64; 9]) -> Result<Self, IntrinsicsError> {
        let intr = Self {
            width,
            height,
            fx: k[0] as f32,
            fy: k[4] as f32,
            cx: k[2] as f32,
            cy: k[5] as f32,
        };
        intr.validate().map(|_| intr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn unproject_then_project_returns_the_pixel() {
        let k = Intrinsics::kinect_vga();
        let p = k.unproject(100.0, 400.0, 2.5);
        let uv = k.project(p).unwrap();
        assert_abs_diff_eq!(uv.x, 100.0, epsilon = 1e-3);
        assert_abs_diff_eq!(uv.y, 400.0, epsilon = 1e-3);
        assert_abs_diff_eq!(p.z, 2.5);
        assert!(k.project(Vec3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn principal_point_is_on_the_optical_axis() {
        let k = Intrinsics::kinect_vga();
        let p = k.unproject(k.cx, k.cy, 1.0);
        assert_eq!(p, Vec3::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn pyramid_level_keeps_pixel_centres_consistent() {
        let k = Intrinsics::kinect_vga();
        let half = k.downsampled(1);
        assert_eq!((half.width, half.height), (320, 240));
        // The centre of the 2×2 block (0..1, 0..1) at level 0 is pixel (0, 0) at level 1.
        let p = k.unproject(0.5, 0.5, 1.0);
        let uv = half.project(p).unwrap();
        assert_abs_diff_eq!(uv.x, 0.0, epsilon = 1e-4);
        assert_abs_diff_eq!(uv.y, 0.0, epsilon = 1e-4);
    }

    #[test]
    fn validate_rejects_impossible_intrinsics() {
        let mut k = Intrinsics::kinect_vga();
        k.fx = 0.0;
        assert_eq!(
            k.validate(),
            Err(IntrinsicsError::BadFocal {
                name: "fx",
                value: 0.0
            })
        );
        let k = Intrinsics {
            width: 0,
            ..Intrinsics::kinect_vga()
        };
        assert!(matches!(
            k.validate(),
            Err(IntrinsicsError::EmptySize { .. })
        ));
        let k = Intrinsics {
            cy: f32::NAN,
            ..Intrinsics::kinect_vga()
        };
        assert!(matches!(
            k.validate(),
            Err(IntrinsicsError::BadPrincipal { name: "cy", .. })
        ));
    }

    #[test]
    fn k_matrix_round_trips() {
        let k = Intrinsics {
            width: 320,
            height: 240,
            fx: 300.0,
            fy: 301.0,
            cx: 160.5,
            cy: 120.0,
        };
        assert_eq!(
            Intrinsics::from_k_matrix(320, 240, &k.k_matrix()).unwrap(),
            k
        );
    }
}
