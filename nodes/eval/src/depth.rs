//! Depth error of Gr and of the raw sensor depth Dc against the noiseless depth of the same frame
//! (synthetic datasets keep it in `depth_gt/`): does the depth filter improve on the sensor?
use crate::records::DepthErrors;
use arlight_core::DepthImage;

/// Mean |z − z_true| over pixels where `z`, the truth and every image in `also` have a depth;
/// `None` when no pixel qualifies or the sizes differ.
fn mean_abs(z: &DepthImage, truth: &DepthImage, also: &[&DepthImage]) -> Option<f64> {
    if z.width() != truth.width() || z.height() != truth.height() {
        return None;
    }
    let (mut sum, mut n) = (0f64, 0usize);
    for (i, (&a, &t)) in z.as_slice().iter().zip(truth.as_slice()).enumerate() {
        let shared = also
            .iter()
            .all(|o| o.as_slice().get(i).is_some_and(|v| v.is_finite()));
        if a.is_finite() && t.is_finite() && shared {
            sum += (a - t).abs() as f64;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// Gr's and Dc's errors, each over its own pixels and both over their common pixels.
pub fn depth_errors(gr: &DepthImage, dc: &DepthImage, truth: &DepthImage) -> DepthErrors {
    DepthErrors {
        gr_mean_abs_m: mean_abs(gr, truth, &[]),
        dc_mean_abs_m: mean_abs(dc, truth, &[]),
        gr_common_mean_abs_m: mean_abs(gr, truth, &[dc]),
        dc_common_mean_abs_m: mean_abs(dc, truth, &[gr]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::Image;

    #[test]
    fn errors_by_hand() {
        let nan = f32::NAN;
        let truth = Image::from_vec(4, 1, vec![1.0, 1.0, 1.0, nan]).unwrap();
        let dc = Image::from_vec(4, 1, vec![1.02, nan, 0.96, 2.0]).unwrap();
        let gr = Image::from_vec(4, 1, vec![1.01, 1.03, nan, 2.0]).unwrap();
        let e = depth_errors(&gr, &dc, &truth);
        let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() < 1e-6;
        assert!(close(e.gr_mean_abs_m, 0.02)); // (0.01 + 0.03) / 2
        assert!(close(e.dc_mean_abs_m, 0.03)); // (0.02 + 0.04) / 2
        assert!(close(e.gr_common_mean_abs_m, 0.01)); // pixel 0 only
        assert!(close(e.dc_common_mean_abs_m, 0.02));
        let none = Image::from_vec(4, 1, vec![nan; 4]).unwrap();
        assert_eq!(depth_errors(&none, &dc, &truth).gr_mean_abs_m, None);
    }
}
