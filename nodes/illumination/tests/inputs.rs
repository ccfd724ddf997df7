//! Bad and degenerate input through the stage: never NaN, confidence 0 where nothing is known,
//! errors naming the broken part; and a switched lamp followed within 10 frames.
mod common;

use arlight_core::sh::basis;
use arlight_core::shading_input::ShadingInputError;
use arlight_core::{GBuffer, Image, LightEstimate, PixelSource, Projection, Se3, Stage, Stamp};
use arlight_illumination::{
    IlluminationConfig, IlluminationError, IlluminationInput, LightEstimator, TransferConfig,
    TransferMode,
};
use common::{angle_deg, mitsuba_frames};
use glam::{Vec2, Vec3};

fn run(stage: &mut LightEstimator, gr: GBuffer, seconds: f64) -> LightEstimate {
    let input = IlluminationInput {
        t_world_camera: gr.t_world_view,
        gr: gr.into(),
        aux: Default::default(),
        stamp: Stamp::from_secs_f64(seconds),
    };
    stage.process(input).unwrap()
}

fn assert_finite(e: &LightEstimate) {
    let scalars = [e.intensity, e.residual, e.confidence];
    let mut all = e.sh_world.iter().chain(&e.ambient_sh_rgb).chain(&scalars);
    assert!(all.all(|v| v.is_finite()), "{e:?}");
    assert!(e.dominant_direction_world.is_finite() && e.dominant_direction_camera.is_finite());
}

#[test]
fn empty_all_dynamic_and_tiny_inputs_give_confidence_zero() {
    let frame = mitsuba_frames(2).swap_remove(0);
    let mut empty = frame.gr.clone();
    empty.depth.as_mut_slice().fill(f32::NAN);
    empty.normals.as_mut_slice().fill(Vec3::NAN);
    let mut stage = LightEstimator::new(IlluminationConfig::default()).unwrap();
    let e = run(&mut stage, empty, 0.0);
    assert_finite(&e);
    assert_eq!((e.confidence, e.sample_count), (0.0, 0));

    let mut dynamic = frame.gr.clone();
    dynamic.source = Some(dynamic.depth.map(|_| PixelSource::Dynamic));
    let config = IlluminationConfig {
        static_only: true,
        ..Default::default()
    };
    let e = run(&mut LightEstimator::new(config).unwrap(), dynamic, 0.0);
    assert_finite(&e);
    assert_eq!(e.confidence, 0.0);

    // A good frame, then one with too few samples: the estimate is kept but not trusted.
    let mut stage = LightEstimator::new(IlluminationConfig::default()).unwrap();
    assert!(run(&mut stage, frame.gr.clone(), 0.0).confidence > 0.0);
    let mut sparse = frame.gr.clone();
    sparse.color.as_mut().unwrap().as_mut_slice().fill([255; 3]);
    let e = run(&mut stage, sparse, 0.033);
    assert_finite(&e);
    assert_eq!(e.confidence, 0.0);
}

#[test]
fn a_single_normal_is_singular_but_finite() {
    let frame = mitsuba_frames(2).swap_remove(0);
    let mut flat = frame.gr.clone();
    // Every pixel the floor's normal, same gray: rank-1 T.
    let down = frame
        .gr
        .t_world_view
        .inverse()
        .to_affine()
        .transform_vector3(Vec3::Z);
    flat.normals = flat
        .depth
        .map(|z| if z.is_finite() { down } else { Vec3::NAN });
    flat.color.as_mut().unwrap().as_mut_slice().fill([120; 3]);
    let mut stage = LightEstimator::new(IlluminationConfig::default()).unwrap();
    let e = run(&mut stage, flat, 0.0);
    assert_finite(&e);
    assert!(e.confidence < 0.1, "{}", e.confidence);
}

#[test]
fn broken_buffers_are_errors_naming_the_part() {
    let frame = mitsuba_frames(2).swap_remove(0);
    let mut stage = LightEstimator::new(IlluminationConfig::default()).unwrap();
    let mut no_color = frame.gr.clone();
    no_color.color = None;
    let input = |gr: GBuffer, aux: Vec<GBuffer>| IlluminationInput {
        t_world_camera: Se3::IDENTITY,
        gr: gr.into(),
        aux: aux.into(),
        stamp: Stamp::default(),
    };
    let err = stage.process(input(no_color, vec![])).unwrap_err();
    assert!(
        matches!(
            err,
            IlluminationError::Input(ShadingInputError::NoColor { .. })
        ),
        "{err}"
    );
    let mut ortho = frame.gr.clone();
    ortho.projection = Projection::Orthographic {
        width: 160,
        height: 120,
        pixels_per_metre: Vec2::ONE,
        cx: 0.0,
        cy: 0.0,
    };
    assert!(matches!(
        stage.process(input(ortho, vec![])),
        Err(IlluminationError::Input(
            ShadingInputError::NotPerspective { .. }
        ))
    ));
    let mut aux = frame.gr.clone();
    aux.view = "top".into();
    aux.depth = Image::filled(3, 3, 1.0);
    let err = stage
        .process(input(frame.gr.clone(), vec![aux]))
        .unwrap_err();
    assert!(
        err.to_string().contains("auxiliary buffer #0 (`top`)"),
        "{err}"
    );
    let bad = IlluminationConfig {
        transfer: TransferConfig {
            sample_radius: -1.0,
            ..TransferConfig::default()
        },
        ..Default::default()
    };
    let err = LightEstimator::new(bad).unwrap_err();
    assert!(err.to_string().contains("transfer.sample_radius"), "{err}");
}

#[test]
fn a_switched_lamp_is_followed_within_ten_frames() {
    // The Mitsuba geometry lit by our own transfer (T·l, albedo 0.6): lamp A for 10 frames,
    // then lamp B. The filter restarts at the switch (module `temporal`), so the estimate is
    // within 1° of B from the switch's first frame on (measured: 0.0–0.1° every frame).
    let frames = mitsuba_frames(2);
    let mut stage = LightEstimator::new(IlluminationConfig::default()).unwrap();
    let (lamp_a, lamp_b) = (
        Vec3::new(-0.45, -0.45, 0.77).normalize(),
        Vec3::new(0.6, -0.3, 0.74).normalize(),
    );
    let mut last = Vec::new();
    for (i, f) in frames.iter().take(20).enumerate() {
        let lamp = if i < 10 { lamp_a } else { lamp_b };
        let mut l = basis(lamp).map(|y| 1.2 * y);
        l[0] += 0.1 * 3.5449;
        let t = stage
            .transfer()
            .transfer_image(&f.gr, &[], TransferMode::Full);
        let mut gr = f.gr.clone();
        gr.color = Some(t.map(|t| {
            let v: f32 = t.iter().zip(&l).map(|(a, b)| a * b).sum::<f32>() * 0.6;
            [common::linear_to_srgb(if v.is_finite() { v } else { 0.0 }); 3]
        }));
        let e = run(&mut stage, gr, f.stamp.secs_f64());
        last.push(angle_deg(e.dominant_direction_world, lamp));
    }
    eprintln!("error to the active lamp per frame: {last:.1?}");
    assert!(last[9] < 1.0, "lamp A: {}", last[9]);
    assert!(
        last[10..].iter().all(|&e| e < 1.0),
        "lamp B from the switch on: {last:?}"
    );
}
