//! Anti-aliased outlines of the virtual objects (not in the paper). The rasteriser decides a
//! pixel by its centre alone ([`crate::raster`]), so an object's outline is a staircase of whole
//! pixels against the camera image, which a camera never records: the pixels it crosses see
//! both surfaces. On every pixel beside the outline (a neighbour of the other kind) the share of
//! it the object covers is measured with [`SUBSAMPLES`]² rays against the meshes, with the real
//! surface's depth as the far limit (real geometry in front still hides the object), and the
//! pixel becomes that mix of the object's colour and the real surface's, each taken from the
//! pixel itself or, for the kind it does not show, the mean of its neighbours that show it.
//! Mixed in linear light, as the sensor integrates it.
use crate::directional::Casters;
use crate::raster::REAL;
use arlight_core::image::{linear_to_srgb8, srgb_to_linear};
use arlight_core::{ColorImage, GBuffer, Image};
use glam::Vec3;
use rayon::prelude::*;

/// Rays per pixel side for the coverage of an outline pixel.
pub const SUBSAMPLES: u32 = 4;

/// The share of pixel (u, v) of `gr`'s view covered by a virtual object in front of the real
/// surface there.
pub fn coverage(casters: &Casters, gr: &GBuffer, u: u32, v: u32) -> f32 {
    let to_world = gr.t_world_view.to_affine();
    let z = *gr.depth.get(u, v);
    let t_max = if z.is_finite() { z } else { f32::INFINITY };
    let n = SUBSAMPLES;
    let mut covered = 0;
    for j in 0..n {
        for i in 0..n {
            let su = u as f32 + (i as f32 + 0.5) / n as f32 - 0.5;
            let sv = v as f32 + (j as f32 + 0.5) / n as f32 - 0.5;
            let o = gr.projection.unproject(su, sv, 0.0);
            let d = gr.projection.unproject(su, sv, 1.0) - o;
            let (o, d) = (to_world.transform_point3(o), to_world.transform_vector3(d));
            covered += u32::from(casters.hits(o, d, t_max));
        }
    }
    covered as f32 / (n * n) as f32
}

/// `image` (the composite) with the pixels beside the objects' outline in `labels` mixed by
/// their coverage (module docs); the others keep their values bit for bit.
pub fn smooth_outlines(
    mut image: ColorImage,
    labels: &Image<u16>,
    gr: &GBuffer,
    casters: &Casters,
) -> ColorImage {
    let w = image.width() as usize;
    let is_virtual = |u: i64, v: i64| labels.get_checked(u, v).map(|&l| l != REAL);
    let source = &image;
    let linear = |u: u32, v: u32| Vec3::from(source.get(u, v).map(srgb_to_linear));
    // Only pixels within one of a virtual one can be beside the outline.
    let Some((u0, v0, u1, v1)) = virtual_bounds(labels) else {
        return image;
    };
    let (u0, v0) = (u0.saturating_sub(1), v0.saturating_sub(1));
    let (u1, v1) = (
        (u1 + 1).min(w - 1),
        (v1 + 1).min(labels.height() as usize - 1),
    );
    // The mixed pixels first (they read their neighbours' unmixed values), then written back.
    let mixed: Vec<(usize, [u8; 3])> = (v0..=v1)
        .into_par_iter()
        .flat_map_iter(|v| (u0..=u1).map(move |u| v * w + u))
        .filter_map(|i| {
            let (u, v) = ((i % w) as u32, (i / w) as u32);
            let own = is_virtual(u as i64, v as i64) == Some(true);
            let (mut other, mut count) = (Vec3::ZERO, 0u32);
            for (du, dv) in NEIGHBOURS {
                let (x, y) = (u as i64 + du, v as i64 + dv);
                if is_virtual(x, y) == Some(!own) {
                    other += linear(x as u32, y as u32);
                    count += 1;
                }
            }
            if count == 0 {
                return None;
            }
            let c = coverage(casters, gr, u, v);
            let other = other / count as f32;
            let mine = linear(u, v);
            let mix = if own {
                mine * c + other * (1.0 - c)
            } else {
                other * c + mine * (1.0 - c)
            };
            Some((i, mix.to_array().map(linear_to_srgb8)))
        })
        .collect();
    let pixels = image.as_mut_slice();
    for (i, px) in mixed {
        pixels[i] = px;
    }
    image
}

