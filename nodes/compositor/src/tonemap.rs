//! Eq 13's tone mapper T: "a tone mapper [23] … based on the average intensity of each buffer",
//! because Rd and R′d are high dynamic range while Ic is a low dynamic range camera image.
//!
//! Reinhard et al.'s global operator (SIGGRAPH 2002, the paper's ref [23]): with the log-average
//! R̄ = exp(mean ln(δ + Rd)) over the real surfaces, Ls = a·R/R̄ and T(R) = Ls/(1 + Ls), key a.
//! One R̄ — Rd's — scales both buffers: with a separate average for R′d, inserting an object
//! would change T(R′d) − T(Rd) on every pixel of the frame, far from the object too, and
//! differential rendering's promise (pixels the object does not affect stay as they were) would
//! break.
use crate::config::ToneMap;

/// δ of the log-average (keeps black pixels from sending it to 0).
const DELTA: f32 = 1e-4;
/// Rd below which the `ratio` mode leaves a pixel unchanged (no shading to scale).
const MIN_RD: f32 = 1e-4;

/// The tone mapper of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToneMapper {
    kind: ToneMap,
    /// a/R̄ (Reinhard), 1 otherwise.
    scale: f32,
}

impl ToneMapper {
    /// The mapper of `kind` for a frame whose real Rd values are `rd` (non-finite ones skipped).
    pub fn new(kind: ToneMap, key: f32, rd: &[f32]) -> Self {
        let scale = match kind {
            ToneMap::Reinhard => {
                let (sum, n) = rd
                    .iter()
                    .filter(|r| r.is_finite())
                    .fold((0f64, 0usize), |(s, n), &r| {
                        (s + ((DELTA + r.max(0.0)) as f64).ln(), n + 1)
                    });
                let log_average = if n == 0 {
                    1.0
                } else {
                    (sum / n as f64).exp() as f32
                };
                key / log_average
            }
            ToneMap::Off | ToneMap::Ratio => 1.0,
        };
        Self { kind, scale }
    }

    /// T(R).
    #[inline]
    pub fn map(&self, r: f32) -> f32 {
        let r = r.max(0.0);
        match self.kind {
            ToneMap::Reinhard => {
                let l = self.scale * r;
                l / (1.0 + l)
            }
            ToneMap::Off | ToneMap::Ratio => r,
        }
    }

    /// The factor Id/Ic of eq 13, 1 + T(R′d) − T(Rd) (`ratio`: R′d/Rd), never negative; exactly
    /// 1 where R′d = Rd, and 1 where either is not finite (no surface, nothing to change).
    #[inline]
    pub fn factor(&self, rd: f32, rd_prime: f32) -> f32 {
        if !(rd.is_finite() && rd_prime.is_finite()) || rd == rd_prime {
            return 1.0;
        }
        match self.kind {
            ToneMap::Ratio if rd.max(0.0) < MIN_RD => 1.0,
            ToneMap::Ratio => (rd_prime.max(0.0) / rd).max(0.0),
            _ => (1.0 + self.map(rd_prime) - self.map(rd)).max(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reinhard_maps_the_log_average_to_key_over_one_plus_key() {
        let rd = [0.1f32, 0.4, f32::NAN];
        let t = ToneMapper::new(ToneMap::Reinhard, 0.18, &rd);
        let avg = ((0.1f32 + DELTA).ln() * 0.5 + (0.4f32 + DELTA).ln() * 0.5).exp();
        assert!((t.map(avg) - 0.18 / 1.18).abs() < 1e-5);
        assert!(t.map(1e6) < 1.0 && t.map(-1.0) == 0.0);
    }

    #[test]
    fn factor_is_one_where_nothing_changed_and_darkens_a_shadow() {
        for kind in [ToneMap::Reinhard, ToneMap::Off, ToneMap::Ratio] {
            let t = ToneMapper::new(kind, 0.18, &[0.3]);
            assert_eq!(t.factor(0.3, 0.3), 1.0);
            assert_eq!(t.factor(f32::NAN, 0.1), 1.0);
            let f = t.factor(0.3, 0.1);
            assert!((0.0..1.0).contains(&f), "{kind:?}: {f}");
        }
        assert!((ToneMapper::new(ToneMap::Ratio, 0.18, &[]).factor(0.4, 0.1) - 0.25).abs() < 1e-6);
    }
}
