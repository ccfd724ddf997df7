//! The `illumination` section of a parameter file (Section 5.1–5.2). Defaults: the paper's
//! continuous K (eq 8), auxiliary buffers and full sampling; our directional + ambient readout
//! rather than the paper's band-1 direction (`readout: band1`), which the higher bands of a single
//! view alias (module `readout`); and, where the paper gives no value, the setting the evaluation
//! suite measured best (docs/results.md, `arlight eval --suite default`). A missing key means the
//! default, a misspelt one is an error naming it. The sampling of T (N, radius, bias, visibility)
//! and A_r are the top-level `transfer` section, shared with the compositor
//! ([`crate::transfer_config`]).
//!
//! ```yaml
//! illumination:
//!   mode: full                # full | fast (4×4 subsampling, OursFast)
//!   use_aux: true             # test yj against the auxiliary buffers too
//!   max_samples: 2000         # M rows of T per frame
//!   max_edge: 0.005           # relative second difference of 1/z that marks a depth edge
//!   normal_radius: 0.01       # metres, baseline of normals and edge test (0 = Gr's normals)
//!   plane_distance: 0.01      # metres at 1 m: pixels on a dominant plane take its normal (0 = off)
//!   plane_angle_deg: 40.0     # largest angle between a pixel's normal and its plane's
//!   plane_min_share: 0.05     # smallest share of Gr's points a plane must hold
//!   static_only: false
//!   static_weight: 4.0        # a Static (fused) row counts 4 Dynamic ones
//!   readout: directional_ambient   # band1 (the paper's) | directional_ambient
//!   shadow_distance: 1.5      # metres of the dominant light's shadow march in its strength fit
//!   time_constant: 5.0        # seconds, forgetting of the fit
//!   restart_share: 0.2        # mispredicted share of a frame's Ic energy that restarts the filter (0 = never)
//!   backend: cpu              # cpu (Rust + rayon, the reference) | wgpu (the WGSL twin of T, shaders/illumination/transfer.wgsl)
//! ```
use crate::planes::PlaneBounds;
use crate::readout::Readout;
use crate::transfer::TransferMode;
use crate::transfer_config::TransferConfig;
use arlight_core::config::{ConfigError, ConfigFile};
use serde::{Deserialize, Serialize};

/// The section's name in a parameter file (and the stage's name).
pub const SECTION: &str = "illumination";

/// The whole `illumination` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IlluminationConfig {
    /// The top-level `transfer` section (the file's, not a key of this section).
    pub transfer: TransferConfig,
    pub mode: TransferMode,
    /// Test sample points against the auxiliary buffers of the input as well as Gr.
    pub use_aux: bool,
    /// M: rows of T per frame, spread over the image.
    pub max_samples: u32,
    /// Frames with fewer usable samples get confidence 0.
    pub min_samples: u32,
    /// Metres at 1 m depth (× z² beyond): how far from a dominant plane a pixel may lie and
    /// still take the plane's normal (module `planes`); 0 = no planes.
    pub plane_distance: f32,
    /// Largest angle between a pixel's normal and the plane it snaps to.
    pub plane_angle_deg: f32,
    /// Smallest share of Gr's points a dominant plane must hold.
    pub plane_min_share: f32,
    /// Only pixels the depth filter marked Static (volume geometry, fused normals).
    pub static_only: bool,
    /// Relative weight of a Static row to a Dynamic one (module `selection`); 1 = no preference.
    pub static_weight: f32,
    /// 8-bit value above which a channel is saturated (clipped: not a measurement of shading).
    pub saturated: u8,
    /// 8-bit value every channel must exceed (black pixels carry no shading either).
    pub black: u8,
    /// Largest angle between a normal and the direction to the camera (grazing normals are noisy).
    pub max_view_angle_deg: f32,
    /// Largest second difference of inverse depth over ±b pixels (module `normals`), relative
    /// (0 on any plane): drops depth edges, where the normal and the SSDO samples straddle two
    /// surfaces. Tight, because the depth filter smears noisy depth into a band around object
    /// edges whose rows otherwise dominate the error of a Kinect view.
    pub max_edge: f32,
    /// Metres: half-baseline of the normals and the edge test (module `normals`); 0 = Gr's own
    /// normals and a ±1-pixel edge test.
    pub normal_radius: f32,
    pub readout: Readout,
    /// Metres the dominant light's shadow march reaches when its strength and the ambient light
    /// are fitted (module `direct`); the compositor's `real_shadow_distance` for the same march.
    pub shadow_distance: f32,
    /// τ of the temporal filter in seconds (0 = none; module `temporal`). Long, because the
    /// world-space history widens the normals the fit sees beyond one view, and `restart_share`
    /// restarts it at a lamp switch, so a long memory does not slow the switch down.
    pub time_constant: f64,
    /// A frame whose residual under the filtered light exceeds its own fit's by this share of
    /// its intensity energy IcᵀIc restarts the filter (module `temporal`: a switched lamp);
    /// 0 = never.
    pub restart_share: f64,
    /// λ of the Tikhonov prior on the higher bands (module `solve`).
    pub regularization: f64,
    /// Where the radiance transfer T runs: `cpu` (the reference, default) or `wgpu` (the WGSL
    /// twin `shaders/illumination/transfer.wgsl`, held to the CPU by `tests/gpu_matches_cpu.rs`;
    /// see [`crate::gpu`]).
    pub backend: Backend,
}

