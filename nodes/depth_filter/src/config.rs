//! The `depth_filter` section of a parameter file. `Default` holds the paper's values (Section 4);
//! a missing key means "the paper's value", a misspelt one is an error naming it.
//!
//! ```yaml
//! depth_filter:
//!   merge:   { k: 20, lambda_i: 7.0, lambda_d: 0.05, trusted_fill: true }   # D′, eqs 1–3
//!   denoise: { k: 8, lambda_i: 7.0, subsample: 5, depth_guard: true, lambda_d: 0.05 }  # D″, eq 4
//!   cleanup: { k: 2, enabled: true, fill_missing: false }  # D‴, eq 5 (the paper drops it on mobile)
//!   min_weight: 2.0
//!   backend: cpu        # cpu (Rust + rayon, the reference) | wgpu (the WGSL twins of D′, D″, D‴)
//! ```
//!
//! `merge.trusted_fill`, `denoise.depth_guard` and `cleanup.fill_missing` are our additions (see
//! [`crate::merge`], [`crate::denoise`] and [`crate::cleanup`] for why and for the measurements);
//! `trusted_fill: false, depth_guard: false, fill_missing: true` is the paper's filter exactly
//! ([`DepthFilterConfig::paper_exact`]).
//!
//! Window sizes k follow [`crate::window`]'s convention (radius ⌊k/2⌋); intensity thresholds λI
//! are in 8-bit luma units (0–255, [`arlight_core::image::luma`]); depth thresholds in metres.
use crate::gpu::{MAX_CLEANUP_SAMPLES, MAX_DENOISE_SAMPLES, MAX_MERGE_SAMPLES};
use crate::window::{Window, MAX_K};
use arlight_core::config::{ConfigError, ConfigFile};
pub use arlight_gpu::Backend;
use serde::{Deserialize, Serialize};

/// The section's name in a parameter file (and the stage's name).
pub const SECTION: &str = "depth_filter";

/// D′ (merge) parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MergeConfig {
    /// Window Ωk(p) searched for support when Dc(p) is missing.
    pub k: u32,
    /// λI of eq 1: intensity difference below which q supports p.
    pub lambda_i: f32,
    /// λD of eq 2 (metres): Dc and Dv closer than this agree; farther means the scene changed.
    pub lambda_d: f32,
    /// Our addition: fill a hole of Dc only where the volume or the support region vouches for
    /// the depth, else leave it missing; with it, D″ leaves D′'s holes too (a hole is better
    /// than a wrong depth for the shading). `false` is eqs 1–3, every hole with support filled.
    /// On by default: on Kinect-noise depth through fusion it fills a seventh as many pixels,
    /// each far closer to the true depth, and Gr's error drops below Dc's at a coverage still
    /// above Dc's; see [`crate::merge`] and the depth-filtering rows of docs/results.md.
    pub trusted_fill: bool,
}

impl Default for MergeConfig {
    fn default() -> Self {
        Self {
            k: 20,
            lambda_i: 7.0,
            lambda_d: 0.05,
            trusted_fill: true,
        }
    }
}

/// D″ (joint bilateral median) parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DenoiseConfig {
    /// Window Ωk(p) of eq 4.
    pub k: u32,
    /// λI of eq 4's ΩI(p).
    pub lambda_i: f32,
    /// Samples per axis the window is subsampled to before the median (the paper's 5×5).
    pub subsample: u32,
    /// Our addition: keep a measured pixel on its own surface where the color gives no reason
    /// to move it ([`crate::denoise`]); `false` is the paper's eq 4. Meant to run with D‴: without
    /// the clean-up it smooths less than eq 4 at long range.
    pub depth_guard: bool,
    /// The guard's depth threshold (metres): the paper's λD of eq 2, reused.
    pub lambda_d: f32,
}

impl Default for DenoiseConfig {
    fn default() -> Self {
        Self {
            k: 8,
            lambda_i: 7.0,
            subsample: 5,
            depth_guard: true,
            lambda_d: 0.05,
        }
    }
}

/// D‴ (median clean-up) parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CleanupConfig {
    /// Window Ωk(p) of eq 5.
    pub k: u32,
    /// Whether D‴ runs at all; the paper's mobile configuration drops it.
    pub enabled: bool,
    /// Whether D‴ also fills the pixels D″ left missing (the paper's eq 5 on every pixel). Off
    /// by default, our addition: see [`crate::cleanup`].
    pub fill_missing: bool,
}

impl Default for CleanupConfig {
    fn default() -> Self {
        Self {
            k: 2,
            enabled: true,
            fill_missing: false,
        }
    }
}

