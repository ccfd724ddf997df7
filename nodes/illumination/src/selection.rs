//! Which pixels of Gr become rows of T·l = Ic (Section 5.2), and their linear intensities.
//! A row is only as good as its geometry and its color: valid depth and normal, not saturated
//! (clipped shading) or black, optionally Static only (fused volume normals rather than per-frame
//! ones), no depth edge (the normal and the SSDO samples straddle two surfaces there) and no
//! grazing normal (its depth-derived normal is the noisiest).
//!
//! Normal balancing (ours): the fit recovers l as a function of the normal, but a view of a room
//! is mostly floor — one normal, thousands of pixels whose differences are lamp falloff, bounce
//! light and shadows, none of which a distant light explains. Left alone they outvote the few
//! pixels (a sphere, a box side) that actually constrain the direction. So candidates are binned
//! by normal, each bin gets an equal share of the M rows (water-filling: small bins keep all), and
//! every bin is weighted to the same total. Within a bin the rows are spread evenly over the
//! image in scan order.
//!
//! Static preference (ours): a Static pixel is the volume's surface with the volume's fused
//! normal Nv; a Dynamic one has the filter's per-frame depth, whose normals D″ bends toward the
//! image's isophotes (module [`crate::normals`]). A Static row weighs `static_weight` times a
//! Dynamic one, within its bin and across bins: a bin of Dynamic rows only gets 1/`static_weight`
//! of a Static bin's share. Across bins too, because the noisy normals of Dynamic pixels (a floor
//! beyond the volume, object rims) otherwise fill bins no Static pixel reached, each with a full
//! share. A frame with only Static or only Dynamic rows (no volume yet; true depth) is weighted as
//! if there were no preference.
use crate::config::IlluminationConfig;
use crate::normals::baseline_px;
use crate::solve::CHANNELS;
use crate::transfer::TransferMode;
use arlight_core::sh::fibonacci_sphere;
use arlight_core::{GBuffer, Intrinsics, PixelSource};
use glam::Vec3;
use rayon::prelude::*;

/// One row of the fit: a cell of the transfer grid, its intensities ([`CHANNELS`] order) and its
/// least-squares weight (mean 1 over a frame's rows when balanced).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub cell: (u32, u32),
    pub ic: [f32; CHANNELS],
    pub weight: f32,
}

/// Normal bins of the balancing (≈ 25° apart).
const NORMAL_BINS: usize = 64;

pub use arlight_core::image::srgb_to_linear;

/// Linear Rec. 709 luminance, r, g, b of an sRGB pixel: the right-hand sides of the fit.
pub fn linear_intensity(rgb: [u8; 3]) -> [f32; CHANNELS] {
    let [r, g, b] = rgb.map(srgb_to_linear);
    [0.2126 * r + 0.7152 * g + 0.0722 * b, r, g, b]
}

/// The samples of `gr` (perspective, with color) on `mode`'s grid, per the module's rules.
pub fn select_samples(
    gr: &GBuffer,
    intrinsics: &Intrinsics,
    mode: TransferMode,
    config: &IlluminationConfig,
) -> Vec<Sample> {
    let Some(color) = &gr.color else {
        return Vec::new();
    };
    let (w, h) = (gr.depth.width(), gr.depth.height());
    let (gw, gh) = mode.grid_size(w, h);
    let min_cos = config.max_view_angle_deg.to_radians().cos();
    let bins = NormalBins::new();
    let mut by_normal: Vec<Vec<Sample>> = vec![Vec::new(); NORMAL_BINS];
    // Rows in parallel (collected in row order, so the selection does not depend on the
    // schedule): at full size the candidates are every pixel, and each is binned by normal.
    let candidates: Vec<(usize, Sample)> = (0..gh)
        .into_par_iter()
        .flat_map_iter(|j| (0..gw).map(move |i| (i, j)))
        .filter_map(|(i, j)| {
            let (u, v) = mode.grid_pixel(i, j, w, h);
            let source = gr.source.as_ref().map(|s| *s.get(u, v));
            let usable = match source {
                Some(PixelSource::Invalid) => false,
                Some(PixelSource::Dynamic) | None => !config.static_only,
                Some(PixelSource::Static) => true,
            };
            let rgb = *color.get(u, v);
            let exposed =
                rgb.iter().all(|&c| c <= config.saturated) && rgb.iter().all(|&c| c > config.black);
            (usable
                && exposed
                && facing(gr, intrinsics, u, v, min_cos)
                && !on_edge(gr, intrinsics, u, v, config))
            .then(|| {
                let sample = Sample {
                    cell: (i, j),
                    ic: linear_intensity(rgb),
                    weight: if source == Some(PixelSource::Static) {
                        config.static_weight
                    } else {
                        1.0
                    },
                };
                (bins.nearest(*gr.normals.get(u, v)), sample)
            })
        })
        .collect();
    for (bin, sample) in candidates {
        by_normal[bin].push(sample);
    }
    balance(by_normal, config.max_samples as usize)
}

