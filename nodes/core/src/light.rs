//! The lighting estimate (paper Section 5.2): distant white light l(z) as SH, and the readouts our
//! users consume. The ROS message arlight_msgs/LightEstimate carries exactly these fields.
use crate::sh::{ShCoeffs, COEFFS};
use glam::Vec3;

#[derive(Debug, Clone, PartialEq)]
pub struct LightEstimate {
    /// Seconds; the stamp of the camera frame the estimate was made from.
    pub stamp: f64,
    /// Monochrome incident-radiance SH in the world frame ([`crate::sh`] convention).
    pub sh_world: ShCoeffs,
    /// Per-channel SH, bands 0..2, in ARCore's interleaved 27-float layout.
    pub ambient_sh_rgb: [f32; 27],
    /// Unit vector toward the dominant light in the world frame.
    pub dominant_direction_world: Vec3,
    /// The same in the camera optical frame of the frame it came from.
    pub dominant_direction_camera: Vec3,
    /// Radiance of the dominant light (linear image units).
    pub intensity: f32,
    /// RMS residual of the fit T·l = Ic.
    pub residual: f32,
    /// 0 = do not use, 1 = fully trusted.
    pub confidence: f32,
    /// Rows of T used by the fit.
    pub sample_count: u32,
}

impl Default for LightEstimate {
    fn default() -> Self {
        Self {
            stamp: 0.0,
            sh_world: [0.0; COEFFS],
            ambient_sh_rgb: [0.0; 27],
            dominant_direction_world: Vec3::Z,
            dominant_direction_camera: Vec3::NEG_Y,
            intensity: 0.0,
            residual: 0.0,
            confidence: 0.0,
            sample_count: 0,
        }
    }
}

impl LightEstimate {
    /// The world direction toward the light where the estimate may steer anything (fusion's
    /// light-view auxiliary buffer): `None` at confidence 0, where the fit did not hold.
    pub fn trusted_direction_world(&self) -> Option<glam::DVec3> {
        (self.confidence > 0.0).then(|| self.dominant_direction_world.as_dvec3())
    }
}
