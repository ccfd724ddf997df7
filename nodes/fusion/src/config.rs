//! The `fusion` section of a parameter file. `Default` holds the paper's setup (Section 6: a
//! 2×2×2 m workspace in a 256³ volume) and KinectFusion's tracking constants; a missing key means
//! "the default", a misspelt one is an error naming it.
//!
//! ```yaml
//! fusion:
//!   volume:      { resolution: 256, size_m: 2.0, centre: [0.0, 0.0, 0.9], truncation_voxels: 4.0, max_weight: 100.0 }
//!   depth_range: { min: 0.2, max: 4.0 }
//!   tracking:
//!     iterations: [10, 5, 4]          # pyramid levels 0 (full size), 1, 2; run coarse to fine
//!     distance_gate: 0.1              # metres
//!     normal_gate_deg: 20.0
//!     max_condition: 1.0e4            # of the 6×6 normal equations; weaker directions follow the prior
//!     min_inlier_ratio: 0.3
//!     max_rmse: 0.02                  # metres, point-to-plane
//!     max_final_step: 1.0e-3          # last step at full size: ICP must have settled
//!     max_step_translation: 0.15      # metres per frame
//!     max_step_rotation_deg: 20.0
//!     photometric_weight: 0.2         # metres per unit intensity; frames with colour only
//!     photometric_condition: 1.0e3    # with colour, depth directions weaker than λmax/this add colour
//!     keyframes: 8
//!     keyframe_spacing: 0.1           # metres between stored keyframe poses
//!     bilateral: { radius: 3, sigma_space: 4.5, sigma_depth: 0.03 }
//!   aux: { enabled: true, size: 256, every_n_frames: 10, light_lag_frames: 3, light_wait_s: 2 }
//!   initial_pose: { translation: [0.0, 0.0, 0.0], rotation_xyzw: [0.0, 0.0, 0.0, 1.0] }
//! ```
use arlight_core::config::{ConfigError, ConfigFile};
use arlight_core::Se3;
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// The section's name in a parameter file (and the stage's name).
pub const SECTION: &str = "fusion";

/// Voxels per block edge: integration and empty-space bookkeeping work on 8³ blocks (InfiniTAM's
/// and nvblox's block size), so the resolution must be a multiple of it.
pub const BLOCK: u32 = 8;

/// The volume V: a cube of `resolution³` voxels, `size_m` on a side, centred at `centre` (world).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VolumeConfig {
    /// Voxels per axis: 256 as in the paper's desktop setup, 64 for its mobile one (Table 1).
    pub resolution: u32,
    /// Edge length of the workspace cube in metres (the paper's 2 m).
    pub size_m: f32,
    /// World position of the cube's centre. The default puts a floor-centred, z-up world's floor
    /// 10 cm above the cube's bottom face, so a desk scene fits with its floor.
    pub centre: [f32; 3],
    /// Truncation distance µ in voxels (KinectFusion's band around the surface): 4 voxels is
    /// 3.1 cm at 256³ over 2 m, and scales with the voxel so a 64³ volume still has a band.
    pub truncation_voxels: f32,
    /// Cap on the running-average weight: the volume keeps adapting to a changed scene after
    /// `max_weight` frames instead of freezing (KinectFusion's W_max).
    pub max_weight: f32,
}

impl Default for VolumeConfig {
    fn default() -> Self {
        Self {
            resolution: 256,
            size_m: 2.0,
            centre: [0.0, 0.0, 0.9],
            truncation_voxels: 4.0,
            max_weight: 100.0,
        }
    }
}

/// Depths the sensor measures reliably; outside this range a pixel is neither integrated nor
/// raycast (Kinect v1: 0.4–4 m; 0.2 admits synthetic close-ups).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthRange {
    pub min: f32,
    pub max: f32,
}

impl Default for DepthRange {
    fn default() -> Self {
        Self { min: 0.2, max: 4.0 }
    }
}

/// The edge-preserving filter of the tracking pyramid's input (KinectFusion's bilateral filter).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BilateralConfig {
    /// Window radius in pixels (0 disables the filter).
    pub radius: u32,
    /// Spatial σ in pixels.
    pub sigma_space: f32,
    /// Range σ in metres; also the largest depth step the pyramid averages across.
    pub sigma_depth: f32,
}