/// The [`NORMAL_BINS`] bin directions by coordinate, so that a normal's dot products with all
/// of them form one loop the compiler vectorises: at full size every pixel is binned, and 64
/// scalar dot products each were most of the selection's time.
struct NormalBins {
    x: [f32; NORMAL_BINS],
    y: [f32; NORMAL_BINS],
    z: [f32; NORMAL_BINS],
}

impl NormalBins {
    fn new() -> Self {
        let bins = fibonacci_sphere(NORMAL_BINS);
        Self {
            x: std::array::from_fn(|k| bins[k].x),
            y: std::array::from_fn(|k| bins[k].y),
            z: std::array::from_fn(|k| bins[k].z),
        }
    }

    /// The index of the bin direction closest to `n` (the largest n·b, `Vec3::dot`'s
    /// arithmetic; of equal ones, in `f32::total_cmp`'s order, the last).
    fn nearest(&self, n: Vec3) -> usize {
        let dots: [f32; NORMAL_BINS] =
            std::array::from_fn(|k| n.x * self.x[k] + n.y * self.y[k] + n.z * self.z[k]);
        (1..NORMAL_BINS).fold(0, |best, k| {
            if dots[k].total_cmp(&dots[best]).is_ge() {
                k
            } else {
                best
            }
        })
    }
}

/// At most `max` samples, an equal quota per bin (bins smaller than the quota keep all and pass
/// the rest on); every bin gets an equal share. A bin's share is scaled by its rows' weights
/// against the heaviest (Static rows count `static_weight` times a Dynamic one, in their bin and
/// across bins), and the frame's rows keep mean weight 1.
fn balance(bins: Vec<Vec<Sample>>, max: usize) -> Vec<Sample> {
    let mut sizes: Vec<usize> = bins.iter().map(Vec::len).filter(|&n| n > 0).collect();
    sizes.sort_unstable();
    let (mut quota, mut left, mut open) = (usize::MAX, max, sizes.len());
    for &n in &sizes {
        let share = left / open;
        if n > share {
            quota = share;
            break;
        }
        left -= n;
        open -= 1;
    }
    let kept: Vec<Vec<Sample>> = bins
        .into_iter()
        .filter(|b| !b.is_empty())
        .map(|b| spread(b, quota))
        .collect();
    let rows: usize = kept.iter().map(Vec::len).sum();
    let per_bin = rows as f32 / kept.len().max(1) as f32;
    // A bin's share is per_bin when every row in it is of the heaviest kind (Static), less in
    // proportion to its lighter rows: the Static preference holds across bins, not only within.
    let heaviest = kept.iter().flatten().map(|s| s.weight).fold(0.0, f32::max);
    let mut weighted: Vec<Sample> = kept
        .into_iter()
        .flat_map(|b| {
            let w = per_bin / (b.len() as f32 * heaviest);
            b.into_iter().map(move |s| Sample {
                weight: w * s.weight,
                ..s
            })
        })
        .collect();
    let sum: f32 = weighted.iter().map(|s| s.weight).sum();
    let mean_one = if sum > 0.0 {
        weighted.len() as f32 / sum
    } else {
        1.0
    };
    for s in &mut weighted {
        s.weight *= mean_one;
    }
    weighted
}

