//! The lighting estimate (paper Section 5.2): distant white light l(z) as SH, and the readouts our
//! users consume. The ROS message arlight_msgs/LightEstimate carries exactly these fields.
use crate::sh::{ShCoeffs, COEFFS};
use crate::Stamp;
use glam::Vec3;

#[derive(Debug, Clone, PartialEq)]
pub struct LightEstimate {
    /// The stamp of the camera frame the estimate was made from.
    pub stamp: Stamp,
    /// Monochrome incident-radiance SH in the world frame ([`crate::sh`] convention).
    pub sh_world: ShCoeffs,
    /// Per-channel SH, bands 0..2, in ARCore's interleaved 27-float layout.
    pub ambient_sh_rgb: [f32; 27],
    /// Unit vector toward the dominant light in the world frame.
    pub dominant_direction_world: Vec3,
    /// The same in the camera optical frame of the frame it came from.
    pub dominant_direction_camera: Vec3,
    /// Radiance of the dominant light (linear image units), fitted to the luminance.
    pub intensity: f32,
    /// The same fitted to linear r, g, b separately: the dominant light's colour and strength
    /// per channel.
    pub intensity_rgb: [f32; 3],
    /// The light without the dominant light, world frame ([`crate::sh`] convention): what a
    /// renderer adds beside the dominant light when it shades and shadows that one itself (as
    /// ARCore's main light and ambient SH). The estimator's directional + ambient fit gives sky
    /// and ground hemispheres here; it is not `sh_world` − intensity·Y(direction), whose
    /// truncation rings negative beside a strong light.
    pub ambient_sh_world: ShCoeffs,
    /// RMS residual of the fit T·l = Ic.
    pub residual: f32,
    /// 0 = do not use, 1 = fully trusted.
    pub confidence: f32,
    /// Whether the estimate may be used at all, beside how much ([`LightValidity`]).
    pub validity: LightValidity,
    /// Rows of T used by the fit.
    pub sample_count: u32,
}

/// The state of a light estimate that a consumer gates on before it reads `confidence`: a robot
/// that sets its exposure or rejects shadow edges from the estimate needs to tell "no estimate
/// yet" and "the camera pose behind this estimate is lost" from a poor but real fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LightValidity {
    /// No usable estimate for this frame: the fit has no solution, no dominant light, or fewer
    /// usable samples than `min_samples` (the first frames, a view of too little lit surface).
    /// Confidence is 0 and the light is the default or the filter's last state.
    #[default]
    NotYet,
    /// The fit holds for this frame (confidence above 0) and the camera was tracked.
    Valid,
    /// Fusion lost the camera on this frame: Gr carries the last pose kept, so the world-frame
    /// readouts may be turned by the motion fusion missed, and the temporal filter took the
    /// frame into its world-frame history under that pose.
    LostTracking,
}

impl LightValidity {
    /// The state of an estimate of `confidence` made from a frame whose camera tracking was lost
    /// (`tracking_lost`) or not. Lost tracking comes first: a confident fit under a wrong pose is
    /// still in the wrong frame. Then confidence 0 means no usable estimate yet.
    pub fn judge(confidence: f32, tracking_lost: bool) -> Self {
        if tracking_lost {
            Self::LostTracking
        } else if confidence > 0.0 {
            Self::Valid
        } else {
            Self::NotYet
        }
    }

    /// The name a log or a diagnostic shows.
    pub fn name(self) -> &'static str {
        match self {
            Self::NotYet => "not yet",
            Self::Valid => "valid",
            Self::LostTracking => "lost tracking",
        }
    }
}

