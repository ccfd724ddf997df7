//! Fig. 3 (b), middle and bottom rows: "significant improvements in depth edges along the borders
//! of objects, such as the chair legs, which are neither well represented in Dc nor in Dv". On a
//! synthetic static scene with a thin pole, Gr's error at depth edges is compared with the raw
//! sensor's (Dc) and the volume's (Dv).
//!
//! - Scene (320×240, Kinect field of view, camera at rest): a slanted gray wall at 1.66–2.14 m, a
//!   red box at 1.5 m and a dark green pole 5 px (2.3 cm) wide at 1.2 m, the full image height:
//!   a chair leg or plant stem. Color has ±2 levels of noise.
//! - Dc: arlight-synth's Kinect-v1 noise (`noise::apply`: axial σ(z), 1/8-px disparity
//!   quantisation, 60 % dropout on depth edges, 4×4 block holes), no projector shadow.
//! - Dv: the real fusion stage (arlight-fusion, default 256³ TSDF over 2 m, ICP tracking) fed
//!   eight such frames (independent noise) from the same pose, raycast for the last one: what the
//!   volume gives, truncation band, trilinear silhouettes and weights included — not a model of it.
//! - Depth edge pixels: within 2 px (Chebyshev) of a true depth discontinuity, a 4-neighbour jump
//!   of more than 5 cm (4199 pixels; the pole's 1200 are all edge pixels).
//!
//! Measured (mean abs error on each image's own valid edge pixels, count in brackets; then on the
//! 3104 valid in Dc, Dv and Gr; then on the pole):
//!
//! | image                            | edge pixels       | like for like | pole             |
//! |----------------------------------|-------------------|---------------|------------------|
//! | Dc                               | 4.50 mm (3173)    | 4.49 mm       | 3.13 mm (909)    |
//! | Dv                               | 19.83 mm (4042)   | 12.64 mm      | 5.21 mm (1189)   |
//! | Gr, default                      | 2.36 mm (3594)    | 2.18 mm       | 1.94 mm (909)    |
//! | Gr, default with eqs 1–3's fill  | 3.18 mm (4199)    | 2.91 mm       | 4.52 mm (1200)   |
//! | Gr, `paper_exact`                | 3.23 mm (4199)    | 2.96 mm       | 4.52 mm (1200)   |
//!
//! Dv's edge error is the raycast's silhouettes (the pole's 2.3 cm are three voxels); the trusted
//! fill leaves the pole's edge dropouts (one-sided support) as holes rather than fill them at
//! 4.5 mm.
mod common;

use arlight_core::{DepthImage, Image, Se3, Stage};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use arlight_fusion::{Fusion, FusionConfig, FusionInput};
use arlight_synth::noise::{apply, DepthNoise};
use common::{camera, Rng};
use glam::DVec3;

const W: u32 = 320;
const H: u32 = 240;
const POLE: std::ops::Range<u32> = 200..205;
const EDGE_JUMP: f32 = 0.05;
const EDGE_RADIUS: i64 = 2;

fn box_contains(u: u32, v: u32) -> bool {
    (60..140).contains(&u) && (100..200).contains(&v)
}

fn truth() -> DepthImage {
    Image::from_fn(W, H, |u, v| {
        if POLE.contains(&u) {
            1.2
        } else if box_contains(u, v) {
            1.5
        } else {
            1.9 + 0.0015 * (u as f32 - 160.0)
        }
    })
}

fn color() -> arlight_core::ColorImage {
    let mut rng = Rng(0xc01);
    Image::from_fn(W, H, |u, v| {
        let base = if POLE.contains(&u) {
            [40, 90, 40]
        } else if box_contains(u, v) {
            [200, 60, 60]
        } else {
            [120, 120, 120]
        };
        let n = (rng.uniform() * 5.0) as i32 - 2;
        base.map(|c: i32| (c + n).clamp(0, 255) as u8)
    })
}

/// Pixels within EDGE_RADIUS of a 4-neighbour jump of more than EDGE_JUMP in `truth`.
fn edge_pixels(truth: &DepthImage) -> Vec<bool> {
    let (w, h) = (W as i64, H as i64);
    let mut band = vec![false; truth.len()];
    for v in 0..h {
        for u in 0..w {
            let z = *truth.get(u as u32, v as u32);
            let jump = [(1, 0), (0, 1)].iter().any(|&(du, dv)| {
                truth
                    .get_checked(u + du, v + dv)
                    .is_some_and(|&n| (n - z).abs() > EDGE_JUMP)
            });
            if jump {
                for y in (v - EDGE_RADIUS).max(0)..(v + EDGE_RADIUS + 1).min(h) {
                    for x in (u - EDGE_RADIUS).max(0)..(u + EDGE_RADIUS + 1).min(w) {
                        band[(y * w + x) as usize] = true;
                    }
                }
            }
        }
    }
    band
}

