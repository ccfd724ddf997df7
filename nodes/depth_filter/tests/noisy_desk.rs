//! Gr against the exact depth on a real-looking scene without Gv (the missing-Gv policy): the
//! Mitsuba desk (gray table on a gray floor, sphere, boxes, cylinder; 640×480) with Kinect-like
//! noise added deterministically (tests/common `sensor_depth`), and the demo's own Kinect-noise
//! rendering of the same scene (rendered into the build folder's cache when absent).
//!
//! Where the error comes from (the demo sequence, 10 of its 30 frames, medians per frame; the
//! report that started this was "Dc 7.3 mm, Gr 12.4 mm", Gr counted on every pixel it has):
//!
//! | paper's filter (`paper_exact`)          | Dc       | Gr       |
//! |-----------------------------------------|----------|----------|
//! | like for like (valid in Dc and Gr)      | 7.22 mm  | 5.53 mm  |
//! | … within 4 px of a depth edge           | 6.70 mm  | 13.76 mm |
//! | … elsewhere                             | 7.27 mm  | 5.12 mm  |
//! | filled holes (6722 px)                  | —        | 174 mm   |
//! | all pixels with a true depth            | 7.22 mm  | 12.49 mm |
//!
//! So Gr was never worse like for like; the 12.4 mm is the holes it fills (they lie at depth
//! edges, mostly projector shadows on the farther surface) plus D″ eroding near surfaces into
//! similar-gray ones behind them. Per pass: D″ alone 6.39 mm like for like (17.7 mm in the edge
//! band) and 126 mm on the 5389 holes it fills; D‴ alone on Dc 4.82 mm. D‴ after D″ filled
//! another 1333 holes D″ had no similar-intensity support for, at about 0.4 m each. Subsampling
//! D″'s 9×9 window to 5×5 costs 0.3 mm like for like (5.22 mm with the full window).
//! With the two fixes (D″'s depth guard, D‴ leaving D″'s holes): like for like 5.33 mm, edge
//! band 11.16 mm, filled holes 118 mm (5389 px), all pixels 8.46 mm, coverage 98.9 % (99.6 %).
//! Over all 30 frames: paper 5.53 / 13.66 / 174 / 12.41 mm, ours 5.33 / 9.92 / 115 / 8.41 mm.
//! The remaining hole error is holes between similar-intensity surfaces (a projector shadow on
//! the floor beside the blue box, whose luma is the floor's): the intensity test cannot tell.
mod common;

use arlight_core::{ColorImage, DepthImage, Image, Intrinsics, Se3, Stage};
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use common::sensor_depth;
use std::path::{Path, PathBuf};

/// TUM depth PNGs hold 1/5000 m.
const TUM_DEPTH_SCALE: f32 = 5000.0;

fn read_depth(path: &Path) -> DepthImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_luma16();
    let (w, h) = img.dimensions();
    DepthImage::from_u16(w, h, img.as_raw(), TUM_DEPTH_SCALE).expect("PNG size matches its data")
}

fn read_color(path: &Path) -> ColorImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_rgb8();
    let (w, h) = img.dimensions();
    Image::from_fn(w, h, |u, v| img.get_pixel(u, v).0)
}

/// Frame `index` of a TUM folder: (color path, depth path) from `associations.txt`.
fn frame_paths(dir: &Path, index: usize) -> (PathBuf, PathBuf) {
    let list = std::fs::read_to_string(dir.join("associations.txt")).expect("associations.txt");
    let line = list
        .lines()
        .filter(|l| !l.starts_with('#'))
        .nth(index)
        .expect("frame in the list");
    let f: Vec<&str> = line.split_whitespace().collect();
    (dir.join(f[1]), dir.join(f[3]))
}

/// Mean absolute depth errors (mm) of one filtered frame against the exact depth.
#[derive(Debug, Default, Clone, Copy)]
struct Errors {
    /// Dc on the pixels valid in both Dc and Gr.
    dc: f64,
    /// Gr on the same pixels (like for like).
    gr: f64,
    /// Gr on those of them within 4 px of a depth edge.
    gr_edge: f64,
    dc_edge: f64,
    /// Gr on the holes of Dc it filled, and how many.
    filled: f64,
    filled_count: usize,
}

/// Pixels within 4 px of a depth edge of `truth` (a 4-neighbour jump above 4 cm + 1 cm·z², the
/// growth keeping the far floor's steep slope out).
fn edge_band(truth: &DepthImage) -> Vec<bool> {
    let (w, h) = (truth.width() as i64, truth.height() as i64);
    let mut band = vec![false; truth.len()];
    for v in 0..h {
        for u in 0..w {
            let z = *truth.get(u as u32, v as u32);
            let jump = [(1, 0), (0, 1)].iter().any(|&(du, dv)| {
                truth
                    .get_checked(u + du, v + dv)
                    .is_some_and(|&n| (n - z).abs() > 0.04 + 0.01 * z * z)
            });
            if !jump {
                continue;
            }
            for y in (v - 4).max(0)..(v + 5).min(h) {
                for x in (u - 4).max(0)..(u + 5).min(w) {
                    band[(y * w + x) as usize] = true;
                }
            }
        }
    }
    band
}

