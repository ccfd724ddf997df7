//! D″, the denoising pass (Section 4, eq 4): a joint bilateral median that moves depth edges onto
//! color edges, correcting the registration error between the depth and color images.
use crate::config::DenoiseConfig;
use crate::error::{same_size, FilterError};
use crate::window::{fit, par_rows, window_median, Scratch, Window};
use arlight_core::{DepthImage, Image};

/// The D″ pass with its parameters (k, λI, subsampling).
#[derive(Debug, Clone)]
pub struct JointBilateralMedian {
    window: Window,
    lambda_i: f32,
}

impl JointBilateralMedian {
    /// The window is subsampled from k×k to `subsample`² samples (the paper's 5×5), because the
    /// cost of this pass is gathering and selecting the median of every window sample at every
    /// pixel: 25 samples instead of the 81 of k = 8 is about 3× less work, and (for the WGSL twin)
    /// a 25-float array fits one invocation's registers. The noise the coarser sampling adds is
    /// what D‴'s small, unsubsampled median cleans up afterwards.
    pub fn new(config: &DenoiseConfig) -> Self {
        Self {
            window: Window::subsampled(config.k, config.subsample),
            lambda_i: config.lambda_i,
        }
    }

    /// D″(p) = median{D′(q) : q ∈ ΩI(p)} (eq 4) for every pixel p, including those D′ left
    /// missing: ΩI(p) is the (subsampled) window's pixels q with a valid D′(q) and
    /// |Ic(p) − Ic(q)| < λI, so a depth edge that lies off the color edge is voted back onto it.
    /// NaN where ΩI(p) is empty. `out` is resized to D′'s size if needed.
    pub fn denoise_d2(
        &self,
        d1: &DepthImage,
        intensity: &Image<f32>,
        out: &mut DepthImage,
        scratch: &mut Scratch,
    ) -> Result<(), FilterError> {
        same_size("Ic", intensity, "D′", d1)?;
        fit(out, d1.width(), d1.height(), f32::NAN);
        let i = intensity.as_slice();
        par_rows(out, &self.window, scratch, |u, v, samples| {
            let i_p = i[intensity.index(u, v)];
            window_median(&self.window, d1, u, v, samples, |q| {
                (i[q] - i_p).abs() < self.lambda_i
            })
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_is_taken_over_the_similar_intensity_samples_only() {
        // 5×1, k = 4 and no subsampling: the centre sees all five pixels.
        let d1 = Image::from_vec(5, 1, vec![1.0, 1.0, 1.0, 2.0, 2.0]).unwrap();
        let i = Image::from_vec(5, 1, vec![10.0, 10.0, 90.0, 90.0, 90.0]).unwrap();
        let pass = JointBilateralMedian::new(&DenoiseConfig {
            k: 4,
            lambda_i: 7.0,
            subsample: 5,
        });
        let mut out = Image::filled(5, 1, 0.0);
        pass.denoise_d2(&d1, &i, &mut out, &mut Scratch::new())
            .unwrap();
        // Pixel 2 has the bright color but the dark side's depth: voted onto the bright side.
        assert_eq!(out.as_slice(), &[1.0, 1.0, 2.0, 2.0, 2.0]);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let pass = JointBilateralMedian::new(&DenoiseConfig::default());
        let err = pass
            .denoise_d2(
                &Image::filled(4, 4, 1.0),
                &Image::filled(4, 5, 0.0),
                &mut Image::filled(4, 4, 0.0),
                &mut Scratch::new(),
            )
            .unwrap_err();
        assert!(
            err.to_string().starts_with("Ic is 4x5 but D′ is 4x4"),
            "{err}"
        );
    }
}
