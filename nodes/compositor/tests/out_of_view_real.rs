//! Shadows from a real occluder outside the camera's field of view (paper Fig. 1 middle:
//! "consistent shadowing from real and virtual occluders with objects moving out of the field of
//! view"; Section 5.1: the auxiliary buffers around the frustum), end to end through
//! `CompositorInput::aux`, in both shadow modes: a real box (a shelf above and right of the
//! scene, beyond the view's right edge), not in Gr but in a `top` auxiliary buffer, between the
//! light and a visible virtual sphere — with the buffer the sphere's pixels in the box's shadow
//! darken, the others stay. `shadows: sh` (the paper's SSDO) sees it only through the buffer and
//! only within its sample radius, far more weakly. The numbers are in the tests' docs.
mod common;
use arlight_compositor::{Composite, CompositorInput, Shadows};
use arlight_core::image::luma;
use arlight_core::GBuffer;
use common::out_of_view::*;
use common::*;
use glam::Vec3;

/// Light from +x at elevation 45°.
fn light_1() -> Vec3 {
    Vec3::new(1.0, 0.0, 1.0).normalize()
}

/// The real box: a shelf 10–16 cm above the sphere's top, right of it, beyond the right edge of
/// the view.
const BOX_MIN: Vec3 = Vec3::new(0.22, -0.25, 0.26);
const BOX_MAX: Vec3 = Vec3::new(0.45, 0.15, 0.32);
const BALL_1: ([f32; 3], f32) = ([0.0, 0.0, 0.08], 0.08);

struct Scene1 {
    gr: GBuffer,
    /// Fusion's `top` view with the box, and the same view without it.
    top: GBuffer,
    top_empty: GBuffer,
}

fn scene_1() -> Scene1 {
    // A close, narrow camera (f = 300 px: 30° × 23°) looking down at the sphere.
    let k = intrinsics(160, 120, 300.0);
    let gr = gbuffer(
        k,
        look_at([0.0, -0.6, 0.5], [0.0, 0.0, 0.08]),
        &[FLOOR],
        150,
    );
    let shelf = Solid::Aabb {
        min: BOX_MIN,
        max: BOX_MAX,
    };
    // 1 cm pixels over the workspace.
    let top = top_view([0.1, 0.0], 2.0, 1.6, 160, &[FLOOR, shelf]);
    let top_empty = top_view([0.1, 0.0], 2.0, 1.6, 160, &[FLOOR]);
    Scene1 { gr, top, top_empty }
}

/// Whether the march from `p` toward the light (as far as `distance`) enters the column the top
/// view hides under the box — its footprint, below its top less `bias` — grown by `grow` metres
/// on every side (negative: shrunk).
fn ray_meets_column(p: Vec3, grow: f32, distance: f32, bias: f32) -> bool {
    ray_along_meets_column(p, light_1(), grow, distance, bias)
}

/// Whether any ray of the light's disc (`radius_deg` around [`light_1`]: its centre and rim)
/// meets the column: outside the shadow's penumbra when none does.
fn disc_meets_column(p: Vec3, radius_deg: f32, grow: f32, distance: f32, bias: f32) -> bool {
    let (e1, e2) = light_1().any_orthonormal_pair();
    let tan = radius_deg.to_radians().tan();
    (0..8)
        .map(|k| {
            let (s, c) = (k as f32 * std::f32::consts::FRAC_PI_4).sin_cos();
            (light_1() + (e1 * c + e2 * s) * tan).normalize()
        })
        .chain(std::iter::once(light_1()))
        .any(|d| ray_along_meets_column(p, d, grow, distance, bias))
}

fn ray_along_meets_column(p: Vec3, d: Vec3, grow: f32, distance: f32, bias: f32) -> bool {
    let (lo, hi) = (BOX_MIN - grow, BOX_MAX + grow);
    (0..=200).any(|i| {
        let q = p + d * distance * i as f32 / 200.0;
        q.x >= lo.x && q.x <= hi.x && q.y >= lo.y && q.y <= hi.y && q.z < hi.z - bias
    })
}