fn errors(truth: &DepthImage, dc: &DepthImage, gr: &DepthImage) -> Errors {
    let band = edge_band(truth);
    let mut sums = [0f64; 5];
    let mut counts = [0usize; 3];
    for (i, ((&t, &c), &g)) in truth
        .as_slice()
        .iter()
        .zip(dc.as_slice())
        .zip(gr.as_slice())
        .enumerate()
    {
        if !t.is_finite() || !g.is_finite() {
            continue;
        }
        let e = (g - t).abs() as f64;
        if c.is_finite() {
            let ec = (c - t).abs() as f64;
            sums[0] += ec;
            sums[1] += e;
            counts[0] += 1;
            if band[i] {
                sums[2] += ec;
                sums[3] += e;
                counts[1] += 1;
            }
        } else {
            sums[4] += e;
            counts[2] += 1;
        }
    }
    let mm = |sum: f64, n: usize| sum / n.max(1) as f64 * 1e3;
    Errors {
        dc: mm(sums[0], counts[0]),
        gr: mm(sums[1], counts[0]),
        dc_edge: mm(sums[2], counts[1]),
        gr_edge: mm(sums[3], counts[1]),
        filled: mm(sums[4], counts[2]),
        filled_count: counts[2],
    }
}

fn filter(config: DepthFilterConfig, dc: &DepthImage, color: &ColorImage) -> DepthImage {
    let mut filter = DepthFilter::new(config).expect("valid config");
    let input = FilterInput {
        depth: dc.clone(),
        color: color.clone(),
        intrinsics: Intrinsics::kinect_vga(),
        t_world_camera: Se3::IDENTITY,
        volume: None,
    };
    filter.process(input).expect("consistent frame").depth
}

/// Runs the default and the paper's filter on each (truth, Dc, Ic) and prints the errors.
fn compare(name: &str, frames: &[(DepthImage, DepthImage, ColorImage)]) -> Vec<[Errors; 2]> {
    frames
        .iter()
        .enumerate()
        .map(|(n, (truth, dc, color))| {
            let [ours, paper] = [
                DepthFilterConfig::default(),
                DepthFilterConfig::paper_exact(),
            ]
            .map(|config| errors(truth, dc, &filter(config, dc, color)));
            eprintln!(
                "{name} frame {n}: like for like Dc {:.2} mm, Gr {:.2} (paper {:.2}); edge band \
                 Dc {:.2}, Gr {:.2} (paper {:.2}); filled {} px at {:.1} mm (paper {} px at {:.1})",
                ours.dc,
                ours.gr,
                paper.gr,
                ours.dc_edge,
                ours.gr_edge,
                paper.gr_edge,
                ours.filled_count,
                ours.filled,
                paper.filled_count,
                paper.filled
            );
            [ours, paper]
        })
        .collect()
}

fn mitsuba_dir() -> PathBuf {
    arlight_core::test_data::mitsuba_sequence()
}

/// The Mitsuba desk with Kinect-like noise (axial σ(z), projector shadows, dropouts), frames 0,
/// 14 and 29. Measured (default; paper-exact in brackets): like for like Dc 6.36 / 6.54 /
/// 5.12 mm → Gr 4.45 / 4.89 / 4.05 mm (4.82 / 5.74 / 5.26); edge band Dc 5.90 / 6.79 / 5.76 →
/// Gr 14.4 / 16.7 / 8.9 mm (20.4 / 27.1 / 19.9); filled 14130 / 13356 / 12196 px at 16.4 / 23.1
/// / 18.9 mm (26.3 / 33.7 / 30.0 mm on 14402 / 13599 / 12596 px). The edge band stays worse than
/// Dc: a median beside an edge sees one side only and returns that side's depth a few pixels'
/// slope away (see `arlight_depth_filter::denoise`).
#[test]
fn gr_does_not_worsen_like_for_like_depth_and_bounds_hole_fill_error_on_noisy_mitsuba() {
    let dir = mitsuba_dir();
    let frames: Vec<_> = [0, 14, 29]
        .into_iter()
        .map(|i| {
            let (color, depth) = frame_paths(&dir, i);
            let truth = read_depth(&depth);
            let dc = sensor_depth(&truth, 100 + i as u64);
            (truth, dc, read_color(&color))
        })
        .collect();
    for [ours, paper] in compare("mitsuba+noise", &frames) {
        assert!(ours.gr < 0.85 * ours.dc, "like for like {ours:?}");
        assert!(ours.gr <= paper.gr, "{ours:?} vs paper {paper:?}");
        assert!(ours.gr_edge < 0.8 * paper.gr_edge, "{ours:?} vs {paper:?}");
        assert!(ours.filled_count > 10_000, "{ours:?}");
        assert!(ours.filled < 30.0, "hole-fill error {ours:?}");
        assert!(ours.filled < 0.8 * paper.filled, "{ours:?} vs {paper:?}");
    }
}

/// The sequence of the report, the demo's (`arlight demo`) in the build folder's cache,
/// rendered by the test when absent.
#[test]
fn gr_does_not_worsen_like_for_like_depth_on_the_demo_kinect_sequence() {
    let dir = common::demo_sequence();
    let frames: Vec<_> = [0, 15]
        .into_iter()
        .map(|i| {
            let (color, depth) = frame_paths(&dir, i);
            let truth_path = depth.to_string_lossy().replace("/depth/", "/depth_gt/");
            let truth = read_depth(Path::new(&truth_path));
            (truth, read_depth(&depth), read_color(&color))
        })
        .collect();
    for [ours, paper] in compare("demo", &frames) {
        assert!(ours.gr < 0.8 * ours.dc, "like for like {ours:?}");
        assert!(ours.gr_edge < 0.95 * paper.gr_edge, "{ours:?} vs {paper:?}");
        assert!(ours.filled < 0.8 * paper.filled, "{ours:?} vs {paper:?}");
    }
}
