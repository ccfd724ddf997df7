//! Ground-truth lighting files (`lights.json` beside a TUM-layout dataset): the schema the
//! Mitsuba 3 reference sequence in `../shared/data/mitsuba/` uses, which our own synthetic
//! renderer writes too, so one reader serves both and evaluation compares like with like.
//! SH coefficients follow [`crate::sh`] (checked against this file by a test there).
use crate::light::{LightEstimate, LightValidity};
use crate::sh::{self, ShCoeffs, COEFFS};
use crate::Stamp;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The whole `lights.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LightsFile {
    /// Free-text statement of the conventions, kept so the file documents itself.
    #[serde(default)]
    pub conventions: serde_json::Map<String, serde_json::Value>,
    /// Linear radiance × exposure = the image's linear value before sRGB encoding.
    pub exposure: f64,
    /// Origin of the dominant light direction (the scene centre, world frame).
    pub reference_point_world: [f64; 3],
    pub lights: Vec<Lamp>,
    /// Frame index where the active lamp changes (dynamic lighting), if it does.
    pub dominant_switch_frame: Option<usize>,
    pub frames: Vec<FrameLight>,
}

/// One light: a rectangular area lamp (`type` starts with `area_rectangle`) or the constant
/// environment (`constant_environment`); the geometry fields exist for lamps only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lamp {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: String,
    pub color_rgb: [f64; 3],
    pub radiance_rgb: [f64; 3],
    /// First and last frame index (inclusive) in which the light is on.
    pub active_frames: [usize; 2],
    #[serde(flatten)]
    pub area: Option<AreaLamp>,
    /// Environment only: irradiance of the unoccluded environment on any surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub irradiance_unoccluded_rgb: Option<[f64; 3]>,
}

/// Geometry and ground-truth SH of a rectangular area lamp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AreaLamp {
    pub center_world: [f64; 3],
    pub emitting_normal_world: [f64; 3],
    pub size_m: [f64; 2],
    /// π · area · radiance.
    pub power_rgb: [f64; 3],
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
    pub distance_m: f64,
    /// Unit vector from the reference point toward the lamp centre, world frame.
    pub direction_world: [f64; 3],
    /// Incident-radiance SH at the reference point of this lamp plus the environment, per channel.
    pub sh_world_rgb: Vec<[f64; 3]>,
}

/// The light as seen from one frame's camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameLight {
    pub index: usize,
    /// Seconds, as the file writes them (the frame's stamp, to the f64).
    pub timestamp: f64,
    pub active_light: String,
    pub dominant_light_dir_world: [f64; 3],
    pub dominant_light_dir_camera: [f64; 3],
    pub light_center_camera: [f64; 3],
    /// The incident-radiance SH rotated into the camera optical frame, per channel.
    pub sh_camera_rgb: Vec<[f64; 3]>,
}

/// Why a lights file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum GroundTruthError {
    #[error("cannot read ground-truth light file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("ground-truth light file {path} does not follow the lights.json schema: {message}")]
    Schema { path: PathBuf, message: String },
}

impl LightsFile {
    pub fn load(path: &Path) -> Result<Self, GroundTruthError> {
        let text = std::fs::read_to_string(path).map_err(|source| GroundTruthError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut de = serde_json::Deserializer::from_str(&text);
        serde_path_to_error::deserialize(&mut de).map_err(|e| GroundTruthError::Schema {
            path: path.to_owned(),
            message: format!("at `{}`: {}", e.path(), e.inner()),
        })
    }

    /// Radiance of the constant environment (the lights without an area, mean of r, g, b).
    fn environment_radiance(&self) -> f32 {
        self.lights
            .iter()
            .filter(|l| l.area.is_none())
            .map(|l| l.radiance_rgb.iter().sum::<f64>() / 3.0)
            .sum::<f64>() as f32
    }

    /// The true light of `frame` as a [`LightEstimate`] (what `ground_truth/light` publishes):
    /// the active lamp's incident-radiance SH at the reference point (lamp + environment; the
    /// monochrome SH is the mean of r, g, b as our lamps are white), its directions, radiance as
    /// intensity, confidence 1. `None` when the frame names a lamp the file does not describe.
    pub fn true_light(&self, frame: &FrameLight) -> Option<LightEstimate> {
        let lamp = self.lights.iter().find(|l| l.name == frame.active_light)?;
        let area = lamp.area.as_ref()?;
        if area.sh_world_rgb.len() != COEFFS {
            return None;
        }
        let channel =
            |c: usize| -> ShCoeffs { std::array::from_fn(|i| area.sh_world_rgb[i][c] as f32) };
        let (r, g, b) = (channel(0), channel(1), channel(2));
        let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
        let mut ambient = [0.0; COEFFS];
        ambient[0] = self.environment_radiance() * (4.0 * std::f32::consts::PI).sqrt();
        Some(LightEstimate {
            stamp: Stamp::from_secs_f64(frame.timestamp),
            sh_world: std::array::from_fn(|i| (r[i] + g[i] + b[i]) / 3.0),
            ambient_sh_rgb: sh::to_arcore_rgb(&r, &g, &b),
            dominant_direction_world: v(frame.dominant_light_dir_world).normalize_or_zero(),
            dominant_direction_camera: v(frame.dominant_light_dir_camera).normalize_or_zero(),
            intensity: (lamp.radiance_rgb.iter().sum::<f64>() / 3.0) as f32,
            intensity_rgb: lamp.radiance_rgb.map(|c| c as f32),
            ambient_sh_world: ambient,
            residual: 0.0,
            confidence: 1.0,
            validity: LightValidity::Valid,
            sample_count: 0,
        })
    }

    /// The true light of `frame` in the camera's linear image units: the l that the illumination
    /// stage's fit T·l = Ic (Section 5.2) finds on Lambertian surfaces of `albedo`, with the
    /// dominant light's strength a of its directional + ambient model. A surface of albedo ρ
    /// under incident radiance L reflects ρ/π·∫L·cos, which the image records × `exposure`, so
    /// l = exposure·ρ/π·L and a = exposure·ρ/π·L_lamp·Ω, Ω the lamp's solid angle from the
    /// reference point (its SH's constant term without the environment's, over Y₀₀). Shaded
    /// with it, the compositor's AR frame is the one a perfect light estimate would give.
    pub fn image_light(&self, frame: &FrameLight, albedo: f32) -> Option<LightEstimate> {
        let truth = self.true_light(frame)?;
        let k = (self.exposure as f32) * albedo / std::f32::consts::PI;
        let lamp_c0 = truth.sh_world[0] - truth.ambient_sh_world[0];
        Some(LightEstimate {
            sh_world: truth.sh_world.map(|c| c * k),
            ambient_sh_rgb: truth.ambient_sh_rgb.map(|c| c * k),
            ambient_sh_world: truth.ambient_sh_world.map(|c| c * k),
            intensity: k * lamp_c0.max(0.0) / sh::Y00,
            intensity_rgb: truth.intensity_rgb.map(|c| {
                k * lamp_c0.max(0.0) / sh::Y00 * c / truth.intensity.max(f32::MIN_POSITIVE)
            }),
            ..truth
        })
    }

    /// [`Self::image_light`] as seen from `point` (world, where virtual objects stand): the lamp
    /// as a distant light toward its centre from there, a = exposure·ρ/π·L_lamp·Ω with Ω its
    /// solid angle from there, over the environment. A lamp 2 m from the scene centre is 15 %
    /// brighter and several degrees off at an object 40 cm toward it; shading that object with
    /// the reference point's lamp would charge the compositor with the far-field error.
    /// `dominant_direction_camera` stays the reference point's (the file has no camera pose).
    pub fn image_light_at(
        &self,
        frame: &FrameLight,
        albedo: f32,
        point: Vec3,
    ) -> Option<LightEstimate> {
        let base = self.image_light(frame, albedo)?;
        let lamp = self.lights.iter().find(|l| l.name == frame.active_light)?;
        let area = lamp.area.as_ref()?;
        let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
        let to_lamp = v(area.center_world) - point;
        let toward = to_lamp.try_normalize()?;
        let cos = v(area.emitting_normal_world).dot(-toward).max(0.0);
        let omega = (area.size_m[0] * area.size_m[1]) as f32 * cos / to_lamp.length_squared();
        let k = (self.exposure as f32) * albedo / std::f32::consts::PI;
        let a = k * (lamp.radiance_rgb.iter().sum::<f64>() / 3.0) as f32 * omega;
        let y = sh::basis(toward);
        Some(LightEstimate {
            sh_world: std::array::from_fn(|i| base.ambient_sh_world[i] + a * y[i]),
            dominant_direction_world: toward,
            intensity: a,
            intensity_rgb: base
                .intensity_rgb
                .map(|c| a * c / base.intensity.max(f32::MIN_POSITIVE)),
            ..base
        })
    }

    /// The ground truth of the frame with this stamp (within half a frame at 30 Hz).
    pub fn frame_at(&self, stamp: Stamp) -> Option<&FrameLight> {
        let apart = |f: &FrameLight| (f.timestamp - stamp.secs_f64()).abs();
        self.frames
            .iter()
            .min_by(|a, b| apart(a).total_cmp(&apart(b)))
            .filter(|f| apart(f) < 1.0 / 60.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mitsuba() -> PathBuf {
        crate::test_data::mitsuba_sequence().join("lights.json")
    }

    #[test]
    fn reads_the_mitsuba_lights() {
        let f = LightsFile::load(&mitsuba()).unwrap();
        assert_eq!(f.lights.len(), 2);
        assert_eq!(f.frames.len(), 30);
        let lamp = f.lights[0].area.as_ref().unwrap();
        assert_eq!(lamp.sh_world_rgb.len(), 16);
        assert_eq!(lamp.size_m, [0.5, 0.5]);
        assert!(f.lights[1].area.is_none());
        assert_eq!(f.lights[1].radiance_rgb, [0.08; 3]);
        assert_eq!(f.reference_point_world, [0.0, 0.0, 0.45]);
        let fr = f.frame_at(Stamp::from_secs_f64(1700000000.0333)).unwrap();
        assert_eq!(fr.index, 1);
        assert!(f.frame_at(Stamp::from_secs_f64(1800000000.0)).is_none());
        let truth = f.true_light(fr).unwrap();
        assert_eq!(truth.sh_world[0], 0.978018);
        assert_eq!(truth.intensity, 40.0);
        // The true SH, evaluated toward the lamp, is larger than away from it.
        let toward = sh::evaluate(&truth.sh_world, truth.dominant_direction_world);
        assert!(toward > sh::evaluate(&truth.sh_world, -truth.dominant_direction_world) + 1.0);
        // Y₁,₋₁'s coefficient, in ARCore's basis (sh::to_arcore_rgb).
        assert_eq!(truth.ambient_sh_rgb[3..6], [0.54389; 3]);
    }

    /// Shaded with the image light, an open surface of the albedo facing the lamp has the
    /// image value the renderer's radiometry gives it: exposure·ρ/π·E.
    #[test]
    fn the_image_light_shades_a_surface_as_the_camera_records_it() {
        let f = LightsFile::load(&mitsuba()).unwrap();
        let fr = f.frame_at(Stamp::from_secs_f64(1700000000.0333)).unwrap();
        let (truth, light) = (f.true_light(fr).unwrap(), f.image_light(fr, 0.5).unwrap());
        let k = f.exposure as f32 * 0.5 / std::f32::consts::PI;
        // A constant environment of radiance 0.08 gives E = π·0.08 on an open surface; the
        // lamp's part of the constant term is L·Ω·Y₀₀ with L = 40.
        let omega =
            (truth.sh_world[0] - 0.08 * (4.0 * std::f32::consts::PI).sqrt()) / sh::Y00 / 40.0;
        assert!(
            omega > 0.0 && omega < 0.2,
            "a 0.5 m lamp at ~2 m: {omega} sr"
        );
        assert!((light.intensity - k * 40.0 * omega).abs() < 1e-4 * light.intensity);
        for (a, b) in light.sh_world.iter().zip(truth.sh_world) {
            assert!((a - k * b).abs() < 1e-6, "{a} vs {}", k * b);
        }
        // a·Y(LD) carries almost all of the lamp's SH (a small lamp is nearly directional).
        let along = sh::evaluate(&light.sh_world, light.dominant_direction_world);
        let y = sh::basis(light.dominant_direction_world);
        let lamp_only: f32 = y.iter().map(|c| c * c).sum::<f32>() * light.intensity;
        assert!(
            (along - lamp_only).abs() < 0.2 * along,
            "{along} vs {lamp_only}"
        );
    }

    /// Seen from the reference point, the lamp of the point-relative light is the file's; seen
    /// from a point toward the lamp it is brighter by the inverse square and points from there.
    #[test]
    fn the_image_light_at_a_point_is_the_lamp_seen_from_there() {
        let f = LightsFile::load(&mitsuba()).unwrap();
        let fr = f.frame_at(Stamp::from_secs_f64(1700000000.0333)).unwrap();
        let at_reference = Vec3::new(0.0, 0.0, 0.45);
        let (far, near) = (
            f.image_light(fr, 0.5).unwrap(),
            f.image_light_at(fr, 0.5, at_reference).unwrap(),
        );
        assert!(
            near.dominant_direction_world
                .angle_between(far.dominant_direction_world)
                < 1e-3
        );
        assert!(
            (near.intensity / far.intensity - 1.0).abs() < 0.02,
            "{near:?} {far:?}"
        );
        assert_eq!(near.ambient_sh_world, far.ambient_sh_world);
        let lamp = f.lights[0].area.as_ref().unwrap();
        let centre = Vec3::new(
            lamp.center_world[0] as f32,
            lamp.center_world[1] as f32,
            lamp.center_world[2] as f32,
        );
        let halfway = at_reference.lerp(centre, 0.5);
        let closer = f.image_light_at(fr, 0.5, halfway).unwrap();
        assert!(
            (closer.intensity / near.intensity - 4.0).abs() < 0.05,
            "{}",
            closer.intensity
        );
        let toward = (centre - halfway).normalize();
        assert!(closer.dominant_direction_world.angle_between(toward) < 1e-4);
        assert!(sh::evaluate(&closer.sh_world, toward) > sh::evaluate(&near.sh_world, toward));
    }

    #[test]
    fn schema_errors_name_the_field() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("lights.json");
        std::fs::write(&p, r#"{"exposure": "bright"}"#).unwrap();
        let err = LightsFile::load(&p).unwrap_err().to_string();
        assert!(err.contains("exposure"), "{err}");
        assert!(err.contains("lights.json"), "{err}");
    }
}