/// At most `max` of `items`, evenly spaced in their order.
fn spread<T: Copy>(items: Vec<T>, max: usize) -> Vec<T> {
    if items.len() <= max {
        return items;
    }
    (0..max).map(|k| items[k * items.len() / max]).collect()
}

/// Whether pixel (u, v) has a finite depth and a normal within the view-angle limit.
fn facing(gr: &GBuffer, k: &Intrinsics, u: u32, v: u32, min_cos: f32) -> bool {
    let z = *gr.depth.get(u, v);
    let n = *gr.normals.get(u, v);
    let ray = k.unproject(u as f32, v as f32, 1.0).normalize();
    z.is_finite() && z > 0.0 && n.is_finite() && -n.dot(ray) >= min_cos
}

/// Whether (u, v) is on or next to a depth discontinuity: a neighbour is missing, or the second
/// difference of inverse depth (exactly 0 on a plane under perspective) exceeds `max_edge`
/// relative to the pixel's own inverse depth.
fn on_edge(gr: &GBuffer, k: &Intrinsics, u: u32, v: u32, config: &IlluminationConfig) -> bool {
    let z = *gr.depth.get(u, v);
    let b = if config.normal_radius > 0.0 && z.is_finite() && z > 0.0 {
        baseline_px(config.normal_radius, k.fx, z)
    } else {
        1
    };
    let q = |du: i64, dv: i64| {
        gr.depth
            .get_checked(u as i64 + du, v as i64 + dv)
            .filter(|z| z.is_finite() && **z > 0.0)
            .map(|z| 1.0 / z)
    };
    let (Some(c), Some(l), Some(r), Some(t), Some(b)) =
        (q(0, 0), q(-b, 0), q(b, 0), q(0, -b), q(0, b))
    else {
        return true;
    };
    let curvature = (l + r - 2.0 * c).abs().max((t + b - 2.0 * c).abs());
    curvature > config.max_edge * c
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::{Image, Projection, Se3};
    use glam::Vec3;

    #[test]
    fn nearest_bin_is_the_largest_dot_product() {
        let bins = NormalBins::new();
        let directions = fibonacci_sphere(NORMAL_BINS);
        // Normals all over the sphere, and the bin directions themselves (exact ties with
        // nothing else, the largest dot product there being the bin's own).
        let normals = fibonacci_sphere(5000).into_iter().chain(directions.clone());
        for n in normals {
            let reference = (0..NORMAL_BINS)
                .max_by(|&a, &b| directions[a].dot(n).total_cmp(&directions[b].dot(n)))
                .unwrap();
            assert_eq!(bins.nearest(n), reference, "{n}");
        }
        assert_eq!(bins.nearest(directions[17]), 17);
    }

    fn plane(w: u32, h: u32) -> (GBuffer, Intrinsics) {
        let k = Intrinsics {
            width: w,
            height: h,
            fx: 20.0,
            fy: 20.0,
            cx: (w as f32 - 1.0) / 2.0,
            cy: (h as f32 - 1.0) / 2.0,
        };
        let gr = GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view: Se3::IDENTITY,
            depth: Image::filled(w, h, 1.0),
            normals: Image::filled(w, h, Vec3::NEG_Z),
            weights: None,
            color: Some(Image::filled(w, h, [128; 3])),
            source: Some(Image::filled(w, h, PixelSource::Static)),
        };
        (gr, k)
    }

    #[test]
    fn rejects_edges_borders_clipped_dynamic_and_keeps_at_most_m() {
        let (mut gr, k) = plane(20, 10);
        let mut config = IlluminationConfig::default();
        // Borders lack a neighbour: 18 × 8 interior pixels.
        assert_eq!(
            select_samples(&gr, &k, TransferMode::Full, &config).len(),
            18 * 8
        );
        // A step in depth at u = 10 removes the columns beside it.
        for v in 0..10 {
            for u in 10..20 {
                gr.depth.set(u, v, 1.5);
            }
        }
        let s = select_samples(&gr, &k, TransferMode::Full, &config);
        assert!(s.iter().all(|s| s.cell.0 != 9 && s.cell.0 != 10));
        assert_eq!(s.len(), 16 * 8);
        let color = gr.color.as_mut().unwrap();
        color.set(5, 5, [255, 100, 100]);
        color.set(6, 5, [0, 0, 9]);
        gr.source.as_mut().unwrap().set(7, 5, PixelSource::Dynamic);
        assert_eq!(
            select_samples(&gr, &k, TransferMode::Full, &config).len(),
            16 * 8 - 2
        );
        config.static_only = true;
        assert_eq!(
            select_samples(&gr, &k, TransferMode::Full, &config).len(),
            16 * 8 - 3
        );
        config.max_samples = 10;
        let s = select_samples(&gr, &k, TransferMode::Full, &config);
        assert_eq!(s.len(), 10);
        assert!(
            s.last().unwrap().cell.1 >= 7,
            "spread over the rows: {:?}",
            s.last()
        );
    }

    #[test]
    fn static_rows_outweigh_dynamic_ones_in_their_bin() {
        let (mut gr, k) = plane(8, 8);
        for u in 0..8 {
            gr.source.as_mut().unwrap().set(u, 3, PixelSource::Dynamic);
        }
        let config = IlluminationConfig::default();
        let s = select_samples(&gr, &k, TransferMode::Full, &config);
        let weight = |row| s.iter().find(|s| s.cell.1 == row).unwrap().weight;
        assert!((weight(2) / weight(3) - config.static_weight).abs() < 1e-5);
        let mean = s.iter().map(|s| s.weight).sum::<f32>() / s.len() as f32;
        assert!(
            (mean - 1.0).abs() < 1e-5,
            "one bin keeps mean weight 1: {mean}"
        );
    }

    #[test]
    fn a_bin_of_dynamic_rows_gets_a_static_weight_share_less() {
        // Two normals, each on half the image: the left half Static, the right half Dynamic and
        // tilted. Equal row counts, so with no preference the two bins would weigh the same.
        let (mut gr, k) = plane(8, 8);
        let tilted = Vec3::new(0.5, 0.0, -1.0).normalize();
        for v in 0..8 {
            for u in 4..8 {
                gr.source.as_mut().unwrap().set(u, v, PixelSource::Dynamic);
                gr.normals.set(u, v, tilted);
            }
        }
        let config = IlluminationConfig {
            max_edge: 1.0,
            ..Default::default()
        };
        let s = select_samples(&gr, &k, TransferMode::Full, &config);
        let share = |dynamic: bool| {
            s.iter()
                .filter(|s| (s.cell.0 >= 4) == dynamic)
                .map(|s| s.weight)
                .sum::<f32>()
        };
        let (fixed, moving) = (share(false), share(true));
        assert!(fixed > 0.0 && moving > 0.0);
        assert!(
            (fixed / moving - config.static_weight).abs() < 1e-3,
            "{fixed} / {moving}"
        );
        let mean = (fixed + moving) / s.len() as f32;
        assert!((mean - 1.0).abs() < 1e-5, "{mean}");
    }

    #[test]
    fn grazing_normals_are_dropped() {
        let (mut gr, k) = plane(8, 8);
        gr.normals
            .set(3, 3, Vec3::new(0.99, 0.0, -0.14).normalize());
        let config = IlluminationConfig::default();
        let s = select_samples(&gr, &k, TransferMode::Full, &config);
        assert!(!s.iter().any(|s| s.cell == (3, 3)));
        assert_eq!(s.len(), 6 * 6 - 1);
    }
}