pub use arlight_gpu::Backend;

impl Default for IlluminationConfig {
    fn default() -> Self {
        Self {
            transfer: TransferConfig::default(),
            mode: TransferMode::Full,
            use_aux: true,
            max_samples: 2000,
            min_samples: 32,
            plane_distance: 0.01,
            plane_angle_deg: 40.0,
            plane_min_share: 0.05,
            static_only: false,
            static_weight: 4.0,
            saturated: 250,
            black: 3,
            max_view_angle_deg: 75.0,
            max_edge: 0.005,
            normal_radius: 0.01,
            readout: Readout::DirectionalAmbient,
            shadow_distance: 1.5,
            time_constant: 5.0,
            restart_share: 0.2,
            regularization: 1e-3,
            backend: Backend::Cpu,
        }
    }
}

pub use arlight_core::config::InvalidParameter;

/// [`InvalidParameter::check`] for this section.
fn check(
    ok: bool,
    key: &'static str,
    value: impl ToString,
    reason: &'static str,
) -> Result<(), InvalidParameter> {
    InvalidParameter::check(SECTION, ok, key, value, reason)
}

impl IlluminationConfig {
    /// The bounds of module `planes`, or `None` with `plane_distance` 0 (no plane normals).
    pub fn plane_bounds(&self) -> Option<PlaneBounds> {
        (self.plane_distance > 0.0).then_some(PlaneBounds {
            distance: self.plane_distance,
            max_angle_deg: self.plane_angle_deg,
            min_share: self.plane_min_share,
        })
    }

    /// Reads the `illumination` section of `file` and validates it; errors name the file and
    /// the full key, e.g. `illumination.max_edge`.
    pub fn from_file(file: &ConfigFile) -> Result<Self, ConfigError> {
        file.validated_section(SECTION, Self::validate)
    }

