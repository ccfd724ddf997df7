//! Shadows from a virtual occluder outside the camera's field of view (paper Fig. 1 middle),
//! in both shadow modes: a virtual sphere outside the frustum (one just below its bottom edge,
//! one high above its top edge) between the light and the visible real floor — the floor darkens
//! where the sphere's shadow falls, the sphere itself shows nowhere. `shadows: sh` (the paper's
//! SSDO) sees it only through the rasterised auxiliary buffer and only within its sample radius.
//! The numbers are in the tests' docs.
mod common;
use arlight_compositor::{CompositorInput, Shadows};
use arlight_core::image::luma;
use arlight_core::GBuffer;
use common::out_of_view::*;
use common::*;
use glam::Vec3;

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
        aux: if aux { vec![top] } else { vec![] }.into(),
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
/// - low sphere: 448 pixels darker by > 1 level (at most 48), Id/Ic 0.56 on the 276 pixels of
///   the hard shadow, centroid 0.6 mm from the hard shadow's, 98 % of the darkening within 4 cm
///   of it;
/// - high sphere (a soft shadow: the 7° lamp is larger than the sphere's 4.5°, and 1.27 m up
///   its penumbra is 30 cm wide): 705 pixels, at most 48 levels, Id/Ic 0.63 in the hard
///   shadow, centroid 5.7 mm off, 78 % within 4 cm.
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
            let near = if o.centre.z < 0.5 { 0.9 } else { 0.7 };
            assert!(r.near_fraction > near, "{r:?}");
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
/// - high sphere (1.27 m up the light's ray): nothing at all, neither where its shadow truly
///   falls nor in the column the top view hides under it (a virtual occluder counts only within
///   the sample radius of the pixel, `Occluders::with_reach`): beyond its reach the object
///   leaves the frame as the camera saw it.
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
    assert_eq!(high.changed, 0, "{high:?}");
}
