//! The top-level `transfer` section of a parameter file: the sampling of the radiance transfer T
//! (eqs 6–9) and the real scene's mean albedo A_r. The light estimate fits l to Ic through T
//! (eq 6), and the compositor renders Rd = T·l and R′d = T′·l with the same sampling (eq 13):
//! a T′ sampled with other directions, another radius or another A_r than the T that l was
//! fitted with shades the virtual objects in a light that was never estimated. So both stages
//! read this one section, as their key `transfer` (also the prefix of their ROS parameters,
//! `transfer.n_directions`, …).
//!
//! ```yaml
//! transfer:
//!   n_directions: 64          # N of eqs 6–9
//!   seed: 1                   # of the jittered directions and the per-block displacements
//!   sample_radius: 0.25       # metres, largest |yj − x|
//!   bias: 0.03                # metres; sj must be this far in front of yj to occlude
//!   visibility: continuous    # eq 8 (K/χ) | binary
//!   reference_albedo: 0.5     # A_r of the real surfaces
//! ```
use crate::directions::SamplingPattern;
use crate::hull::HullError;
use crate::transfer::RadianceTransfer;
use crate::visibility::VisibilityMode;
use arlight_core::config::{ConfigError, ConfigFile, InvalidParameter};
use serde::{Deserialize, Serialize};

/// The section's name in a parameter file.
pub const SECTION: &str = "transfer";

/// The whole `transfer` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransferConfig {
    /// N sampling directions over the sphere (about half face any normal).
    pub n_directions: u32,
    /// Seed of the jittered directions and the per-block displacements.
    pub seed: u64,
    /// Largest displacement |yj − x| in metres.
    pub sample_radius: f32,
    /// Metres by which sj must be in front of yj to occlude in the depth test of eqs 7–8. It
    /// covers depth noise and quantisation: below the noise of Gr's filtered Kinect depth, a
    /// plane occludes itself and the fit reads the false shadow as light from elsewhere.
    pub bias: f32,
    pub visibility: VisibilityMode,
    /// A_r, the real surfaces' mean albedo. The fit returns A_r·l (the real albedo absorbed into
    /// l); a real surface sends the share A_r of the light it receives on as bounce light (eq 10)
    /// in the strength fit (module `direct`), and a virtual surface of albedo A_v is shaded with
    /// (A_v/A_r)·T′·l (the compositor's module docs).
    pub reference_albedo: f32,
}

impl Default for TransferConfig {
    fn default() -> Self {
        Self {
            n_directions: 64,
            seed: 1,
            sample_radius: 0.25,
            bias: 0.03,
            visibility: VisibilityMode::Continuous,
            reference_albedo: 0.5,
        }
    }
}

impl TransferConfig {
    /// Reads the `transfer` section of `file` and validates it; errors name the file and the
    /// full key, e.g. `transfer.bias`.
    pub fn from_file(file: &ConfigFile) -> Result<Self, ConfigError> {
        file.validated_section(SECTION, Self::validate)
    }

    /// Rejects values neither stage can work with, naming the first offending key.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        let check = |ok, key, value: &dyn ToString, reason| {
            InvalidParameter::check(SECTION, ok, key, value.to_string(), reason)
        };
        check(
            (8..=4096).contains(&self.n_directions),
            "n_directions",
            &self.n_directions,
            "between 8 and 4096 directions",
        )?;
        check(
            self.sample_radius.is_finite() && self.sample_radius > 0.0,
            "sample_radius",
            &self.sample_radius,
            "a radius in metres, finite and positive",
        )?;
        check(
            self.bias.is_finite() && self.bias >= 0.0,
            "bias",
            &self.bias,
            "a depth in metres, finite and not negative",
        )?;
        check(
            self.reference_albedo > 0.0 && self.reference_albedo <= 1.0,
            "reference_albedo",
            &self.reference_albedo,
            "an albedo in (0, 1]",
        )
    }

    /// The N directions of eqs 6–9 and their displacements.
    pub fn pattern(&self) -> Result<SamplingPattern, HullError> {
        SamplingPattern::new(self.n_directions as usize, self.seed)
    }

    /// T of eqs 6–8 with this sampling: the same for the light fit and for Rd and R′d.
    pub fn radiance_transfer(&self) -> Result<RadianceTransfer, HullError> {
        Ok(RadianceTransfer::new(
            self.pattern()?,
            self.sample_radius,
            self.bias,
            self.visibility,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let c = TransferConfig::default();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(
            (c.n_directions, c.visibility),
            (64, VisibilityMode::Continuous)
        );
        assert_eq!(c.radiance_transfer().unwrap().pattern().len(), 64);
    }

    #[test]
    fn impossible_values_are_rejected_naming_the_key() {
        type Spoil = fn(&mut TransferConfig);
        let cases: [(&str, Spoil); 6] = [
            ("n_directions", |c| c.n_directions = 4),
            ("n_directions", |c| c.n_directions = 5000),
            ("sample_radius", |c| c.sample_radius = 0.0),
            ("bias", |c| c.bias = -1.0),
            ("bias", |c| c.bias = f32::NAN),
            ("reference_albedo", |c| c.reference_albedo = 1.5),
        ];
        for (key, spoil) in cases {
            let mut c = TransferConfig::default();
            spoil(&mut c);
            let err = c.validate().unwrap_err();
            assert_eq!(err.key, key);
            assert!(err.to_string().starts_with(&format!("transfer.{key} = ")));
        }
    }
}
