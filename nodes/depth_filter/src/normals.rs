//! Normals of Gr: the volume's Nv where the pixel is the volume's surface (Static; smoother, the
//! paper's reason to prefer V), and from the filtered depth elsewhere (Dynamic).
use crate::window::is_depth;
use arlight_core::image::NormalImage;
use arlight_core::{DepthImage, Image, Intrinsics, PixelSource};
use glam::Vec3;

const NO_NORMAL: Vec3 = Vec3::NAN;

/// Gr's normals, in the camera's optical frame: Nv(p) where `source(p)` is Static and Nv(p) is a
/// finite unit vector; [`depth_normal`] of `depth` for every other pixel with a depth; NaN where
/// there is no surface. `nv` is `None` without a Gv.
pub fn gr_normals(
    depth: &DepthImage,
    source: &Image<PixelSource>,
    nv: Option<&NormalImage>,
    intrinsics: &Intrinsics,
) -> NormalImage {
    let (width, height) = (depth.width(), depth.height());
    let mut out = Image::filled(width, height, NO_NORMAL);
    out.par_update(|u, v, n| {
        let from_volume = nv
            .map(|nv| *nv.get(u, v))
            .filter(|n| *source.get(u, v) == PixelSource::Static && n.is_finite());
        *n = from_volume.unwrap_or_else(|| depth_normal(depth, intrinsics, u, v));
    });
    out
}

/// The normal at pixel (u, v) of a depth image, by central differences of the back-projected
/// points X(u±1, v), X(u, v±1) in the camera frame: n = normalize(∂X/∂v × ∂X/∂u), which faces
/// the camera (−z for a fronto-parallel plane). Where one neighbour of a pair is missing or off
/// the image, the one-sided difference with X(u, v) is used instead; NaN where both of a pair are
/// missing or (u, v) has no depth. Depth edges are not detected: a normal straddling one is
/// smeared over the one-pixel neighbourhood.
pub fn depth_normal(depth: &DepthImage, intrinsics: &Intrinsics, u: u32, v: u32) -> Vec3 {
    let point = |du: i64, dv: i64| -> Option<Vec3> {
        let (x, y) = (u as i64 + du, v as i64 + dv);
        let z = *depth.get_checked(x, y)?;
        is_depth(z).then(|| intrinsics.unproject(x as f32, y as f32, z))
    };
    let Some(centre) = point(0, 0) else {
        return NO_NORMAL;
    };
    let difference = |minus: Option<Vec3>, plus: Option<Vec3>| match (minus, plus) {
        (Some(a), Some(b)) => Some(b - a),
        (None, Some(b)) => Some(b - centre),
        (Some(a), None) => Some(centre - a),
        (None, None) => None,
    };
    let du = difference(point(-1, 0), point(1, 0));
    let dv = difference(point(0, -1), point(0, 1));
    match (du, dv) {
        (Some(du), Some(dv)) => dv.cross(du).try_normalize().unwrap_or(NO_NORMAL),
        _ => NO_NORMAL,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_near(got: Vec3, want: Vec3, epsilon: f32) {
        assert!(got.abs_diff_eq(want, epsilon), "{got} != {want}");
    }

    fn small_camera() -> Intrinsics {
        Intrinsics {
            width: 8,
            height: 6,
            fx: 50.0,
            fy: 50.0,
            cx: 3.5,
            cy: 2.5,
        }
    }

    #[test]
    fn fronto_parallel_plane_faces_the_camera_even_at_borders() {
        let k = small_camera();
        let depth = Image::filled(8, 6, 2.0);
        for (u, v) in [(3, 3), (0, 0), (7, 5)] {
            let n = depth_normal(&depth, &k, u, v);
            assert_near(n, Vec3::NEG_Z, 1e-5);
        }
    }

    #[test]
    fn tilted_plane_has_its_analytic_normal() {
        // The plane z = 2 + 0.5·x (camera frame) has normal ∝ (0.5, 0, −1).
        let k = small_camera();
        let depth = Image::from_fn(8, 6, |u, _| {
            let a = (u as f32 - k.cx) / k.fx;
            2.0 / (1.0 - 0.5 * a)
        });
        let n = depth_normal(&depth, &k, 4, 3);
        assert_near(n, Vec3::new(0.5, 0.0, -1.0).normalize(), 1e-4);
    }

    #[test]
    fn isolated_pixel_and_missing_pixel_have_no_normal() {
        let k = small_camera();
        let mut depth = Image::filled(8, 6, f32::NAN);
        depth.set(4, 3, 1.0);
        assert!(depth_normal(&depth, &k, 4, 3).is_nan());
        assert!(depth_normal(&depth, &k, 0, 0).is_nan());
    }

    #[test]
    fn static_pixels_take_the_volume_normal_dynamic_ones_the_depth_normal() {
        let k = small_camera();
        let depth = Image::filled(8, 6, 2.0);
        let mut source = Image::filled(8, 6, PixelSource::Dynamic);
        source.set(1, 1, PixelSource::Static);
        source.set(2, 1, PixelSource::Static);
        let tilted = Vec3::new(0.0, -0.6, -0.8);
        let mut nv = Image::filled(8, 6, tilted);
        nv.set(2, 1, Vec3::NAN);
        let n = gr_normals(&depth, &source, Some(&nv), &k);
        assert_eq!(*n.get(1, 1), tilted);
        assert_near(*n.get(2, 1), Vec3::NEG_Z, 1e-5);
        assert_near(*n.get(5, 4), Vec3::NEG_Z, 1e-5);
        let n = gr_normals(&depth, &source, None, &k);
        assert_near(*n.get(1, 1), Vec3::NEG_Z, 1e-5);
    }
}
