//! The paper's Fig. 3 cases and the filter's accuracy floors, through the public interface, on
//! synthetic 160×120 frames (tests/common).
mod common;

use arlight_core::{GBuffer, PixelSource, Se3, Stage};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use common::*;
use glam::DVec3;

const W: u32 = 160;
const H: u32 = 120;

fn filter() -> DepthFilter {
    DepthFilter::new(DepthFilterConfig::default()).expect("the paper's config is valid")
}

fn pose() -> Se3 {
    Se3::new(Default::default(), DVec3::new(0.1, -0.2, 1.5))
}

fn run(scene_now: &Scene, dc_seed: u64, volume: Option<GBuffer>) -> GBuffer {
    let (truth, color) = scene_now.render();
    let input = FilterInput {
        depth: sensor_depth(&truth, dc_seed),
        color,
        intrinsics: camera(W, H),
        t_world_camera: pose(),
        volume: volume.map(std::sync::Arc::new),
    };
    filter().process(input).expect("consistent frame")
}

fn source(gr: &GBuffer, u: u32, v: u32) -> PixelSource {
    *gr.source.as_ref().expect("Gr has a mask").get(u, v)
}

/// Fig. 3 top row: the volume lags behind a moving paddle. In the first frame the paddle is at
/// its new place, Dv still has it at the old place.
#[test]
fn fig3a_lagging_volume_paddle_comes_from_the_sensor_without_a_ghost() {
    let before = Scene::new(W, H).with_paddle(10, 8);
    let now = Scene::new(W, H).with_paddle(110, 8);
    let gr = run(&now, 1, Some(volume(&before, pose())));

    let new_paddle = now.paddle.expect("paddle").eroded(2);
    let mut on_paddle = 0;
    let mut dynamic = 0;
    for (u, v) in new_paddle.pixels() {
        let z = *gr.depth.get(u, v);
        on_paddle += usize::from((z - PADDLE_Z).abs() < 0.01);
        dynamic += usize::from(source(&gr, u, v) == PixelSource::Dynamic);
    }
    let n = new_paddle.pixels().count();
    eprintln!("paddle: {on_paddle}/{n} within 1 cm of the paddle, {dynamic}/{n} Dynamic");

    let old_paddle = before.paddle.expect("paddle");
    let (mut ghosts, mut wall_ok, mut covered) = (0, 0, 0);
    for (u, v) in old_paddle.pixels() {
        let z = *gr.depth.get(u, v);
        ghosts += usize::from((z - PADDLE_Z).abs() < 0.25);
        wall_ok += usize::from((z - before.wall_z(u)).abs() < 0.02);
        covered += usize::from(z.is_finite());
    }
    let m = old_paddle.pixels().count();
    eprintln!(
        "old place: {ghosts}/{m} ghost pixels, {wall_ok}/{m} within 2 cm of the wall, {covered}/{m} \
         with a depth"
    );
    assert_eq!(on_paddle, n);
    assert_eq!(dynamic, n);
    assert_eq!(ghosts, 0);
    // Every depth there is the wall's. The trusted fill (merge.rs) leaves the few holes at the
    // old place's border where the stale volume still has the paddle and the wall around
    // is farther than it: a hole, not a ghost (the paper's eqs 1–3 fill them, all 480).
    assert_eq!(wall_ok, covered);
    assert!(covered * 100 >= m * 95, "{covered}/{m}");
}

/// Fig. 3 (b): holes in Dc on static geometry (shadows beside the box, dropouts) are filled from
/// Dv and marked Static.
#[test]
fn fig3b_holes_on_static_geometry_are_filled_from_the_volume() {
    let scene = Scene::new(W, H);
    let (truth, _) = scene.render();
    let dc = sensor_depth(&truth, 2);
    let gr = run(&scene, 2, Some(volume(&scene, pose())));

    let (mut holes, mut filled, mut from_volume, mut max_err, mut sum_err) = (0, 0, 0, 0f32, 0f32);
    for v in 0..H {
        for u in 0..W {
            if dc.get(u, v).is_finite() {
                continue;
            }
            holes += 1;
            let z = *gr.depth.get(u, v);
            if z.is_finite() {
                filled += 1;
                let err = (z - truth.get(u, v)).abs();
                max_err = max_err.max(err);
                sum_err += err;
            }
            from_volume += usize::from(source(&gr, u, v) == PixelSource::Static);
        }
    }
    let mean_err = sum_err / filled as f32;
    eprintln!(
        "holes {holes}: filled {filled}, Static {from_volume}, mean error {:.2} mm, max {:.2} mm",
        mean_err * 1e3,
        max_err * 1e3
    );
    assert!(holes > 1000, "the sensor model makes holes: {holes}");
    // The trusted fill (merge.rs) leaves a few holes with too little or one-sided support (the
    // paper's eqs 1–3 fill all of them).
    assert!(filled * 100 >= holes * 99, "{filled}/{holes}");
    assert!(from_volume * 100 >= filled * 98, "{from_volume}/{filled}");
    // Bound: the medians of D″/D‴ beside the box's edge see the slanted wall (3 mm per pixel) on
    // one side only, so they are biased by up to 3 pixels' worth of slant: 12 mm at most, 1.5 mm
    // on average.
    assert!(max_err < 0.012, "max error {max_err}");
    assert!(mean_err < 0.0015, "mean error {mean_err}");
}

/// The accuracy floor: MAE of Gr vs the noiseless depth below 0.7× that of noisy Dc.
#[test]
fn gr_is_more_accurate_than_the_noisy_sensor() {
    let scene = Scene::new(W, H).with_paddle(110, 8);
    let (truth, _) = scene.render();
    let dc = sensor_depth(&truth, 3);
    for (name, gv) in [
        ("lagging volume", Some(volume(&Scene::new(W, H), pose()))),
        ("no volume", None),
    ] {
        let gr = run(&scene, 3, gv);
        let (mut e_dc, mut e_gr, mut n) = (0f64, 0f64, 0usize);
        for ((&t, &c), &g) in truth
            .as_slice()
            .iter()
            .zip(dc.as_slice())
            .zip(gr.depth.as_slice())
        {
            if c.is_finite() {
                e_dc += (c - t).abs() as f64;
                e_gr += (g - t).abs() as f64;
                n += 1;
            }
        }
        let ratio = e_gr / e_dc;
        eprintln!(
            "{name}: MAE Dc {:.2} mm, Gr {:.2} mm, ratio {ratio:.3}",
            e_dc / n as f64 * 1e3,
            e_gr / n as f64 * 1e3
        );
        assert!(ratio <= 0.7, "{name}: ratio {ratio}");
    }
}