/// Distance from `p` to the column the top view hides under the box.
fn column_distance(p: Vec3, bias: f32) -> f32 {
    let lo = Vec3::new(BOX_MIN.x, BOX_MIN.y, f32::NEG_INFINITY);
    let hi = Vec3::new(BOX_MAX.x, BOX_MAX.y, BOX_MAX.z - bias);
    (lo - p).max(p - hi).max(Vec3::ZERO).length()
}

/// How the sphere's pixels change from a reference input to the input with the box's buffer.
#[derive(Debug)]
struct Change {
    /// luma(reference) − luma(with the box) over the shadowed pixels: mean, smallest.
    mean_darker: f32,
    min_darker: f32,
    /// Over the clear pixels: largest |Δ| of a channel, how many changed by more than a level,
    /// mean Δluma.
    clear_max: i32,
    clear_over_1: usize,
    clear_mean: f32,
    /// Largest |Δ| over the clear pixels farther from the box's column than the SSDO's sample
    /// radius (which the ambient term's occlusion cannot reach either).
    far_max: i32,
}

#[derive(Debug)]
struct Case1 {
    /// Sphere pixels facing the light (n·LD > 0.2) whose ray toward it enters the box's column
    /// (shrunk by 2 cm), and sphere pixels whose ray misses it (grown by 3 cm).
    shadowed: usize,
    clear: usize,
    /// Clear pixels beyond the SSDO's reach of the column.
    far: usize,
    /// From no auxiliary buffer to the top view with the box.
    from_none: Change,
    /// From the top view without the box to the one with it: the box's own effect.
    from_empty: Change,
}

fn case_1(shadows: Shadows) -> Case1 {
    let Scene1 { gr, top, top_empty } = scene_1();
    let (centre, radius) = BALL_1;
    let c = compositor(vec![sphere("ball", centre, radius, [0.8; 3])], shadows);
    let input = |aux: Vec<GBuffer>| CompositorInput {
        gr: gr.clone(),
        aux: aux.into(),
        light: directional_light(light_1(), 0.5, 0.03),
    };
    let with = input(vec![top]);
    let out = c.composite(&with).unwrap();
    let none = c.composite(&input(vec![])).unwrap();
    let empty = c.composite(&input(vec![top_empty])).unwrap();
    assert_eq!(out.virtual_mask, none.virtual_mask);
    assert_eq!(out.virtual_mask, empty.virtual_mask);
    let layers = c.layers(&with).unwrap();
    let g = &layers.g_prime;
    let world_from_view = g.t_world_view.to_affine();
    let (distance, bias) = (c.config().real_shadow_distance, c.config().transfer.bias);
    let (w, h) = g.projection.size();
    let (mut shadowed, mut clear) = (Vec::new(), Vec::new());
    // The sphere's pixels off its outline (those beside it take some of the floor's colour,
    // which the box's shadow changes).
    let mask = &out.virtual_mask;
    let inside = |u: u32, v: u32| {
        (-1..=1)
            .all(|dv| (-1..=1).all(|du| mask.get_checked(u as i64 + du, v as i64 + dv) == Some(&1)))
    };
    for v in 0..h {
        for u in 0..w {
            if !inside(u, v) {
                continue;
            }
            let p = g.world_point(u, v).unwrap();
            let n = world_from_view.transform_vector3(*g.normals.get(u, v));
            if n.dot(light_1()) > 0.2 && ray_meets_column(p, -0.02, distance, bias) {
                shadowed.push((u, v));
            } else if !disc_meets_column(p, c.config().light_radius_deg, 0.03, distance, bias) {
                clear.push((u, v));
            }
        }
    }
    let radius = c.config().transfer.sample_radius;
    let far: Vec<(u32, u32)> = clear
        .iter()
        .copied()
        .filter(|&(u, v)| column_distance(g.world_point(u, v).unwrap(), bias) > radius)
        .collect();
    let change = |reference: &Composite| {
        let d =
            |&(u, v): &(u32, u32)| luma(*reference.image.get(u, v)) - luma(*out.image.get(u, v));
        let abs = |&(u, v): &(u32, u32)| {
            max_channel_diff(*reference.image.get(u, v), *out.image.get(u, v))
        };
        let darker: Vec<f32> = shadowed.iter().map(d).collect();
        Change {
            mean_darker: darker.iter().sum::<f32>() / darker.len().max(1) as f32,
            min_darker: darker.iter().cloned().fold(f32::INFINITY, f32::min),
            clear_max: clear.iter().map(abs).max().unwrap_or(0),
            clear_over_1: clear.iter().filter(|p| abs(p) > 1).count(),
            clear_mean: clear.iter().map(d).sum::<f32>() / clear.len().max(1) as f32,
            far_max: far.iter().map(abs).max().unwrap_or(0),
        }
    };
    let out = Case1 {
        shadowed: shadowed.len(),
        clear: clear.len(),
        far: far.len(),
        from_none: change(&none),
        from_empty: change(&empty),
    };
    println!("case 1, {shadows:?}: {out:?}");
    out
}

