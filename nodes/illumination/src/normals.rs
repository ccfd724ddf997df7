//! Gr's normals and depth edges at a metric baseline. The depth filter's per-frame normals are
//! central differences over ±1 pixel of D‴, whose median passes (D″ selects depths by intensity,
//! eq 4) leave steps of a few millimetres on textured and shaded surfaces, and a Kinect's noise
//! is of that order: at 640×480 and 1 m, ±1 pixel is ±1.9 mm, so a 1 mm step tilts the normal by
//! 15°. Here both the normal and the edge test of [`crate::selection`] use differences over ±b
//! pixels with b the pixel count of `normal_radius` metres at the pixel's depth (b = r·fx/z, at
//! least 1), so the baseline is the same surface patch at every resolution, and the edge test
//! rejects exactly the pixels whose four normal points straddle a depth edge. Four points rather
//! than a least-squares plane over the ±b patch for the same reason: the normal then rests on
//! exactly the points the edge test has checked (`tests/graph.rs` measures the variants).
use arlight_core::{GBuffer, Image, Intrinsics, PixelSource};
use glam::Vec3;

/// Half-baseline in pixels of `radius` metres at depth `z` under focal length `fx` (≥ 1).
pub fn baseline_px(radius: f32, fx: f32, z: f32) -> i64 {
    ((radius * fx / z).round() as i64).max(1)
}

/// The normal at (u, v) of `gr`'s depth from the back-projected points ±b pixels away along each
/// axis: normalize((X(v+b) − X(v−b)) × (X(u+b) − X(u−b))), facing the camera; NaN where (u, v)
/// or one of the four has no depth.
pub fn depth_normal(gr: &GBuffer, k: &Intrinsics, u: u32, v: u32, radius: f32) -> Vec3 {
    let point = |du: i64, dv: i64| {
        let (x, y) = (u as i64 + du, v as i64 + dv);
        gr.depth
            .get_checked(x, y)
            .filter(|z| z.is_finite() && **z > 0.0)
            .map(|&z| k.unproject(x as f32, y as f32, z))
    };
    let Some(centre) = point(0, 0) else {
        return Vec3::NAN;
    };
    let b = baseline_px(radius, k.fx, centre.z);
    match (point(-b, 0), point(b, 0), point(0, -b), point(0, b)) {
        (Some(l), Some(r), Some(t), Some(d)) => {
            (d - t).cross(r - l).try_normalize().unwrap_or(Vec3::NAN)
        }
        _ => Vec3::NAN,
    }
}

/// Gr's normals for the fit: with `radius` > 0, [`depth_normal`] for every pixel not marked
/// Static (Static pixels keep the volume's fused Nv, the depth filter's choice); Gr's own
/// normals with `radius` = 0.
pub fn fit_normals(gr: &GBuffer, k: &Intrinsics, radius: f32) -> Image<Vec3> {
    if radius <= 0.0 {
        return gr.normals.clone();
    }
    let mut out = gr.normals.clone();
    out.par_update(|u, v, n| {
        let fused =
            gr.source.as_ref().map(|s| *s.get(u, v)) == Some(PixelSource::Static) && n.is_finite();
        if !fused {
            *n = depth_normal(gr, k, u, v, radius);
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::{Projection, Se3};

    #[test]
    fn millimetre_steps_tilt_one_pixel_normals_but_not_the_baseline() {
        // A fronto-parallel plane at 1 m, VGA focal length, with 1 mm terraces every 3 columns
        // (what a median pass leaves): ±1 pixel sees the step, ±5 pixels (1 cm) averages it out.
        let k = Intrinsics::kinect_vga();
        let depth = Image::from_fn(64, 48, |u, _| 1.0 + 0.001 * (u / 3) as f32);
        let gr = GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view: Se3::IDENTITY,
            normals: depth.map(|_| Vec3::NAN),
            depth,
            weights: None,
            color: None,
            source: None,
        };
        let tilt = |n: Vec3| n.angle_between(Vec3::NEG_Z).to_degrees();
        let slope = (0.001f32 / 3.0 / (1.0 / k.fx)).atan().to_degrees();
        assert_eq!(baseline_px(0.01, k.fx, 1.0), 5);
        assert!(tilt(depth_normal(&gr, &k, 32, 24, 0.0)) > slope + 5.0);
        let n = fit_normals(&gr, &k, 0.01);
        assert!(
            (tilt(*n.get(32, 24)) - slope).abs() < 2.0,
            "{}",
            tilt(*n.get(32, 24))
        );
        assert!(n.get(2, 24).is_nan(), "no neighbour 5 pixels to the left");
    }
}