impl Default for BilateralConfig {
    fn default() -> Self {
        Self {
            radius: 3,
            sigma_space: 4.5,
            sigma_depth: 0.03,
        }
    }
}

/// Point-to-plane ICP and the tracking-loss gates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingConfig {
    /// Gauss–Newton iterations per pyramid level, level 0 (full size) first; ICP runs them
    /// coarse to fine. KinectFusion's 10, 5, 4.
    pub iterations: [u32; 3],
    /// Projective data association rejects pairs farther apart than this (metres).
    pub distance_gate: f32,
    /// … or whose normals differ by more than this (degrees).
    pub normal_gate_deg: f32,
    /// Largest condition number λmax/λmin of the 6×6 normal equations that counts as well
    /// conditioned, read per direction: an eigen-direction with λ < λmax/`max_condition` is
    /// degenerate (a single wall's slides and roll, a sphere's spin about its axis) and follows
    /// the motion prior instead of the ICP solution (solution remapping; the frame is reported
    /// degenerate). 1e4: the voxel model's spurious normals constrain a sphere's spin at
    /// ≈ 1.5e4, real scenes (the desk) stay below ≈ 2.5e3.
    pub max_condition: f64,
    /// Fewest associated pixels, as a fraction of the frame's valid pixels, for a tracked frame.
    pub min_inlier_ratio: f32,
    /// Largest point-to-plane RMS residual of a tracked frame (metres).
    pub max_rmse: f32,
    /// Largest last Gauss–Newton step at full size (|ω| in radians + |τ| in metres) of a settled
    /// alignment: a larger one means ICP was still sliding after its iterations.
    pub max_final_step: f64,
    /// Largest motion between consecutive frames believed (metres); a larger ICP step is a
    /// false convergence, not a camera that moved that fast.
    pub max_step_translation: f32,
    /// … and in rotation (degrees).
    pub max_step_rotation_deg: f32,
    /// Weight of the photometric term when frames come with colour ([`crate::FusionInput::color`]):
    /// the metres of point-to-plane residual one unit of intensity (0–1) counts as; 0 disables
    /// it. It constrains what depth cannot (the rotation of a sphere on a floor about its axis).
    pub photometric_weight: f32,
    /// With colour, depth directions with λ < λmax/`photometric_condition` are solved from depth
    /// and the photometric term together (module [`crate::icp`]); the others from depth alone.
    /// Below `max_condition`, because a direction depth constrains only weakly is not yet
    /// degenerate: the volume's edges and noise lift a sphere's spin about its axis to about
    /// λmax/10³–10⁴, where depth alone lets the yaw drift. Not much lower, because every
    /// direction colour joins also takes in the colour's noise.
    pub photometric_condition: f64,
    /// How many past well-tracked poses relocalisation tries besides the last good one (0: only
    /// the last good pose).
    pub keyframes: u32,
    /// A tracked pose becomes a keyframe when it is this far (metres) from the newest keyframe.
    pub keyframe_spacing: f32,
    pub bilateral: BilateralConfig,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            iterations: [10, 5, 4],
            distance_gate: 0.1,
            normal_gate_deg: 20.0,
            max_condition: 1.0e4,
            min_inlier_ratio: 0.3,
            max_rmse: 0.02,
            max_final_step: 1.0e-3,
            max_step_translation: 0.15,
            max_step_rotation_deg: 20.0,
            photometric_weight: 0.2,
            photometric_condition: 1000.0,
            keyframes: 8,
            keyframe_spacing: 0.1,
            bilateral: BilateralConfig::default(),
        }
    }
}

/// The auxiliary orthographic G-buffers (Section 5.1): left, right and top of the workspace, and
/// one along the dominant light when its direction is known.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AuxConfig {
    pub enabled: bool,
    /// Width and height of each buffer in pixels; a buffer covers the workspace's bounding sphere.
    pub size: u32,
    /// Raycast them on the first frame and then every n-th frame: the occluders outside the
    /// view change slowly.
    pub every_n_frames: u32,
    /// The light view of frame k follows the estimate of frame k − `light_lag_frames` (see
    /// `LightFeedback`): late enough that a graph's estimates are normally in, so the graph
    /// and the one-process mode build the same view.
    pub light_lag_frames: u32,
    /// How long the fusion node waits for that estimate when it is late (seconds; 0 = never).
    pub light_wait_s: f32,
}