#[test]
fn scene_1_is_as_described() {
    let Scene1 { gr, top, .. } = scene_1();
    assert!(
        outside_frustum(&gr, &corners(BOX_MIN, BOX_MAX)),
        "the box is outside the camera's view"
    );
    // The top view sees the box's top face (depth 2 − 0.32) over its footprint.
    let mid = top
        .t_world_view
        .to_affine()
        .inverse()
        .transform_point3((BOX_MIN + BOX_MAX) / 2.0);
    let (uv, _) = top.projection.project(mid).unwrap();
    let z = *top.depth.get(uv.x.round() as u32, uv.y.round() as u32);
    assert!((z - (2.0 - BOX_MAX.z)).abs() < 1e-4, "{z}");
}

/// `shadows: directional` (measured): the box darkens the 86 lit sphere pixels in its shadow (off
/// the sphere's outline) by 92.4 levels of luma on average (at least 54) against no auxiliary
/// buffer, and by 90.4 (at least 49) against the same top view without the box; against the
/// latter the 274 sphere pixels out of its shadow and penumbra (no ray of the light's 7° disc
/// meets the box) stay within a level (the ambient term's SSDO also sees the box) and the 205
/// of them beyond the SSDO's reach of the box are bit-identical. Against no auxiliary buffer
/// at all the clear pixels move by a level at most: the top view also adds the sphere's own
/// ambient occlusion (it is rasterised there too, and SSDO counts everything under its top as
/// solid) — not the box's doing.
#[test]
fn a_real_box_outside_the_view_shadows_a_visible_virtual_object_through_the_top_buffer() {
    let d = case_1(Shadows::Directional);
    assert!(d.shadowed >= 60 && d.far >= 150, "{d:?}");
    for change in [&d.from_none, &d.from_empty] {
        assert!(change.mean_darker > 80.0, "{d:?}");
        assert!(change.min_darker > 40.0, "{d:?}");
    }
    let e = &d.from_empty;
    assert!(e.far_max <= 1, "{d:?}");
    assert!(e.clear_max <= 2 && e.clear_over_1 * 100 <= d.clear, "{d:?}");
    assert!(e.clear_mean.abs() < 0.1, "{d:?}");
    assert!(
        d.from_none.clear_max <= 12 && d.from_none.clear_mean.abs() < 1.0,
        "{d:?}"
    );
}

/// `shadows: sh` (the paper's): the box is seen only by the SSDO samples that reach its column
/// in the top view (sample radius 0.25 m): measured 16.1 levels darker on average over the same
/// 133 pixels (18.2 against no auxiliary buffer), a sixth of `directional`'s, and not confined to
/// the shadow — clear pixels within reach move by up to 14 levels, those beyond it not at all.
#[test]
fn the_papers_sh_shadows_see_the_real_box_outside_the_view_weaker() {
    let s = case_1(Shadows::Sh);
    let e = &s.from_empty;
    assert!(
        e.mean_darker > 8.0 && s.from_none.mean_darker > 8.0,
        "{s:?}"
    );
    assert!(e.mean_darker > 10.0 * e.clear_mean.abs(), "{s:?}");
    assert!(e.far_max <= 1, "{s:?}");
    let d = case_1(Shadows::Directional);
    assert!(
        e.mean_darker < d.from_empty.mean_darker / 3.0,
        "{s:?} vs {d:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// 2. A virtual occluder outside the view.
