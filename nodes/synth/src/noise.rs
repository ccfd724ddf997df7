//! Kinect-v1-like depth noise, applied to the exact depth: the effects the paper's depth filter
//! (Section 4) exists to repair — holes at depth edges, at grazing angles and in the projector's
//! shadow, small random holes, axial noise growing with z² and disparity quantisation.
//! Magnitudes follow Khoshelham & Elberink (2012) and Nguyen, Izadi & Lovell (2012).
use crate::error::SynthError;
use crate::rng::Rng;
use arlight_core::{DepthImage, Image, Intrinsics};
use glam::Vec3;

/// Projector–camera baseline of the Kinect v1 (metres), along the camera's +x.
pub const BASELINE_M: f32 = 0.075;
/// Disparity is measured in 1/8 pixel steps.
const SUBPIXEL: f32 = 8.0;
/// Depth jump between 4-neighbours that counts as a depth edge (metres).
const EDGE_JUMP_M: f32 = 0.04;
/// Probability that a pixel on a depth edge has no measurement.
const EDGE_DROP: f32 = 0.6;
/// Below this |cos| between view ray and normal (≈ 78°) the pattern is too stretched to match.
const GRAZING_COS: f32 = 0.2;
/// Holes: fraction of 4×4 blocks that are missing.
const HOLE_BLOCK_FRACTION: f32 = 0.003;

/// Which depth noise to add.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthNoise {
    #[default]
    None,
    Kinect,
}

impl std::str::FromStr for DepthNoise {
    type Err = SynthError;
    fn from_str(s: &str) -> Result<Self, SynthError> {
        match s {
            "none" => Ok(Self::None),
            "kinect" => Ok(Self::Kinect),
            _ => Err(SynthError::UnknownNoise { name: s.into() }),
        }
    }
}

/// Axial standard deviation at depth z (Nguyen et al. 2012, eq. 6): 1.2 mm + 1.9 mm·(z − 0.4)².
pub fn axial_sigma(z: f32) -> f32 {
    0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)
}

/// The sensor depth for exact depth `truth`. `cos_view` is |cos| between each pixel's ray and the
/// surface normal; `projector_shadowed(p)` says whether camera-frame point p is hidden from the
/// projector.
pub fn apply(
    model: DepthNoise,
    truth: &DepthImage,
    cos_view: &[f32],
    k: &Intrinsics,
    projector_shadowed: &(dyn Fn(Vec3) -> bool + Sync),
    seed: u64,
) -> DepthImage {
    if model == DepthNoise::None {
        return truth.clone();
    }
    let (w, h) = (truth.width(), truth.height());
    let bf = BASELINE_M * k.fx;
    Image::from_fn(w, h, |u, v| {
        let z = *truth.get(u, v);
        if !z.is_finite() {
            return f32::NAN;
        }
        let i = truth.index(u, v);
        let mut rng = Rng::new(seed, 1, i as u64, 1);
        let edge = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
            .iter()
            .any(|(du, dv)| {
                truth
                    .get_checked(u as i64 + du, v as i64 + dv)
                    .is_some_and(|n| !n.is_finite() || (n - z).abs() > EDGE_JUMP_M)
            });
        let block = Rng::new(seed, 2, ((v / 4) * w.div_ceil(4) + u / 4) as u64, 2).next_f32();
        let dropped = (edge && rng.next_f32() < EDGE_DROP)
            || cos_view[i] < GRAZING_COS
            || block < HOLE_BLOCK_FRACTION
            || projector_shadowed(k.unproject(u as f32, v as f32, z));
        if dropped {
            return f32::NAN;
        }
        let noisy = z + axial_sigma(z) * rng.normal();
        // Disparity quantisation: d = b·f/z measured in 1/8 px.
        let d = (bf / noisy * SUBPIXEL).round() / SUBPIXEL;
        if d > 0.0 {
            bf / d
        } else {
            f32::NAN
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinect_noise_is_small_quantised_and_drops_edges() {
        let k = Intrinsics {
            width: 32,
            height: 32,
            ..Intrinsics::kinect_vga()
        };
        // A step from 1.5 m to 2.5 m at u = 16.
        let truth = Image::from_fn(32, 32, |u, _| if u < 16 { 1.5 } else { 2.5 });
        let cos = vec![1.0; 1024];
        let noisy = apply(DepthNoise::Kinect, &truth, &cos, &k, &|_| false, 3);
        let bf = BASELINE_M * k.fx;
        let mut dropped_edge = 0;
        for v in 0..32 {
            for u in 1..31 {
                let (t, n) = (*truth.get(u, v), *noisy.get(u, v));
                if u == 15 || u == 16 {
                    dropped_edge += n.is_nan() as u32;
                    continue;
                }
                if n.is_finite() {
                    assert!((n - t).abs() < 5.0 * axial_sigma(t) + t * t / bf / SUBPIXEL);
                    let steps = bf / n * SUBPIXEL;
                    assert!((steps - steps.round()).abs() < 1e-2, "{steps}");
                }
            }
        }
        assert!(dropped_edge > 20, "{dropped_edge}");
        let none = apply(DepthNoise::None, &truth, &cos, &k, &|_| false, 3);
        assert_eq!(none, truth);
        assert!("fuzzy".parse::<DepthNoise>().is_err());
    }
}
