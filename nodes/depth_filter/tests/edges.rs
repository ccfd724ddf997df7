//! Depth edges follow color edges (D″) and speckles go (D‴), through the public interface.
mod common;

use arlight_core::{DepthImage, Image, PixelSource, Se3};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use common::*;

const W: u32 = 160;
const H: u32 = 120;

/// Pixels whose depth is on the other side of the box's color edge: box-colored pixels with a
/// depth nearer the wall than the box, and wall-colored ones nearer the box than the wall.
fn wrong_side(scene: &Scene, depth: &DepthImage) -> usize {
    let mut wrong = 0;
    for v in 0..H {
        for u in 0..W {
            let z = *depth.get(u, v);
            let nearer_box = (z - BOX_Z).abs() < (z - scene.wall_z(u)).abs();
            let is_box = scene.surface(u, v) == Surface::Box;
            wrong += usize::from(z.is_finite() && nearer_box != is_box);
        }
    }
    wrong
}

/// The registration error D″ corrects: the depth image is shifted 2 pixels right of the color.
#[test]
fn depth_edges_follow_color_edges_after_d2() {
    let scene = Scene::new(W, H);
    let (truth, color) = scene.render();
    let mut rng = Rng(7);
    let dc = Image::from_fn(W, H, |u, v| {
        *truth.get(u.saturating_sub(2), v) + kinect_sigma(BOX_Z) * rng.normal()
    });
    let before = wrong_side(&scene, &dc);
    let mut filter = DepthFilter::new(DepthFilterConfig::default()).expect("valid");
    let gr = filter
        .filter(FilterInput {
            depth: dc,
            color,
            intrinsics: camera(W, H),
            t_world_camera: Se3::IDENTITY,
            volume: None,
        })
        .expect("consistent frame");
    let after = wrong_side(&scene, &gr.depth);
    eprintln!("pixels on the wrong side of the color edge: Dc {before}, Gr {after}");
    // Two columns along both vertical edges of the 50-row box.
    assert_eq!(before, 200);
    assert!(after * 20 <= before, "{after}");
}

/// D‴ removes isolated speckles (flying pixels) that D″ alone keeps when λI isolates them.
#[test]
fn d3_removes_isolated_speckles() {
    let scene = Scene::new(W, H);
    let (truth, color) = scene.render();
    let mut dc = truth.clone();
    let mut color = color;
    let speckles = [(100, 20), (140, 100), (50, 70)];
    for &(u, v) in &speckles {
        dc.set(u, v, 0.6);
        // A speckle with its own color: D″'s intensity test keeps it, only D‴ can remove it.
        color.set(u, v, [0, 0, 255]);
    }
    let run = |enabled: bool| {
        let mut config = DepthFilterConfig::default();
        config.cleanup.enabled = enabled;
        let mut filter = DepthFilter::new(config).expect("valid");
        filter
            .filter(FilterInput {
                depth: dc.clone(),
                color: color.clone(),
                intrinsics: camera(W, H),
                t_world_camera: Se3::IDENTITY,
                volume: None,
            })
            .expect("consistent frame")
    };
    let (with_d3, without_d3) = (run(true), run(false));
    for &(u, v) in &speckles {
        assert_eq!(*without_d3.depth.get(u, v), 0.6);
        let z = *with_d3.depth.get(u, v);
        assert!((z - truth.get(u, v)).abs() < 0.01, "({u}, {v}): {z}");
        assert_eq!(
            *with_d3.source.as_ref().expect("mask").get(u, v),
            PixelSource::Dynamic
        );
    }
}
