//! Shadows from occluders outside the camera's field of view (paper Fig. 1 middle: "consistent
//! shadowing from real and virtual occluders with objects moving out of the field of view";
//! Section 5.1: the auxiliary buffers around the frustum), end to end through
//! `CompositorInput::aux`, in both shadow modes.
//!
//! 1. A real box (a shelf above and right of the scene, beyond the view's right edge), not in Gr
//!    but in a `top` auxiliary buffer, between the light and a visible virtual sphere: with the
//!    buffer the sphere's pixels in the box's shadow darken, the others stay.
//! 2. A virtual sphere outside the frustum (one just below its bottom edge, one high above its
//!    top edge) between the light and the visible real floor: the floor darkens where the
//!    sphere's shadow falls, the sphere itself shows nowhere.
//!
//! The measured numbers are in the tests' docs; `shadows: sh` (the paper's SSDO) sees either
//! occluder only through the buffer and only within its sample radius, far more weakly.
mod common;
use arlight_compositor::{Composite, Compositor, CompositorConfig, CompositorInput, Shadows};
use arlight_core::image::luma;
use arlight_core::GBuffer;
use common::*;
use glam::Vec3;

const FLOOR: Solid = Solid::Plane {
    point: Vec3::ZERO,
    normal: Vec3::Z,
};

/// Whether every point of `points` is outside `gr`'s pinhole frustum beyond one and the same
/// image edge (so their convex hull, a box or a sphere's bounding box, is outside the view).
fn outside_frustum(gr: &GBuffer, points: &[Vec3]) -> bool {
    let view_from_world = gr.t_world_view.to_affine().inverse();
    let (w, h) = gr.projection.size();
    let uv: Vec<_> = points
        .iter()
        .map(|&p| {
            let q = view_from_world.transform_point3(p);
            (q.z > 0.0).then(|| gr.projection.project(q).unwrap().0)
        })
        .collect();
    if uv.iter().any(Option::is_none) {
        return false;
    }
    let uv: Vec<_> = uv.into_iter().flatten().collect();
    let beyond = [
        |q: glam::Vec2, _: f32, _: f32| q.x < -0.5,
        |q: glam::Vec2, w: f32, _: f32| q.x > w - 0.5,
        |q: glam::Vec2, _: f32, _: f32| q.y < -0.5,
        |q: glam::Vec2, _: f32, h: f32| q.y > h - 0.5,
    ];
    beyond
        .iter()
        .any(|edge| uv.iter().all(|&q| edge(q, w as f32, h as f32)))
}

fn corners(min: Vec3, max: Vec3) -> Vec<Vec3> {
    (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        })
        .collect()
}

fn compositor(objects: Vec<arlight_compositor::VirtualObject>, shadows: Shadows) -> Compositor {
    let c = CompositorConfig {
        shadows,
        // Only the shadowing is measured here (the bounce light has its own tests).
        indirect: false,
        ..config(objects)
    };
    Compositor::new(c).unwrap()
}

fn max_channel_diff(a: [u8; 3], b: [u8; 3]) -> i32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as i32 - y as i32).abs())
        .max()
        .unwrap()
}