impl Default for LightEstimate {
    fn default() -> Self {
        Self {
            stamp: Stamp::default(),
            sh_world: [0.0; COEFFS],
            ambient_sh_rgb: [0.0; 27],
            dominant_direction_world: Vec3::Z,
            dominant_direction_camera: Vec3::NEG_Y,
            intensity: 0.0,
            intensity_rgb: [0.0; 3],
            ambient_sh_world: [0.0; COEFFS],
            residual: 0.0,
            confidence: 0.0,
            validity: LightValidity::NotYet,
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

impl LightEstimate {
    /// The irradiance on an unoccluded surface facing the dominant light, in the fit's linear
    /// image units: E = a + ∫ L_amb(ω) max(0, ω·d) dω, with a = `intensity` and L_amb the
    /// ambient SH (`ambient_sh_world`) turned into irradiance by the clamped-cosine convolution
    /// ([`crate::sh::irradiance_from_radiance`], Ramamoorthi & Hanrahan 2001), evaluated at the
    /// world direction d toward the light. The fit absorbs the real surfaces' albedo/π into the
    /// light (T·l = Ic, Section 5.2 of the paper), so E is the linear intensity that a real
    /// surface facing the light would show in the image: what an exposure controller wants to
    /// keep in range. The dominant light counts in full (a delta light of SH a·Y(d) gives
    /// exactly a on the surface facing it, which its band-limited SH would overstate by 1/16).
    /// Clamped at 0, since truncated ambient SH can ring slightly negative; 0 without a light.
    pub fn irradiance_toward_light(&self) -> f32 {
        let ambient = crate::sh::irradiance_from_radiance(&self.ambient_sh_world);
        let e = self.intensity + crate::sh::evaluate(&ambient, self.dominant_direction_world);
        e.max(0.0)
    }

    /// The SH light in another frame: `t_world_frame` maps that frame's points into the world
    /// (e.g. the camera pose, for the light as the camera sees it — ARKit/ARCore users expect
    /// camera-relative coefficients). Evaluating the result at a direction of that frame gives
    /// the world light in the same physical direction.
    pub fn sh_in_frame(&self, t_world_frame: &crate::Se3) -> ShCoeffs {
        let r_frame_world = t_world_frame.rotation.inverse().as_quat();
        crate::sh_rotation::rotate(&self.sh_world, glam::Mat3::from_quat(r_frame_world))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::{evaluate, fibonacci_sphere, project};
    use glam::DVec3;

    #[test]
    fn lost_tracking_outranks_confidence_and_confidence_zero_is_not_yet() {
        use LightValidity::*;
        assert_eq!(LightValidity::judge(0.8, false), Valid);
        assert_eq!(LightValidity::judge(0.8, true), LostTracking);
        assert_eq!(LightValidity::judge(0.0, true), LostTracking);
        assert_eq!(LightValidity::judge(0.0, false), NotYet);
        assert_eq!(
            LightEstimate::default().validity,
            NotYet,
            "the default light"
        );
    }

    #[test]
    fn irradiance_toward_the_light_is_the_direct_strength_plus_the_ambient_irradiance() {
        // A constant ambient radiance b gives E = π·b on any surface (∫ max(0, cos) dω = π).
        let (a, b) = (2.5_f32, 0.3_f32);
        let light = LightEstimate {
            dominant_direction_world: Vec3::new(0.0, 0.6, 0.8),
            intensity: a,
            ambient_sh_world: project(|_| b, 20_000),
            confidence: 0.7,
            ..LightEstimate::default()
        };
        let e = light.irradiance_toward_light();
        let want = a + std::f32::consts::PI * b;
        assert!((e - want).abs() < 1e-3, "{e} vs {want}");
        // A sky hemisphere (z > 0) of radiance b: π·b on a surface facing straight up, none of
        // it on one facing straight down (the direction is the world one, not the camera's).
        let sky = project(|d| if d.z > 0.0 { b } else { 0.0 }, 20_000);
        let up = LightEstimate {
            dominant_direction_world: Vec3::Z,
            intensity: 0.0,
            ambient_sh_world: sky,
            ..light.clone()
        };
        let e_up = up.irradiance_toward_light();
        assert!((e_up - std::f32::consts::PI * b).abs() < 0.02, "{e_up}");
        let down = LightEstimate {
            dominant_direction_world: Vec3::NEG_Z,
            ..up
        };
        assert!(down.irradiance_toward_light() < 0.02);
        assert_eq!(LightEstimate::default().irradiance_toward_light(), 0.0);
    }

    #[test]
    fn sh_in_the_camera_frame_describes_the_same_physical_light() {
        let toward = Vec3::new(0.4, -0.3, 0.85).normalize();
        let light = LightEstimate {
            sh_world: project(|d| d.dot(toward).max(0.0).powi(3), 20_000),
            ..LightEstimate::default()
        };
        let t_world_camera = crate::Se3::look_at(
            DVec3::new(1.5, -1.0, 1.2),
            DVec3::new(0.0, 0.0, 0.7),
            DVec3::Z,
        )
        .unwrap();
        let camera = light.sh_in_frame(&t_world_camera);
        let r = glam::Mat3::from_quat(t_world_camera.rotation.as_quat());
        for d in fibonacci_sphere(64) {
            let (c, w) = (evaluate(&camera, d), evaluate(&light.sh_world, r * d));
            assert!((c - w).abs() < 1e-4, "camera {d}: {c} vs world {w}");
        }
    }
}