/// The whole `depth_filter` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthFilterConfig {
    pub merge: MergeConfig,
    pub denoise: DenoiseConfig,
    pub cleanup: CleanupConfig,
    /// Volume weight below which Dv(p) is treated as missing (our addition; the paper has no
    /// such term). The fusion volume adds about 1 per integrated frame, so the default 2 means
    /// "seen in at least two frames": a surface the volume has seen once is no more trustworthy
    /// than Dc itself. 0 trusts every raycast surface, as the paper does. Ignored when Gv carries
    /// no weights.
    pub min_weight: f32,
    /// Where D′, D″ and D‴ run: `cpu` (the reference, default) or `wgpu` (the WGSL twins in
    /// `shaders/depth_filter/`, bit-identical to the CPU; see [`crate::gpu`]).
    pub backend: Backend,
}

impl Default for DepthFilterConfig {
    fn default() -> Self {
        Self {
            merge: MergeConfig::default(),
            denoise: DenoiseConfig::default(),
            cleanup: CleanupConfig::default(),
            min_weight: 2.0,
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

fn check_k(key: &'static str, k: u32) -> Result<(), InvalidParameter> {
    check(
        (1..=MAX_K).contains(&k),
        key,
        k,
        "window size k must be between 1 and 128 pixels",
    )
}

fn check_positive(
    key: &'static str,
    value: f32,
    reason: &'static str,
) -> Result<(), InvalidParameter> {
    check(value.is_finite() && value > 0.0, key, value, reason)
}

impl DepthFilterConfig {
    /// Reads the `depth_filter` section of `file` (the paper's values where absent) and validates
    /// it; errors name the file and the full key, e.g. `depth_filter.merge.lambda_d`.
    pub fn from_file(file: &ConfigFile) -> Result<Self, ConfigError> {
        file.validated_section(SECTION, Self::validate)
    }

    /// The paper's filter exactly (Section 4, eqs 1–5): the defaults without our additions
    /// `merge.trusted_fill`, `denoise.depth_guard` and the D‴ hole policy. `min_weight` is kept
    /// (it only matters with a Gv that carries weights; 0 is the paper's).
    pub fn paper_exact() -> Self {
        let mut config = Self::default();
        config.merge.trusted_fill = false;
        config.denoise.depth_guard = false;
        config.cleanup.fill_missing = true;
        config
    }

    /// Rejects values no pass can work with, naming the first offending key.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        const LAMBDA_I: &str = "λI is a strict intensity threshold in 0–255 luma units and must be finite and positive";
        const LAMBDA_D: &str = "λD is a depth threshold in metres and must be finite and positive";
        check_k("merge.k", self.merge.k)?;
        check_positive("merge.lambda_i", self.merge.lambda_i, LAMBDA_I)?;
        check_positive("merge.lambda_d", self.merge.lambda_d, LAMBDA_D)?;
        check_k("denoise.k", self.denoise.k)?;
        check_positive("denoise.lambda_i", self.denoise.lambda_i, LAMBDA_I)?;
        check_positive("denoise.lambda_d", self.denoise.lambda_d, LAMBDA_D)?;
        let side = Window::full(self.denoise.k).offsets().len();
        check(
            (1..=side).contains(&(self.denoise.subsample as usize)),
            "denoise.subsample",
            self.denoise.subsample,
            "samples per axis must be at least 1 and at most the window's width 2·⌊k/2⌋+1",
        )?;
        check_k("cleanup.k", self.cleanup.k)?;
        check(
            self.min_weight.is_finite() && self.min_weight >= 0.0,
            "min_weight",
            self.min_weight,
            "volume weight threshold must be finite and not negative (0 trusts every surface)",
        )?;
        if self.backend == Backend::Wgpu {
            self.validate_wgpu()?;
        }
        Ok(())
    }

    /// The wgpu backend's windows: each invocation gathers its samples into a fixed-size array
    /// (the `MAX_SAMPLES` of its WGSL file).
    fn validate_wgpu(&self) -> Result<(), InvalidParameter> {
        check(
            Window::full(self.merge.k).len() <= MAX_MERGE_SAMPLES,
            "merge.k",
            self.merge.k,
            "the wgpu backend's D′ holds at most 31×31 window samples (k ≤ 30): use backend: cpu for larger windows",
        )?;
        check(
            Window::subsampled(self.denoise.k, self.denoise.subsample).len()
                <= MAX_DENOISE_SAMPLES,
            "denoise.subsample",
            self.denoise.subsample,
            "the wgpu backend's D″ holds at most 9×9 window samples (subsample ≤ 9, or k ≤ 8): use backend: cpu for more",
        )?;
        check(
            Window::full(self.cleanup.k).len() <= MAX_CLEANUP_SAMPLES,
            "cleanup.k",
            self.cleanup.k,
            "the wgpu backend's D‴ holds at most 9×9 window samples (k ≤ 8): use backend: cpu for larger windows",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn parse(text: &str) -> Result<DepthFilterConfig, ConfigError> {
        DepthFilterConfig::from_file(&ConfigFile::parse(text, Path::new("cfg.yaml"))?)
    }

    #[test]
    fn defaults_are_the_papers_values_and_valid() {
        let c = DepthFilterConfig::default();
        assert_eq!(
            (c.merge.k, c.merge.lambda_i, c.merge.lambda_d),
            (20, 7.0, 0.05)
        );
        assert_eq!(
            (c.denoise.k, c.denoise.lambda_i, c.denoise.subsample),
            (8, 7.0, 5)
        );
        assert_eq!((c.cleanup.k, c.cleanup.enabled), (2, true));
        assert_eq!((c.denoise.depth_guard, c.denoise.lambda_d), (true, 0.05));
        assert!(!c.cleanup.fill_missing && c.merge.trusted_fill);
        let paper = DepthFilterConfig::paper_exact();
        assert!(!paper.denoise.depth_guard && paper.cleanup.fill_missing);
        assert!(!paper.merge.trusted_fill);
        assert_eq!(paper.validate(), Ok(()));
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(parse("fusion: {}\n").unwrap(), c);
    }

    #[test]
    fn partial_section_keeps_other_defaults() {
        let c =
            parse("depth_filter:\n  cleanup:\n    enabled: false\n  merge:\n    k: 10\n").unwrap();
        assert!(!c.cleanup.enabled);
        assert_eq!(c.merge.k, 10);
        assert_eq!(c.merge.lambda_d, 0.05);
        assert_eq!(c.denoise, DenoiseConfig::default());
    }

    #[test]
    fn impossible_values_are_rejected_naming_the_key() {
        type Spoil = fn(&mut DepthFilterConfig);
        let cases: [(&str, Spoil); 9] = [
            ("merge.k", |c| c.merge.k = 0),
            ("merge.lambda_i", |c| c.merge.lambda_i = -7.0),
            ("merge.lambda_d", |c| c.merge.lambda_d = f32::NAN),
            ("denoise.k", |c| c.denoise.k = 1000),
            ("denoise.lambda_i", |c| c.denoise.lambda_i = 0.0),
            ("denoise.subsample", |c| c.denoise.subsample = 10),
            ("denoise.lambda_d", |c| c.denoise.lambda_d = 0.0),
            ("cleanup.k", |c| c.cleanup.k = 0),
            ("min_weight", |c| c.min_weight = -1.0),
        ];
        for (key, spoil) in cases {
            let mut c = DepthFilterConfig::default();
            spoil(&mut c);
            let err = c.validate().unwrap_err();
            assert_eq!(err.key, key);
            assert!(
                err.to_string()
                    .starts_with(&format!("depth_filter.{key} = ")),
                "{err}"
            );
        }
        let mut c = DepthFilterConfig::default();
        c.denoise.subsample = 0;
        assert_eq!(c.validate().unwrap_err().key, "denoise.subsample");
    }

    #[test]
    fn backend_is_cpu_by_default_and_wgpu_refuses_windows_beyond_its_arrays() {
        assert_eq!(DepthFilterConfig::default().backend, Backend::Cpu);
        let c = parse("depth_filter:\n  backend: wgpu\n").unwrap();
        assert_eq!(c.backend, Backend::Wgpu);
        assert_eq!(c.validate(), Ok(()));
        let err = parse("depth_filter:\n  backend: metal\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown variant `metal`"), "{err}");
        type Spoil = fn(&mut DepthFilterConfig);
        let cases: [(&str, Spoil); 3] = [
            ("merge.k", |c| c.merge.k = 32),
            ("denoise.subsample", |c| {
                (c.denoise.k, c.denoise.subsample) = (20, 11)
            }),
            ("cleanup.k", |c| c.cleanup.k = 10),
        ];
        for (key, spoil) in cases {
            let mut c = DepthFilterConfig {
                backend: Backend::Wgpu,
                ..DepthFilterConfig::default()
            };
            spoil(&mut c);
            let err = c.validate().unwrap_err();
            assert_eq!(err.key, key);
            assert!(err.reason.contains("backend: cpu"), "{err}");
            c.backend = Backend::Cpu;
            assert_eq!(c.validate(), Ok(()));
        }
    }

    #[test]
    fn file_errors_name_file_and_full_key() {
        let err = parse("depth_filter:\n  merge:\n    lambda_d: -0.05\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("cfg.yaml"), "{err}");
        assert!(
            err.contains("`depth_filter.merge.lambda_d` = -0.05"),
            "{err}"
        );
        let err = parse("depth_filter:\n  denoise:\n    subsampel: 3\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown field `subsampel`"), "{err}");
    }
}