// ---------------------------------------------------------------------------------------------
// 1. A real occluder outside the view.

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
    let (lo, hi) = (BOX_MIN - grow, BOX_MAX + grow);
    (0..=200).any(|i| {
        let q = p + light_1() * distance * i as f32 / 200.0;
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
        aux,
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
    let (distance, bias) = (c.config().real_shadow_distance, c.config().bias);
    let (w, h) = g.projection.size();
    let (mut shadowed, mut clear) = (Vec::new(), Vec::new());
    for v in 0..h {
        for u in 0..w {
            if *out.virtual_mask.get(u, v) == 0 {
                continue;
            }
            let p = g.world_point(u, v).unwrap();
            let n = world_from_view.transform_vector3(*g.normals.get(u, v));
            if n.dot(light_1()) > 0.2 && ray_meets_column(p, -0.02, distance, bias) {
                shadowed.push((u, v));
            } else if !ray_meets_column(p, 0.03, distance, bias) {
                clear.push((u, v));
            }
        }
    }
    let radius = c.config().sample_radius;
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

/// `shadows: directional` (measured): the box darkens the 133 lit sphere pixels in its shadow by
/// 94.9 levels of luma on average (at least 55) against no auxiliary buffer, and by 92.8 (at
/// least 48) against the same top view without the box; against the latter the 1442 sphere
/// pixels out of its shadow stay within a level but one (2 levels: the ambient term's SSDO also
/// sees the box) and all 691 of them beyond the SSDO's reach of the box are bit-identical.
/// Against no auxiliary buffer at all the clear pixels move by up to 9 levels (mean 0.45): the
/// top view also adds the sphere's own ambient occlusion (it is rasterised there too, and SSDO
/// counts everything under its top as solid) — not the box's doing.
#[test]
fn a_real_box_outside_the_view_shadows_a_visible_virtual_object_through_the_top_buffer() {
    let d = case_1(Shadows::Directional);
    assert!(d.shadowed >= 100 && d.far >= 300, "{d:?}");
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

/// A virtual sphere outside the frustum and the light it is placed against.
#[derive(Debug, Clone, Copy)]
struct Occluder {
    centre: Vec3,
    radius: f32,
    /// Unit direction toward the light.
    light: Vec3,
}

/// Light from −y (behind the camera) at elevation 20°, a 6 cm sphere just below the frustum's
/// bottom edge 1 cm above the floor: the near part of its shadow is in view, within the SSDO's
/// sample radius (0.25 m) of the sphere.
fn low_occluder() -> Occluder {
    let e = 20f32.to_radians();
    Occluder {
        centre: Vec3::new(0.0, -0.85, 0.07),
        radius: 0.06,
        light: Vec3::new(0.0, -e.cos(), e.sin()),
    }
}

/// Light from +x at elevation 45°, a 10 cm sphere 1.27 m up the light's ray from the floor's
/// origin, above the frustum's top edge: its shadow falls mid-image, far beyond the SSDO's
/// sample radius of the sphere.
fn high_occluder() -> Occluder {
    Occluder {
        centre: Vec3::new(0.9, 0.0, 0.9),
        radius: 0.1,
        light: Vec3::new(1.0, 0.0, 1.0).normalize(),
    }
}

fn scene_2() -> (GBuffer, GBuffer) {
    let k = intrinsics(160, 120, 150.0);
    let gr = gbuffer(k, look_at([0.0, -1.2, 1.0], [0.0, 0.0, 0.0]), &[FLOOR], 150);
    // The top view over the workspace in front of the camera: 1 cm pixels, the floor; both
    // occluders inside it.
    let top = top_view([0.2, -0.4], 2.0, 2.4, 240, &[FLOOR]);
    (gr, top)
}

/// Whether floor point `p`'s ray toward the light meets the sphere (its hard shadow).
fn in_hard_shadow(o: &Occluder, p: Vec3) -> bool {
    let oc = o.centre - p;
    let t = oc.dot(o.light);
    t > 0.0 && oc.length_squared() - t * t <= o.radius * o.radius
}

#[derive(Debug)]
struct Case2 {
    /// Visible virtual pixels.
    mask: usize,
    /// Pixels darker than the camera by > 1 level, and the summed darkening (levels of luma).
    darkened: usize,
    weight: f32,
    /// The darkest pixel, levels.
    max_darker: f32,
    /// Weighted centroid of the darkening on the floor, and of the hard shadow's visible part.
    centroid: Vec3,
    expected: Vec3,
    /// Visible floor pixels in the hard shadow, and their mean Id/Ic (the `shadow` buffer + 1).
    hard: usize,
    hard_factor: f32,
    /// Of the darkening weight, the fraction on pixels within 4 cm of the hard shadow.
    near_fraction: f32,
    /// Pixels changed by any amount (any channel).
    changed: usize,
    /// From the differential buffer T(R′d) − T(Rd) (= Id/Ic − 1): pixels below −0.001, the
    /// lowest value, and the centroid weighted by −(T(R′d) − T(Rd)).
    factor_below: usize,
    factor_min: f32,
    factor_centroid: Vec3,
}

fn case_2(o: &Occluder, shadows: Shadows, aux: bool) -> Case2 {
    let (gr, top) = scene_2();
    let c = compositor(
        vec![sphere("ball", o.centre.to_array(), o.radius, [0.8; 3])],
        shadows,
    );
    let input = CompositorInput {
        gr,
        aux: if aux { vec![top] } else { vec![] },
        light: directional_light(o.light, 0.5, 0.03),
    };
    let out = c.composite(&input).unwrap();
    let camera = input.gr.color.as_ref().unwrap();
    let gr = &input.gr;
    let (w, h) = gr.projection.size();
    let near = |p: Vec3| {
        // Within 4 cm of the hard shadow: some point of a 4 cm disc around p is in it.
        (0..16).any(|i| {
            let a = i as f32 * std::f32::consts::TAU / 16.0;
            (1..=2)
                .any(|r| in_hard_shadow(o, p + Vec3::new(a.cos(), a.sin(), 0.0) * 0.02 * r as f32))
        }) || in_hard_shadow(o, p)
    };
    let (mut darkened, mut weight, mut max_darker, mut sum) = (0, 0f32, 0f32, Vec3::ZERO);
    let (mut hard, mut hard_sum, mut hard_centroid, mut near_weight, mut changed) =
        (0, 0f32, Vec3::ZERO, 0f32, 0);
    let (mut below, mut lowest, mut f_sum, mut f_weight) = (0, 0f32, Vec3::ZERO, 0f32);
    for v in 0..h {
        for u in 0..w {
            let p = gr.world_point(u, v).unwrap();
            let d = luma(*camera.get(u, v)) - luma(*out.image.get(u, v));
            changed += usize::from(out.image.get(u, v) != camera.get(u, v));
            max_darker = max_darker.max(d);
            let delta = *out.shadow.get(u, v);
            lowest = lowest.min(delta);
            if delta < -1e-3 {
                below += 1;
            }
            if delta < 0.0 {
                f_sum -= p * delta;
                f_weight -= delta;
            }
            if d > 1.0 {
                darkened += 1;
                weight += d;
                sum += p * d;
                if near(p) {
                    near_weight += d;
                }
            }
            if in_hard_shadow(o, p) {
                hard += 1;
                hard_sum += 1.0 + *out.shadow.get(u, v);
                hard_centroid += p;
            }
        }
    }
    let out = Case2 {
        mask: out
            .virtual_mask
            .as_slice()
            .iter()
            .map(|&m| m as usize)
            .sum(),
        darkened,
        weight,
        max_darker,
        centroid: sum / weight.max(1e-6),
        expected: hard_centroid / hard.max(1) as f32,
        hard,
        hard_factor: hard_sum / hard.max(1) as f32,
        near_fraction: near_weight / weight.max(1e-6),
        changed,
        factor_below: below,
        factor_min: lowest,
        factor_centroid: f_sum / f_weight.max(1e-12),
    };
    println!("case 2, {o:?}, {shadows:?}, aux {aux}: {out:?}");
    out
}

#[test]
fn scene_2_is_as_described() {
    let (gr, top) = scene_2();
    for o in [low_occluder(), high_occluder()] {
        let (c, r) = (o.centre, o.radius);
        assert!(
            outside_frustum(&gr, &corners(c - r, c + r)),
            "{o:?} is outside the camera's view"
        );
        // Inside the top view, so it is rasterised there.
        let q = top.t_world_view.to_affine().inverse().transform_point3(c);
        let (uv, _) = top.projection.project(q).unwrap();
        let (w, h) = top.projection.size();
        assert!(
            uv.x - r * 100.0 > 0.0 && uv.x + r * 100.0 < w as f32 - 1.0,
            "{uv}"
        );
        assert!(
            uv.y - r * 100.0 > 0.0 && uv.y + r * 100.0 < h as f32 - 1.0,
            "{uv}"
        );
    }
}

/// `shadows: directional` (measured): the shadow rays meet the virtual meshes themselves, so both
/// spheres shadow the floor where the geometry says, with or without the top view (which adds
/// only the ambient term's occlusion):
/// - low sphere: 336 pixels darker by > 1 level (at most 7), Id/Ic 0.929 on the 276 pixels of
///   the hard shadow (lowest 0.907), centroid 4.6 mm from the hard shadow's (3.9 mm without the
///   top view), 99.9 % of the darkening within 4 cm of it;
/// - high sphere (a soft shadow: the 7° lamp is larger than the sphere's 4.5°): 387 pixels,
///   at most 4 levels, Id/Ic 0.960 in the hard shadow, centroid 8.7 mm off, 96.8 % within 4 cm.
///
/// Before the compositor's fix an object that no buffer saw (here: without the top view) cast
/// nothing in this mode: the frame was returned untouched as soon as no view saw the object.
#[test]
fn a_virtual_object_outside_the_view_shadows_the_visible_floor() {
    for aux in [true, false] {
        for o in [low_occluder(), high_occluder()] {
            let r = case_2(&o, Shadows::Directional, aux);
            assert_eq!(r.mask, 0, "the object itself is not visible");
            assert!(
                r.darkened >= 200 && r.weight > 500.0 && r.hard >= 200,
                "{r:?}"
            );
            assert!(r.centroid.distance(r.expected) < 0.02, "{r:?}");
            assert!(r.near_fraction > 0.9, "{r:?}");
            assert!(r.hard_factor < 0.98 && r.factor_min < -0.04, "{r:?}");
        }
        let low = case_2(&low_occluder(), Shadows::Directional, aux);
        assert!(low.hard_factor < 0.95 && low.factor_min < -0.08, "{low:?}");
    }
}

/// `shadows: sh` (the paper's SSDO) sees the virtual occluder only through the rasterised top
/// view — without it the composite is the camera image — and only within its sample radius:
/// - low sphere (0.13 m from the visible floor): a contact shadow at the image's bottom edge, 63
///   pixels with Id/Ic < 0.999, lowest 0.982, at most 1 level of luma, centred 4 cm nearer the
///   sphere than the hard shadow (Id/Ic 0.998 there on average): real but faint (a fifth of
///   `directional`'s strength);
/// - high sphere (1.27 m up the light's ray): nothing where its shadow truly falls (Id/Ic
///   exactly 1 there); instead 368 pixels darken by up to 12 % (9 levels) on the floor straight
///   below it (centroid x = 0.78 m, under the sphere at x = 0.9): SSDO's depth test counts
///   everything under the top view's surface as solid, so the column under a floating occluder
///   occludes the samples of the floor beneath it.
#[test]
fn the_papers_sh_shadows_see_the_virtual_object_outside_the_view_only_through_aux_and_nearby() {
    for o in [low_occluder(), high_occluder()] {
        let r = case_2(&o, Shadows::Sh, false);
        assert_eq!(r.changed, 0, "{r:?}");
        assert_eq!(r.mask, 0);
    }
    let low = case_2(&low_occluder(), Shadows::Sh, true);
    assert_eq!(low.mask, 0);
    assert!(low.factor_below > 20, "{low:?}");
    assert!((-0.05..-0.005).contains(&low.factor_min), "{low:?}");
    assert!(low.max_darker <= 2.0 && low.hard_factor < 1.0, "{low:?}");
    let o = low_occluder();
    assert!(
        low.factor_centroid.y < low.expected.y && low.factor_centroid.y > o.centre.y,
        "{low:?}"
    );
    let d = case_2(&o, Shadows::Directional, true);
    assert!(low.factor_min > d.factor_min / 3.0, "{low:?} vs {d:?}");

    let high = case_2(&high_occluder(), Shadows::Sh, true);
    assert_eq!(high.mask, 0);
    assert_eq!(high.hard_factor, 1.0, "{high:?}");
    assert!(high.factor_min < -0.05, "{high:?}");
    assert!(high.factor_centroid.x > 0.6, "{high:?}");
}
