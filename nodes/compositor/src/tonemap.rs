//! How Rd and R′d change a real pixel: differential rendering in the fitted units (the default)
//! or eq 13's tone mapper T, "a tone mapper [23] … based on the average intensity of each
//! buffer", because Rd and R′d are high dynamic range while Ic is a low dynamic range image.
//!
//! Reinhard et al.'s global operator (SIGGRAPH 2002, the paper's ref [23]): with the log-average
//! R̄ = exp(mean ln(δ + Rd)) over the real surfaces, Ls = a·R/R̄ and T(R) = Ls/(1 + Ls), key a.
//! One R̄ — Rd's — scales both buffers: with a separate average for R′d, inserting an object
//! would change T(R′d) − T(Rd) on every pixel of the frame, far from the object too, and
//! differential rendering's promise (pixels the object does not affect stay as they were) would
//! break.
//!
//! `differential` is not eq 13 but differential rendering as Debevec (1998) defined it, in the
//! units the light was fitted in: Id = Ic + ρ·(R′d − Rd), the light the object takes away
//! times the pixel's albedo ρ relative to A_r — the same ρ = Ic/Rd, at most 1, that weights the
//! bounce light (eq 14, [`crate::indirect::relative_albedo`], which says why at most 1).
//! Where Ic = ρ·Rd it is Ic·R′d/Rd: a shadow that blocks 80 % of the light darkens the surface
//! by 80 %. Eq 13's compressive T darkens it far less (by 12 % at key 0.18 on a surface at the
//! log-average: T's slope there is a quarter of its value), so its shadows come out half as
//! dark as the path tracer's (docs/results.md, the AR suite's `tone_map` table). A pixel the
//! model leaves nearly unlit (Rd → 0, lit in Ic by light l does not explain) loses at most
//! what an A_r surface under Rd would have received, where Ic·R′d/Rd would turn it black.
use crate::config::ToneMap;
use glam::Vec3;

/// δ of the log-average (keeps black pixels from sending it to 0).
const DELTA: f32 = 1e-4;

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
            ToneMap::Differential => 1.0,
        };
        Self { kind, scale }
    }

    /// Reinhard's T(R).
    #[inline]
    fn map(&self, r: f32) -> f32 {
        let l = self.scale * r.max(0.0);
        l / (1.0 + l)
    }

    /// Whether Rd → R′d changes a pixel at all: not where they are equal or either is not
    /// finite (no surface, nothing to change).
    #[inline]
    pub fn changes(rd: f32, rd_prime: f32) -> bool {
        rd.is_finite() && rd_prime.is_finite() && rd != rd_prime
    }

    /// Id of a real pixel of linear colour `ic` and relative albedo `rho` (module docs), never
    /// negative: eq 13's Ic·(1 + T(R′d) − T(Rd)), or Ic + ρ·(R′d − Rd).
    #[inline]
    pub fn apply(&self, ic: Vec3, rho: Vec3, rd: f32, rd_prime: f32) -> Vec3 {
        if !Self::changes(rd, rd_prime) {
            return ic;
        }
        match self.kind {
            ToneMap::Reinhard => ic * (1.0 + self.map(rd_prime) - self.map(rd)).max(0.0),
            ToneMap::Differential => (ic + rho * (rd_prime.max(0.0) - rd.max(0.0))).max(Vec3::ZERO),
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
    fn leaves_unchanged_pixels_and_darkens_a_shadow() {
        let (ic, rho) = (Vec3::new(0.3, 0.2, 0.1), Vec3::new(1.0, 0.6, 0.3));
        for kind in [ToneMap::Reinhard, ToneMap::Differential] {
            let t = ToneMapper::new(kind, 0.18, &[0.3]);
            assert_eq!(t.apply(ic, rho, 0.3, 0.3), ic);
            assert_eq!(t.apply(ic, rho, f32::NAN, 0.1), ic);
            let id = t.apply(ic, rho, 0.3, 0.1);
            assert!(
                id.cmplt(ic).all() && id.cmpge(Vec3::ZERO).all(),
                "{kind:?}: {id}"
            );
        }
    }

    /// Differential rendering takes away what the shadow blocks: where Ic = ρ·Rd, Ic·R′d/Rd; a
    /// pixel brighter than the model explains loses only what an A_r surface would.
    #[test]
    fn differential_scales_by_the_light_left_and_bounds_the_loss() {
        let t = ToneMapper::new(ToneMap::Differential, 0.18, &[]);
        let rho = Vec3::new(0.8, 0.4, 0.2);
        let ic = rho * 0.5;
        let id = t.apply(ic, rho, 0.5, 0.1);
        assert!(id.abs_diff_eq(ic * 0.2, 1e-6), "{id}");
        // Rd = 0.01 against Ic = 0.5: ρ is 1, so 0.01 is lost, not all.
        let ic = Vec3::splat(0.5);
        let rho = crate::indirect::relative_albedo(ic, 0.01);
        assert_eq!(rho, Vec3::ONE);
        let id = t.apply(ic, rho, 0.01, 0.0);
        assert!(id.abs_diff_eq(Vec3::splat(0.49), 1e-6), "{id}");
        let ic = rho * 0.5;
        // Reinhard darkens the same 80 % shadow by far less.
        let r = ToneMapper::new(ToneMap::Reinhard, 0.18, &[0.5]).apply(ic, rho, 0.5, 0.1);
        assert!(r.x > 0.5 * ic.x, "{r}");
    }
}