/// Mean abs error (mm) of `depth` on the selected pixels where it has a depth, and that count.
fn mae(depth: &DepthImage, truth: &DepthImage, select: impl Fn(usize) -> bool) -> (f64, usize) {
    let (mut sum, mut n) = (0f64, 0usize);
    for (i, (&z, &t)) in depth.as_slice().iter().zip(truth.as_slice()).enumerate() {
        if select(i) && z.is_finite() {
            sum += (z - t).abs() as f64;
            n += 1;
        }
    }
    (sum / n.max(1) as f64 * 1e3, n)
}

#[test]
fn fig3b_gr_has_lower_error_at_depth_edges_and_the_thin_pole_than_dc_and_dv() {
    let truth = truth();
    let color = color();
    let k = camera(W, H);
    let pose = Se3::new(Default::default(), DVec3::new(0.0, 0.0, -0.6));
    let cos_view = vec![1.0; truth.len()];
    let sensor = |seed| apply(DepthNoise::Kinect, &truth, &cos_view, &k, &|_| false, seed);
    let mut config = FusionConfig::default();
    config.aux.enabled = false;
    let mut fusion = Fusion::new(config).expect("default fusion config");
    let mut last = None;
    for seed in 1..=8 {
        let dc = sensor(seed);
        let out = fusion
            .fuse(FusionInput {
                depth: dc.clone(),
                intrinsics: k,
                first_pose: Some(pose),
                light_direction: None,
                color: None,
            })
            .expect("fusion runs");
        last = Some((dc, out));
    }
    let (dc, out) = last.expect("eight frames");
    let dv = out.gv.depth.clone();
    let gr = |config: DepthFilterConfig| {
        let mut filter = DepthFilter::new(config).expect("valid config");
        filter
            .process(FilterInput {
                depth: dc.clone(),
                color: color.clone(),
                intrinsics: k,
                t_world_camera: out.t_world_camera,
                volume: Some(std::sync::Arc::clone(&out.gv)),
            })
            .expect("consistent frame")
            .depth
    };
    let (ours, paper) = (
        gr(DepthFilterConfig::default()),
        gr(DepthFilterConfig::paper_exact()),
    );
    let mut untrusted = DepthFilterConfig::default();
    untrusted.merge.trusted_fill = false;
    let untrusted = gr(untrusted);

    let edge = edge_pixels(&truth);
    let pole = |i: usize| POLE.contains(&(i as u32 % W));
    let all_valid = |i: usize| {
        [&dc, &dv, &ours]
            .iter()
            .all(|d| d.as_slice()[i].is_finite())
    };
    let n_edge = edge.iter().filter(|&&e| e).count();
    let mut report = Vec::new();
    let images = [
        ("Dc", &dc),
        ("Dv", &dv),
        ("Gr", &ours),
        ("Gr paper", &paper),
        ("Gr, eqs 1–3 fill", &untrusted),
    ];
    for (name, img) in images {
        let own = mae(img, &truth, |i| edge[i]);
        let common = mae(img, &truth, |i| edge[i] && all_valid(i));
        let on_pole = mae(img, &truth, |i| edge[i] && pole(i));
        eprintln!(
            "{name:16}: edge pixels {:.2} mm on its {} of {n_edge} ({:.2} mm on the {} valid in \
             Dc, Dv and Gr); pole {:.2} mm on {}",
            own.0, own.1, common.0, common.1, on_pole.0, on_pole.1
        );
        report.push((own, common, on_pole));
    }
    let [dc_e, dv_e, gr_e] = [0, 1, 2].map(|i| report[i]);
    assert!(n_edge > 2000, "{n_edge} edge pixels");
    // Gr beats both inputs at the edges, on its own pixels and like for like.
    assert!(gr_e.0 .0 < dc_e.0 .0 && gr_e.0 .0 < dv_e.0 .0, "{report:?}");
    assert!(gr_e.1 .0 < dc_e.1 .0 && gr_e.1 .0 < dv_e.1 .0, "{report:?}");
    // And on the pole, which is thin enough for the volume to blur.
    assert!(gr_e.2 .0 < dc_e.2 .0 && gr_e.2 .0 < dv_e.2 .0, "{report:?}");
    // Without hiding the edges: Gr covers at least as many edge pixels as Dc.
    assert!(gr_e.0 .1 >= dc_e.0 .1, "{report:?}");
}
