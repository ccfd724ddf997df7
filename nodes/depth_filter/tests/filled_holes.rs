//! The holes Gr fills, through the real fusion stage (arlight-fusion's Gv, weights and all), on
//! the Kinect-noise desk: the report "Gr 13.0 mm over all pixels vs Dc 7.2 mm, though 0.60 like
//! for like" came from the filled pixels. See `arlight_depth_filter::merge` for where their error
//! came from and what the trusted fill changed; this test holds the result.
//!
//! Sequences: the demo's own rendering (`arlight demo`'s cache in the build folder, rendered by
//! the test when absent) and the Mitsuba desk (always on disk) with tests/common's Kinect-like
//! noise. Every frame is fused in order from the true first pose; every third frame from the
//! third on is filtered.
mod common;

use arlight_core::{ColorImage, DepthImage, GBuffer, Image, Intrinsics, Se3, Stage};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use arlight_fusion::{Fusion, FusionConfig, FusionInput};
use glam::{DQuat, DVec3};
use std::path::{Path, PathBuf};

fn read_depth(path: &Path) -> DepthImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_luma16();
    let (w, h) = img.dimensions();
    DepthImage::from_u16(w, h, img.as_raw(), 5000.0).expect("PNG size matches its data")
}

fn read_color(path: &Path) -> ColorImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_rgb8();
    let (w, h) = img.dimensions();
    Image::from_fn(w, h, |u, v| img.get_pixel(u, v).0)
}

/// A TUM list's rows (comment lines dropped), split on whitespace.
fn rows(dir: &Path, name: &str) -> Vec<Vec<String>> {
    std::fs::read_to_string(dir.join(name))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(String::from).collect())
        .collect()
}

/// Mean absolute errors (mm) of the evaluated frames, averaged over them.
#[derive(Debug, Default, Clone, Copy)]
struct Errors {
    /// Dc on its valid pixels.
    dc: f64,
    /// Gr on Dc's valid pixels (like for like).
    like_for_like: f64,
    /// Gr on the holes of Dc it filled, and how many per frame.
    filled: f64,
    filled_px: f64,
    /// Gr on every pixel it has.
    all: f64,
}

/// One frame's (truth, Dc, Ic, Gv) for each evaluated frame of a sequence.
type Frame = (DepthImage, DepthImage, ColorImage, GBuffer);

/// Fuses the sequence in `dir`; `sensor(i, truth, file_depth)` gives frame i's Dc.
fn fused(
    dir: &Path,
    truth_of: impl Fn(&Path) -> DepthImage,
    sensor: impl Fn(usize, &DepthImage, DepthImage) -> DepthImage,
) -> Vec<Frame> {
    let poses = rows(dir, "groundtruth.txt");
    let mut config = FusionConfig::default();
    config.aux.enabled = false;
    let mut fusion = Fusion::new(config).expect("default fusion config");
    let mut frames = Vec::new();
    for (i, row) in rows(dir, "associations.txt").iter().enumerate() {
        let depth_path = dir.join(&row[3]);
        let truth = truth_of(&depth_path);
        let dc = sensor(i, &truth, read_depth(&depth_path));
        let t: Vec<f64> = poses[i][1..8].iter().map(|s| s.parse().unwrap()).collect();
        let pose = Se3::new(
            DQuat::from_xyzw(t[3], t[4], t[5], t[6]),
            DVec3::new(t[0], t[1], t[2]),
        );
        let out = fusion
            .fuse(FusionInput {
                depth: dc.clone(),
                intrinsics: Intrinsics::kinect_vga(),
                first_pose: Some(pose),
                light_direction: None,
                color: None,
            })
            .expect("fusion runs");
        if i % 3 == 0 && i > 0 {
            frames.push((
                truth,
                dc,
                read_color(&dir.join(&row[1])),
                std::sync::Arc::unwrap_or_clone(out.gv),
            ));
        }
    }
    frames
}

