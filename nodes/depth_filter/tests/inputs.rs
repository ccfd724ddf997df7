//! Policies for missing, weak and bad inputs, through the public interface.
mod common;

use arlight_core::{GBuffer, Image, PixelSource, Projection, Se3, Stage};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterError, FilterInput, SetupError};
use common::*;
use glam::{DVec3, Vec2};

const W: u32 = 160;
const H: u32 = 120;

fn filter() -> DepthFilter {
    DepthFilter::new(DepthFilterConfig::default()).expect("valid")
}

fn frame(scene: &Scene, volume: Option<GBuffer>) -> FilterInput {
    let (truth, color) = scene.render();
    FilterInput {
        depth: sensor_depth(&truth, 11),
        color,
        intrinsics: camera(W, H),
        t_world_camera: Se3::IDENTITY,
        volume: volume.map(std::sync::Arc::new),
    }
}

fn count(gr: &GBuffer, which: PixelSource) -> usize {
    let mask = gr.source.as_ref().expect("Gr has a mask");
    mask.as_slice().iter().filter(|&&s| s == which).count()
}

#[test]
fn missing_gv_passes_dc_through_d2_d3_and_marks_everything_dynamic() {
    let scene = Scene::new(W, H);
    let gr = filter().process(frame(&scene, None)).expect("ok");
    let valid = gr.depth.valid_count();
    assert!(valid > W as usize * H as usize * 99 / 100, "{valid}");
    assert_eq!(count(&gr, PixelSource::Dynamic), valid);
    assert_eq!(count(&gr, PixelSource::Static), 0);
    assert_eq!(gr.color.as_ref().map(|c| c.width()), Some(W));
    // Normals come from the filtered depth: the wall faces the camera, slanted by 3 mm/pixel.
    let n = *gr.normals.get(120, 30);
    assert!(n.z < -0.9 && n.x > 0.1, "{n}");
}

#[test]
fn static_pixels_carry_the_volume_normal_and_positions_reach_the_world() {
    let scene = Scene::new(W, H);
    let t_world_camera = Se3::new(Default::default(), DVec3::new(1.0, 2.0, 3.0));
    let mut gv = volume(&scene, t_world_camera);
    let tilted = glam::Vec3::new(0.0, -0.6, -0.8);
    gv.normals = Image::filled(W, H, tilted);
    let mut input = frame(&scene, Some(gv));
    input.t_world_camera = t_world_camera;
    let gr = filter().process(input).expect("ok");
    assert!(count(&gr, PixelSource::Static) > 15_000);
    let mask = gr.source.as_ref().expect("mask");
    for (s, n) in mask.as_slice().iter().zip(gr.normals.as_slice()) {
        assert_eq!(*s == PixelSource::Static, *n == tilted);
    }
    let p = gr.world_point(80, 10).expect("wall");
    assert!((p.z - (3.0 + gr.depth.get(80, 10))).abs() < 1e-5);
    assert_eq!(gr.t_world_view, t_world_camera);
}

#[test]
fn weakly_supported_volume_is_treated_as_missing() {
    let scene = Scene::new(W, H);
    let mut gv = volume(&scene, Se3::IDENTITY);
    let weak = Rect {
        u0: 90,
        v0: 10,
        u1: 150,
        v1: 50,
    };
    let weights = gv.weights.as_mut().expect("weights");
    for (u, v) in weak.pixels() {
        weights.set(u, v, 1.0); // below the default min_weight = 2
    }
    let gr = filter().process(frame(&scene, Some(gv))).expect("ok");
    let mask = gr.source.as_ref().expect("mask");
    let strong_static = (20..60)
        .flat_map(|v| (95..145).map(move |u| (u, v)))
        .filter(|&(u, v)| *mask.get(u, v) == PixelSource::Static)
        .count();
    let weak_static = weak
        .eroded(5)
        .pixels()
        .filter(|&(u, v)| *mask.get(u, v) == PixelSource::Static)
        .count();
    assert!(strong_static > 0);
    assert_eq!(weak_static, 0);
}

