//! The demo report's per-frame numbers, computed from what the graph published: how much of the
//! true surface each depth image covers and how far it is from the noiseless depth.
use arlight_core::DepthImage;

/// Depth quality of one image against the noiseless depth of the same frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthQuality {
    /// Fraction of true-surface pixels that have a depth.
    pub coverage: f64,
    /// Mean |z − z_true| over pixels where both exist, metres.
    pub mean_abs_error: f64,
}

/// Compares `depth` with `truth` (NaN = none in both), on the pixels where `only_where` has a
/// depth when given (like-for-like comparisons of two depth images on their common pixels).
pub fn depth_quality(
    depth: &DepthImage,
    truth: &DepthImage,
    only_where: Option<&DepthImage>,
) -> DepthQuality {
    let (mut surface, mut covered, mut err) = (0usize, 0usize, 0f64);
    for (i, (&z, &t)) in depth.as_slice().iter().zip(truth.as_slice()).enumerate() {
        let selected = only_where.is_none_or(|o| o.as_slice()[i].is_finite());
        if t.is_finite() && selected {
            surface += 1;
            if z.is_finite() {
                covered += 1;
                err += (z - t).abs() as f64;
            }
        }
    }
    DepthQuality {
        coverage: covered as f64 / surface.max(1) as f64,
        mean_abs_error: if covered > 0 {
            err / covered as f64
        } else {
            f64::NAN
        },
    }
}

/// Median of finite values (NaN when there are none).
pub fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len().is_multiple_of(2) {
        (v[m - 1] + v[m]) / 2.0
    } else {
        v[m]
    }
}

/// The `q` quantile (0..1, nearest rank) of finite values (NaN when there are none).
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::Image;

    #[test]
    fn quality_counts_coverage_and_error() {
        let truth = Image::from_vec(4, 1, vec![1.0, 1.0, 1.0, f32::NAN]).unwrap();
        let depth = Image::from_vec(4, 1, vec![1.01, f32::NAN, 0.97, 2.0]).unwrap();
        let q = depth_quality(&depth, &truth, None);
        assert!((q.coverage - 2.0 / 3.0).abs() < 1e-12);
        assert!((q.mean_abs_error - 0.02).abs() < 1e-6);
        assert!(depth_quality(&truth.map(|_| f32::NAN), &truth, None)
            .mean_abs_error
            .is_nan());
        let only = Image::from_vec(4, 1, vec![f32::NAN, 1.0, 1.0, 1.0]).unwrap();
        let q = depth_quality(&depth, &truth, Some(&only));
        assert!((q.mean_abs_error - 0.03).abs() < 1e-6, "pixel 0 left out");
    }

    #[test]
    fn median_even_odd_and_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0, f64::NAN]), 2.5);
        assert!(median(&[]).is_nan());
        let ten: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&ten, 0.9), 9.0);
        assert_eq!(percentile(&ten, 1.0), 10.0);
        assert!(percentile(&[f64::NAN], 0.5).is_nan());
    }
}