/// The columns and rows (u₀, v₀, u₁, v₁, inclusive) that hold the virtual pixels of `labels`,
/// `None` when there are none.
fn virtual_bounds(labels: &Image<u16>) -> Option<(usize, usize, usize, usize)> {
    let w = labels.width() as usize;
    let rows = labels.as_slice().par_chunks(w.max(1)).enumerate();
    rows.filter_map(|(v, row)| {
        let first = row.iter().position(|&l| l != REAL)?;
        let last = row.iter().rposition(|&l| l != REAL)?;
        Some((first, v, last, v))
    })
    .reduce_with(|a, b| (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3)))
}

/// The 8-neighbourhood.
const NEIGHBOURS: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ObjectPose, VirtualObject, VirtualShape};
    use arlight_core::{Intrinsics, Projection, Se3};

    /// A 64×64 camera at the origin looking along +z at a wall 2 m away, and a ball of radius
    /// 0.25 m at 1 m on the optical axis: its outline is a circle of radius 16.5 px about the
    /// image centre (f = 64 px: 64·0.25/√(1 − 0.25²) px).
    fn scene() -> (GBuffer, Casters) {
        let k = Intrinsics::square(64, 64.0);
        let gr = GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view: Se3::IDENTITY,
            depth: Image::filled(64, 64, 2.0),
            normals: Image::filled(64, 64, Vec3::NEG_Z),
            weights: None,
            color: None,
            source: None,
        };
        let ball = crate::mesh::place(&VirtualObject {
            name: "ball".into(),
            shape: VirtualShape::Sphere { radius: 0.25 },
            albedo: [0.5; 3],
            t_world_object: ObjectPose {
                translation: [0.0, 0.0, 1.0],
                ..Default::default()
            },
            scale: 1.0,
        })
        .unwrap();
        (gr, Casters::new(&[ball]))
    }

    #[test]
    fn outline_pixels_mix_by_coverage_and_the_rest_stay() {
        let (gr, casters) = scene();
        let r = 64.0 * 0.25 / (1.0f32 - 0.0625).sqrt();
        let radius =
            |u: u32, v: u32| ((u as f32 - 31.5).powi(2) + (v as f32 - 31.5).powi(2)).sqrt();
        assert_eq!(coverage(&casters, &gr, 32, 32), 1.0);
        assert_eq!(coverage(&casters, &gr, 2, 2), 0.0);
        // A pixel the outline crosses near its middle is about half covered.
        let (u, v) = ((31.5 + r).round() as u32, 32);
        let c = coverage(&casters, &gr, u, v);
        assert!(c > 0.1 && c < 0.9, "{c} at {u}");
        // Behind the wall the ball is hidden: nothing covers.
        let mut hidden = gr.clone();
        hidden.depth = Image::filled(64, 64, 0.5);
        assert_eq!(coverage(&casters, &hidden, 32, 32), 0.0);

        // White object, black camera image, labels by pixel centre.
        let labels = Image::from_fn(64, 64, |u, v| if radius(u, v) < r { 0 } else { REAL });
        let image = Image::from_fn(64, 64, |u, v| {
            if *labels.get(u, v) == REAL {
                [0u8; 3]
            } else {
                [255u8; 3]
            }
        });
        let out = smooth_outlines(image.clone(), &labels, &gr, &casters);
        let (mut changed, mut grey) = (0, 0);
        for v in 0..64 {
            for u in 0..64 {
                let (a, b) = (image.get(u, v)[0], out.get(u, v)[0]);
                if (radius(u, v) - r).abs() > 1.5 {
                    assert_eq!(a, b, "({u}, {v}) is not beside the outline");
                }
                changed += usize::from(a != b);
                grey += usize::from(b > 20 && b < 235);
            }
        }
        // The staircase becomes a ramp: most pixels the circle crosses are mixed.
        let crossed = (2.0 * std::f32::consts::PI * r) as usize;
        assert!(
            grey > crossed / 2 && changed >= grey,
            "{grey} grey, {changed} changed, {crossed} crossed"
        );
    }
}