fn errors(config: DepthFilterConfig, frames: &[Frame]) -> Errors {
    let mut filter = DepthFilter::new(config).expect("valid config");
    let mut sum = Errors::default();
    for (truth, dc, color, gv) in frames {
        let gr = filter
            .process(FilterInput {
                depth: dc.clone(),
                color: color.clone(),
                intrinsics: Intrinsics::kinect_vga(),
                t_world_camera: Se3::IDENTITY,
                volume: Some(gv.clone().into()),
            })
            .expect("consistent frame")
            .depth;
        let mut s = [0f64; 4];
        let mut n = [0usize; 4];
        for ((&t, &c), &g) in truth
            .as_slice()
            .iter()
            .zip(dc.as_slice())
            .zip(gr.as_slice())
        {
            if !t.is_finite() {
                continue;
            }
            let mut add = |k: usize, z: f32| {
                s[k] += (z - t).abs() as f64;
                n[k] += 1;
            };
            if c.is_finite() {
                add(0, c);
            }
            if g.is_finite() {
                add(3, g);
                add(if c.is_finite() { 1 } else { 2 }, g);
            }
        }
        let mm = |k: usize| s[k] / n[k].max(1) as f64 * 1e3;
        sum.dc += mm(0);
        sum.like_for_like += mm(1);
        sum.filled += mm(2);
        sum.filled_px += n[2] as f64;
        sum.all += mm(3);
    }
    let k = frames.len() as f64;
    Errors {
        dc: sum.dc / k,
        like_for_like: sum.like_for_like / k,
        filled: sum.filled / k,
        filled_px: sum.filled_px / k,
        all: sum.all / k,
    }
}

/// Default and paper-exact filter on `frames`, printed; the default's bounds asserted, the filled
/// pixels' error below `filled_bound_mm` or, when `None`, below Dc's on its valid pixels.
fn check(name: &str, frames: &[Frame], filled_bound_mm: Option<f64>) {
    let ours = errors(DepthFilterConfig::default(), frames);
    let paper = errors(DepthFilterConfig::paper_exact(), frames);
    for (which, e) in [("default", ours), ("paper_exact", paper)] {
        eprintln!(
            "{name}, {which}: Dc {:.2} mm on its valid pixels; Gr like for like {:.2} mm \
             (ratio {:.3}), filled {:.0} px/frame at {:.1} mm, all pixels {:.2} mm",
            e.dc,
            e.like_for_like,
            e.like_for_like / e.dc,
            e.filled_px,
            e.filled,
            e.all
        );
    }
    // Over all its pixels Gr is better than the sensor on the sensor's own pixels.
    assert!(ours.all < ours.dc, "{ours:?}");
    assert!(ours.like_for_like < 0.7 * ours.dc, "{ours:?}");
    assert!(
        ours.like_for_like <= paper.like_for_like,
        "{ours:?} {paper:?}"
    );
    // Filled pixels: bounded, and far better than eqs 1–3's.
    assert!(ours.filled < filled_bound_mm.unwrap_or(ours.dc), "{ours:?}");
    assert!(ours.filled < 0.25 * paper.filled, "{ours:?} {paper:?}");
    assert!(ours.filled_px > 100.0, "some holes are filled: {ours:?}");
}

/// Measured (frames 3, 6, …, 27): Dc 6.80 mm; default: like for like 3.91 mm (ratio 0.576),
/// filled 1106 px/frame at 22.7 mm, all pixels 4.04 mm; paper_exact: 4.77 mm (0.701), 8682 px
/// at 183 mm, 13.72 mm. The filled pixels stay above Dc's error: most of what is left is Dv(p)
/// within 4 px of a depth edge (15–25 mm, the raycast's silhouettes), see `merge`.
#[test]
fn filled_holes_are_accurate_on_the_demo_kinect_sequence() {
    let dir = common::demo_sequence();
    let truth = |depth: &Path| {
        let path = depth.to_string_lossy().replace("/depth/", "/depth_gt/");
        read_depth(Path::new(&path))
    };
    let frames = fused(&dir, truth, |_, _, file| file);
    check("demo", &frames, Some(30.0));
}

/// Measured: Dc 6.26 mm; default: like for like 3.82 mm (0.611), filled 11228 px/frame at
/// 4.9 mm (below Dc's error: this noise model's holes are mostly dropouts inside surfaces and
/// 3-px shadows the volume has seen), all pixels 3.89 mm; paper_exact: 4.81 mm (0.768), 13267
/// px at 25.3 mm, 6.21 mm.
#[test]
fn filled_holes_are_accurate_on_the_noisy_mitsuba_desk() {
    let dir: PathBuf = arlight_core::test_data::mitsuba_sequence();
    let frames = fused(&dir, read_depth, |i, truth, _| {
        common::sensor_depth(truth, 100 + i as u64)
    });
    check("mitsuba+noise", &frames, None);
}