    /// Rejects values the stage cannot work with, naming the first offending key.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.transfer.validate()?;
        check(
            self.min_samples >= 1,
            "min_samples",
            self.min_samples,
            "at least 1",
        )?;
        check(
            self.max_samples >= self.min_samples,
            "max_samples",
            self.max_samples,
            "must be at least min_samples",
        )?;
        check(
            self.black < self.saturated,
            "black",
            self.black,
            "must be below `saturated`, or no pixel qualifies",
        )?;
        check(
            self.max_view_angle_deg > 0.0 && self.max_view_angle_deg <= 90.0,
            "max_view_angle_deg",
            self.max_view_angle_deg,
            "an angle in degrees in (0, 90]",
        )?;
        check(
            self.max_edge.is_finite() && self.max_edge > 0.0,
            "max_edge",
            self.max_edge,
            "a relative inverse-depth curvature, finite and positive",
        )?;
        check(
            self.static_weight.is_finite() && self.static_weight > 0.0,
            "static_weight",
            self.static_weight,
            "a relative weight, finite and positive (1 = no preference)",
        )?;
        check(
            self.normal_radius.is_finite() && self.normal_radius >= 0.0,
            "normal_radius",
            self.normal_radius,
            "a radius in metres, finite and not negative (0 = Gr's normals)",
        )?;
        check(
            self.plane_distance.is_finite() && self.plane_distance >= 0.0,
            "plane_distance",
            self.plane_distance,
            "metres, finite and not negative (0 = no planes)",
        )?;
        check(
            self.plane_angle_deg > 0.0 && self.plane_angle_deg < 90.0,
            "plane_angle_deg",
            self.plane_angle_deg,
            "an angle in degrees in (0, 90)",
        )?;
        check(
            self.plane_min_share > 0.0 && self.plane_min_share <= 1.0,
            "plane_min_share",
            self.plane_min_share,
            "a share of Gr's points in (0, 1]",
        )?;
        check(
            self.shadow_distance.is_finite() && self.shadow_distance > 0.0,
            "shadow_distance",
            self.shadow_distance,
            "metres, finite and positive",
        )?;
        check(
            self.time_constant.is_finite() && self.time_constant >= 0.0,
            "time_constant",
            self.time_constant,
            "seconds, finite and not negative (0 disables the filter)",
        )?;
        check(
            (0.0..=1.0).contains(&self.restart_share),
            "restart_share",
            self.restart_share,
            "a share of the frame's intensity energy in [0, 1] (0 = never restart)",
        )?;
        check(
            self.regularization.is_finite() && self.regularization >= 0.0,
            "regularization",
            self.regularization,
            "finite and not negative",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn parse(text: &str) -> Result<IlluminationConfig, ConfigError> {
        IlluminationConfig::from_file(&ConfigFile::parse(text, Path::new("cfg.yaml"))?)
    }

    #[test]
    fn defaults_are_valid_and_partial_sections_keep_them() {
        assert_eq!(IlluminationConfig::default().validate(), Ok(()));
        assert_eq!(
            parse("fusion: {}\n").unwrap(),
            IlluminationConfig::default()
        );
        let c = parse(
            "illumination:\n  mode: fast\n  readout: band1\ntransfer:\n  visibility: binary\n",
        )
        .unwrap();
        assert_eq!(c.mode, TransferMode::Fast);
        assert_eq!(c.readout, Readout::Band1);
        assert_eq!(c.transfer.visibility, crate::VisibilityMode::Binary);
        assert_eq!(c.transfer.n_directions, 64);
        assert_eq!(c.backend, Backend::Cpu);
        let c = parse("illumination:\n  backend: wgpu\n").unwrap();
        assert_eq!(c.backend, Backend::Wgpu);
        let err = parse("illumination:\n  backend: cuda\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("illumination.backend"), "{err}");
    }

    #[test]
    fn impossible_values_are_rejected_naming_the_key() {
        type Spoil = fn(&mut IlluminationConfig);
        let cases: [(&str, Spoil); 14] = [
            ("min_samples", |c| c.min_samples = 0),
            ("max_samples", |c| c.max_samples = 5),
            ("black", |c| c.black = 255),
            ("max_view_angle_deg", |c| c.max_view_angle_deg = 120.0),
            ("max_edge", |c| c.max_edge = -1.0),
            ("static_weight", |c| c.static_weight = 0.0),
            ("normal_radius", |c| c.normal_radius = f32::NAN),
            ("plane_distance", |c| c.plane_distance = -0.01),
            ("plane_angle_deg", |c| c.plane_angle_deg = 90.0),
            ("plane_min_share", |c| c.plane_min_share = 0.0),
            ("time_constant", |c| c.time_constant = f64::INFINITY),
            ("restart_share", |c| c.restart_share = 1.5),
            ("shadow_distance", |c| c.shadow_distance = 0.0),
            ("regularization", |c| c.regularization = -1e-3),
        ];
        for (key, spoil) in cases {
            let mut c = IlluminationConfig::default();
            spoil(&mut c);
            let err = c.validate().unwrap_err();
            assert_eq!(err.key, key);
            assert!(err
                .to_string()
                .starts_with(&format!("illumination.{key} = ")));
        }
        let mut c = IlluminationConfig::default();
        c.transfer.n_directions = 3;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("transfer.n_directions = 3"));
    }

    #[test]
    fn file_errors_name_file_and_full_key() {
        let err = parse("transfer:\n  sample_radius: -1\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("cfg.yaml") && err.contains("`transfer.sample_radius`"),
            "{err}"
        );
        let err = parse("illumination:\n  sample_radius: 0.2\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown field `sample_radius`"), "{err}");
        let err = parse("illumination:\n  readout: brightest\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("illumination.readout"), "{err}");
        let err = parse("illumination:\n  n_direction: 8\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown field `n_direction`"), "{err}");
    }
}