#[test]
fn all_invalid_depth_is_filled_from_the_volume_or_stays_invalid() {
    let scene = Scene::new(W, H);
    let mut input = frame(&scene, Some(volume(&scene, Se3::IDENTITY)));
    input.depth = Image::filled(W, H, f32::NAN);
    // The default's trusted fill (merge.rs) fills no hole without measured support around it:
    // with no measurement at all, Gr has no depth.
    let gr = filter().process(input.clone()).expect("ok");
    assert_eq!(count(&gr, PixelSource::Invalid), (W * H) as usize);
    // The paper's eqs 1–3 take Dv wherever ΩI is empty.
    let mut paper = DepthFilter::new(DepthFilterConfig::paper_exact()).expect("valid");
    let gr = paper.process(input.clone()).expect("ok");
    assert_eq!(count(&gr, PixelSource::Invalid), 0);
    // All but the box's 4 corners, which D‴'s 3×3 median rounds onto the wall (so they are no
    // longer the volume's surface and are Dynamic).
    assert_eq!(count(&gr, PixelSource::Static), (W * H) as usize - 4);
    input.volume = None;
    let gr = filter().process(input).expect("ok");
    assert_eq!(gr.depth.valid_count(), 0);
    assert_eq!(count(&gr, PixelSource::Invalid), (W * H) as usize);
    assert!(gr.normals.as_slice().iter().all(|n| n.is_nan()));
}

#[test]
fn garbage_depths_are_missing_never_numbers() {
    let scene = Scene::new(W, H);
    let mut input = frame(&scene, Some(volume(&scene, Se3::IDENTITY)));
    for (i, z) in input.depth.as_mut_slice().iter_mut().enumerate() {
        *z = match i % 4 {
            0 => f32::INFINITY,
            1 => -1.0,
            2 => 0.0,
            _ => *z,
        };
    }
    if let Some(gv) = input.volume.as_mut().map(std::sync::Arc::make_mut) {
        gv.depth.as_mut_slice()[..W as usize * 10].fill(f32::NEG_INFINITY);
    }
    let gr = filter().process(input).expect("ok");
    let mask = gr.source.as_ref().expect("mask");
    for (&z, &s) in gr.depth.as_slice().iter().zip(mask.as_slice()) {
        assert!(z.is_nan() || (z.is_finite() && z > 0.0), "{z}");
        assert_eq!(z.is_nan(), s == PixelSource::Invalid);
    }
}

#[test]
fn mismatched_sizes_are_rejected_naming_both_sizes() {
    let scene = Scene::new(W, H);
    let mut input = frame(&scene, None);
    input.color = Image::filled(80, 60, [0; 3]);
    let err = filter().process(input).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("Ic (color) is 80x60 but the camera (intrinsics) is 160x120"),
        "{err}"
    );

    let small = Scene::new(80, 60);
    let mut gv = volume(&small, Se3::IDENTITY);
    gv.projection = Projection::Perspective(camera(80, 60));
    let err = filter().process(frame(&scene, Some(gv))).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("Gv depth is 80x60 but the camera"),
        "{err}"
    );

    let mut gv = volume(&scene, Se3::IDENTITY);
    gv.normals = Image::filled(W, 10, glam::Vec3::Z);
    let err = filter().process(frame(&scene, Some(gv))).unwrap_err();
    assert!(matches!(err, FilterError::Volume(_)), "{err}");

    let mut input = frame(&scene, None);
    input.depth = Image::filled(W, H + 1, 1.0);
    let err = filter().process(input).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("Dc (depth) is 160x121 but the camera (intrinsics) is 160x120"),
        "{err}"
    );
}

#[test]
fn orthographic_gv_is_rejected() {
    let scene = Scene::new(W, H);
    let mut gv = volume(&scene, Se3::IDENTITY);
    gv.view = "top".into();
    gv.projection = Projection::Orthographic {
        width: W,
        height: H,
        pixels_per_metre: Vec2::splat(100.0),
        cx: 80.0,
        cy: 60.0,
    };
    let err = filter().process(frame(&scene, Some(gv))).unwrap_err();
    assert_eq!(err, FilterError::NotPerspective { view: "top".into() });
}

#[test]
fn stage_is_named_after_its_config_section_and_rejects_a_bad_config() {
    assert_eq!(filter().name(), "depth_filter");
    let mut config = DepthFilterConfig::default();
    config.merge.k = 0;
    let err = DepthFilter::new(config).unwrap_err();
    assert!(
        matches!(&err, SetupError::Invalid(p) if p.key == "merge.k"),
        "{err}"
    );
}

#[test]
fn one_filter_serves_frames_of_changing_size() {
    let mut f = filter();
    for (w, h) in [(W, H), (64, 48), (W, H)] {
        let scene = Scene::new(w, h);
        let (truth, color) = scene.render();
        let gr = f
            .process(FilterInput {
                depth: truth,
                color,
                intrinsics: camera(w, h),
                t_world_camera: Se3::IDENTITY,
                volume: Some(volume(&scene, Se3::IDENTITY).into()),
            })
            .expect("ok");
        assert_eq!((gr.depth.width(), gr.depth.height()), (w, h));
        assert!(gr.validate().is_ok());
    }
}
