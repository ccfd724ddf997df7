//! Geometry buffers (paper Section 4, Fig. 2c): Gv = (Dv, Nv) raycast from the volume V, Gr after
//! the filters D′, D″, D‴, and the orthographic auxiliary buffers around the camera frustum
//! (Section 5.1) — one type, so the illumination stage tests a sample point yj against any of them
//! the same way.
use crate::camera::Intrinsics;
use crate::image::{ColorImage, DepthImage, Image, NormalImage};
use crate::pose::Se3;
use glam::{Vec2, Vec3};

/// How a buffer's pixels map to its view frame (optical convention: x right, y down, z forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// The sensor's pinhole camera (Gv, Gr).
    Perspective(Intrinsics),
    /// Parallel projection: `pixels_per_metre` in x and y, pixel (cx, cy) on the view axis.
    /// The auxiliary buffers of V are orthographic so that one buffer covers a whole side of the
    /// workspace without perspective foreshortening.
    Orthographic {
        width: u32,
        height: u32,
        pixels_per_metre: Vec2,
        cx: f32,
        cy: f32,
    },
}

impl Projection {
    pub fn size(&self) -> (u32, u32) {
        match *self {
            Projection::Perspective(k) => (k.width, k.height),
            Projection::Orthographic { width, height, .. } => (width, height),
        }
    }

    /// The view-frame point of pixel (u, v) at depth `d` along the view axis.
    #[inline]
    pub fn unproject(&self, u: f32, v: f32, d: f32) -> Vec3 {
        match *self {
            Projection::Perspective(k) => k.unproject(u, v, d),
            Projection::Orthographic {
                pixels_per_metre: s,
                cx,
                cy,
                ..
            } => Vec3::new((u - cx) / s.x, (v - cy) / s.y, d),
        }
    }

    /// Pixel coordinates and depth of a view-frame point; `None` behind a perspective camera.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<(Vec2, f32)> {
        match *self {
            Projection::Perspective(k) => k.project(p).map(|uv| (uv, p.z)),
            Projection::Orthographic {
                pixels_per_metre: s,
                cx,
                cy,
                ..
            } => Some((Vec2::new(p.x * s.x + cx, p.y * s.y + cy), p.z)),
        }
    }
}

/// Where a pixel of Gr came from (the depth filter's static/dynamic mask).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum PixelSource {
    /// No surface.
    #[default]
    Invalid = 0,
    /// Taken from the volume V: static, reconstructed geometry with volume normals.
    Static = 1,
    /// Taken from the sensor Dc: geometry the volume has not caught up with (a moving hand).
    Dynamic = 2,
}

impl PixelSource {
    /// Decodes the wire value; unknown values are `None` so a malformed message is rejected.
    pub fn from_u8(v: u8) -> Option<Self> {
        match v {
            0 => Some(Self::Invalid),
            1 => Some(Self::Static),
            2 => Some(Self::Dynamic),
            _ => None,
        }
    }
}

/// One view's per-pixel surface.
#[derive(Debug, Clone, PartialEq)]
pub struct GBuffer {
    /// "camera" for Gv/Gr; "left", "right", "top", "light" for the auxiliary buffers.
    pub view: String,
    pub projection: Projection,
    /// Maps the buffer's view frame into the world.
    pub t_world_view: Se3,
    /// Depth along the view axis in metres, NaN = no surface.
    pub depth: DepthImage,
    /// Unit normals in the view frame, NaN where there is no surface.
    pub normals: NormalImage,
    /// Volume integration weights (trust of Gv), when the producer has them.
    pub weights: Option<Image<f32>>,
    /// Ic, when the producer has it (Gr).
    pub color: Option<ColorImage>,
    /// Static/dynamic mask, when the producer has it (Gr).
    pub source: Option<Image<PixelSource>>,
}

/// A G-buffer whose parts disagree with each other.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GBufferError {
    #[error("G-buffer `{view}`: {part} is {got_w}x{got_h} but the projection is {w}x{h}")]
    SizeMismatch {
        view: String,
        part: &'static str,
        got_w: u32,
        got_h: u32,
        w: u32,
        h: u32,
    },
}

impl GBuffer {
    /// Checks that every present part has the projection's size.
    pub fn validate(&self) -> Result<(), GBufferError> {
        let (w, h) = self.projection.size();
        let check = |part: &'static str, size: Option<(u32, u32)>| match size {
            Some((gw, gh)) if (gw, gh) != (w, h) => Err(GBufferError::SizeMismatch {
                view: self.view.clone(),
                part,
                got_w: gw,
                got_h: gh,
                w,
                h,
            }),
            _ => Ok(()),
        };
        check("depth", Some((self.depth.width(), self.depth.height())))?;
        check(
            "normals",
            Some((self.normals.width(), self.normals.height())),
        )?;
        check(
            "weights",
            self.weights.as_ref().map(|i| (i.width(), i.height())),
        )?;
        check(
            "color",
            self.color.as_ref().map(|i| (i.width(), i.height())),
        )?;
        check(
            "mask",
            self.source.as_ref().map(|i| (i.width(), i.height())),
        )
    }

    /// The world point of pixel (u, v), or `None` where there is no surface.
    pub fn world_point(&self, u: u32, v: u32) -> Option<Vec3> {
        let d = *self.depth.get(u, v);
        d.is_finite().then(|| {
            let p = self.projection.unproject(u as f32, v as f32, d);
            self.t_world_view.to_affine().transform_point3(p)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn orthographic_round_trip() {
        let p = Projection::Orthographic {
            width: 128,
            height: 64,
            pixels_per_metre: Vec2::new(64.0, 32.0),
            cx: 63.5,
            cy: 31.5,
        };
        let x = p.unproject(10.0, 20.0, 1.5);
        let (uv, d) = p.project(x).unwrap();
        assert_abs_diff_eq!(uv.x, 10.0, epsilon = 1e-4);
        assert_abs_diff_eq!(uv.y, 20.0, epsilon = 1e-4);
        assert_eq!(d, 1.5);
        // Parallel projection: depth does not move the pixel.
        assert_eq!(p.project(Vec3::new(x.x, x.y, 9.0)).unwrap().0, uv);
    }

    #[test]
    fn validate_names_the_wrong_part() {
        let k = Intrinsics {
            width: 4,
            height: 2,
            ..Intrinsics::kinect_vga()
        };
        let mut g = GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view: Se3::IDENTITY,
            depth: Image::filled(4, 2, 1.0),
            normals: Image::filled(4, 2, Vec3::Z),
            weights: None,
            color: Some(Image::filled(2, 2, [0; 3])),
            source: None,
        };
        let err = g.validate().unwrap_err();
        assert!(err.to_string().contains("color is 2x2"), "{err}");
        g.color = None;
        assert!(g.validate().is_ok());
        assert!(g.world_point(1, 1).is_some());
    }

    #[test]
    fn mask_values_decode() {
        assert_eq!(PixelSource::from_u8(2), Some(PixelSource::Dynamic));
        assert_eq!(PixelSource::from_u8(7), None);
    }
}