impl Default for AuxConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            size: 256,
            every_n_frames: 10,
            light_lag_frames: 3,
            light_wait_s: 2.0,
        }
    }
}

/// The camera pose of the first frame when the source has no ground-truth pose for it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PoseConfig {
    pub translation: [f64; 3],
    pub rotation_xyzw: [f64; 4],
}

impl Default for PoseConfig {
    fn default() -> Self {
        Self {
            translation: [0.0; 3],
            rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

impl PoseConfig {
    /// T_world_camera (the quaternion normalised).
    pub fn to_se3(&self) -> Se3 {
        let [x, y, z, w] = self.rotation_xyzw;
        Se3::new(DQuat::from_xyzw(x, y, z, w), DVec3::from(self.translation))
    }
}

/// The whole `fusion` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct FusionConfig {
    pub volume: VolumeConfig,
    pub depth_range: DepthRange,
    pub tracking: TrackingConfig,
    pub aux: AuxConfig,
    pub initial_pose: PoseConfig,
    /// Where the integration runs: `cpu` (the reference, default) or `wgpu` (the WGSL twin,
    /// `shaders/fusion/integrate.wgsl`; tracking and raycasting stay on the CPU).
    pub backend: Backend,
}

pub use arlight_core::config::InvalidParameter;
pub use arlight_gpu::Backend;

/// [`InvalidParameter::check`] for this section.
fn check(
    ok: bool,
    key: &'static str,
    value: impl ToString,
    reason: &'static str,
) -> Result<(), InvalidParameter> {
    InvalidParameter::check(SECTION, ok, key, value, reason)
}

fn check_positive(
    key: &'static str,
    value: f32,
    reason: &'static str,
) -> Result<(), InvalidParameter> {
    check(value.is_finite() && value > 0.0, key, value, reason)
}

impl VolumeConfig {
    /// Rejects a volume that cannot be allocated or has no truncation band.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        check(
            self.resolution >= BLOCK
                && self.resolution <= 1024
                && self.resolution.is_multiple_of(BLOCK),
            "volume.resolution",
            self.resolution,
            "voxels per axis must be a multiple of 8 between 8 and 1024 (64, 128, 256, 512 …)",
        )?;
        check_positive(
            "volume.size_m",
            self.size_m,
            "workspace edge must be finite and positive (metres)",
        )?;
        check(
            self.centre.iter().all(|c| c.is_finite()),
            "volume.centre",
            format!("{:?}", self.centre),
            "workspace centre must be three finite world coordinates (metres)",
        )?;
        check(
            self.truncation_voxels.is_finite()
                && self.truncation_voxels >= 1.0
                && self.truncation_voxels <= (self.resolution / 2) as f32,
            "volume.truncation_voxels",
            self.truncation_voxels,
            "truncation band must be at least 1 voxel and at most half the volume",
        )?;
        check(
            self.max_weight.is_finite() && self.max_weight >= 1.0,
            "volume.max_weight",
            self.max_weight,
            "weight cap must be finite and at least 1 (one frame)",
        )
    }
}

impl FusionConfig {
    /// Reads the `fusion` section of `file` (defaults where absent) and validates it; errors name
    /// the file and the full key, e.g. `fusion.volume.resolution`.
    pub fn from_file(file: &ConfigFile) -> Result<Self, ConfigError> {
        file.validated_section(SECTION, Self::validate)
    }

    /// Rejects values the stage cannot work with, naming the first offending key.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.volume.validate()?;
        let r = self.depth_range;
        check(
            r.min.is_finite() && r.min > 0.0,
            "depth_range.min",
            r.min,
            "nearest depth must be finite and positive (metres)",
        )?;
        check(
            r.max.is_finite() && r.max > r.min,
            "depth_range.max",
            r.max,
            "farthest depth must be finite and beyond depth_range.min (metres)",
        )?;
        let t = &self.tracking;
        check(
            t.iterations.iter().any(|&i| i > 0) && t.iterations.iter().all(|&i| i <= 100),
            "tracking.iterations",
            format!("{:?}", t.iterations),
            "iterations per level must be at most 100, and some level must iterate",
        )?;
        check_positive(
            "tracking.distance_gate",
            t.distance_gate,
            "association distance must be finite and positive (metres)",
        )?;
        check(
            t.normal_gate_deg.is_finite() && t.normal_gate_deg > 0.0 && t.normal_gate_deg <= 90.0,
            "tracking.normal_gate_deg",
            t.normal_gate_deg,
            "normal angle gate must be in (0, 90] degrees",
        )?;
        check(
            t.max_condition.is_finite() && t.max_condition > 1.0,
            "tracking.max_condition",
            t.max_condition,
            "condition number bound must be finite and above 1",
        )?;
        check(
            t.photometric_condition.is_finite() && t.photometric_condition > 1.0,
            "tracking.photometric_condition",
            t.photometric_condition,
            "condition number bound must be finite and above 1",
        )?;
        check(
            t.min_inlier_ratio.is_finite() && (0.0..=1.0).contains(&t.min_inlier_ratio),
            "tracking.min_inlier_ratio",
            t.min_inlier_ratio,
            "inlier ratio must be in [0, 1]",
        )?;
        check_positive(
            "tracking.max_rmse",
            t.max_rmse,
            "residual bound must be finite and positive (metres)",
        )?;
        check(
            t.max_final_step.is_finite() && t.max_final_step > 0.0,
            "tracking.max_final_step",
            t.max_final_step,
            "settling bound must be finite and positive (radians + metres)",
        )?;
        check_positive(
            "tracking.max_step_translation",
            t.max_step_translation,
            "per-frame motion bound must be finite and positive (metres)",
        )?;
        check_positive(
            "tracking.max_step_rotation_deg",
            t.max_step_rotation_deg,
            "per-frame rotation bound must be finite and positive (degrees)",
        )?;
        check(
            t.photometric_weight.is_finite() && t.photometric_weight >= 0.0,
            "tracking.photometric_weight",
            t.photometric_weight,
            "photometric weight must be finite and not negative (metres per unit intensity; 0 disables)",
        )?;
        check(
            t.keyframe_spacing.is_finite() && t.keyframe_spacing >= 0.0,
            "tracking.keyframe_spacing",
            t.keyframe_spacing,
            "keyframe spacing must be finite and not negative (metres)",
        )?;
        let b = t.bilateral;
        check(
            b.radius <= 16,
            "tracking.bilateral.radius",
            b.radius,
            "bilateral window radius must be at most 16 pixels (0 disables the filter)",
        )?;
        check_positive(
            "tracking.bilateral.sigma_space",
            b.sigma_space,
            "spatial sigma must be finite and positive (pixels)",
        )?;
        check_positive(
            "tracking.bilateral.sigma_depth",
            b.sigma_depth,
            "range sigma must be finite and positive (metres)",
        )?;
        check(
            (1..=4096).contains(&self.aux.size),
            "aux.size",
            self.aux.size,
            "auxiliary buffer size must be between 1 and 4096 pixels",
        )?;
        check(
            self.aux.every_n_frames >= 1,
            "aux.every_n_frames",
            self.aux.every_n_frames,
            "update interval must be at least 1 frame",
        )?;
        check(
            (1..=1000).contains(&self.aux.light_lag_frames),
            "aux.light_lag_frames",
            self.aux.light_lag_frames,
            "the light view's lag must be between 1 and 1000 frames",
        )?;
        check(
            self.aux.light_wait_s.is_finite() && self.aux.light_wait_s >= 0.0,
            "aux.light_wait_s",
            self.aux.light_wait_s,
            "the wait for a late light estimate must be finite and not negative (seconds)",
        )?;
        let q = self.initial_pose.rotation_xyzw;
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        check(
            norm.is_finite() && norm > 1e-6,
            "initial_pose.rotation_xyzw",
            format!("{q:?}"),
            "rotation must be a finite, non-zero quaternion x, y, z, w",
        )?;
        check(
            self.initial_pose.translation.iter().all(|c| c.is_finite()),
            "initial_pose.translation",
            format!("{:?}", self.initial_pose.translation),
            "translation must be three finite world coordinates (metres)",
        )
    }
}

#[cfg(test)]
mod tests;
