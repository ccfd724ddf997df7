//! Scene files (`config/scenes/*.yaml`): analytic primitives with diffuse albedo, one rectangular
//! area lamp with its named placements, a constant environment and the camera path. World frame
//! z up, metres (the paper's 2×2×2 m workspace on a floor). The built-in scenes are embedded in
//! the library, so `arlight synth` and the sensor's synthetic source need no files at run time.
//!
//! Every struct denies unknown fields, so a misspelt key is an error that names it.
use crate::error::SynthError;
use crate::geometry::Primitive;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The scenes shipped in `config/scenes/`, embedded at build time.
const BUILTIN: &[(&str, &str)] = &[
    ("desk", include_str!("../../../config/scenes/desk.yaml")),
    ("sphere", include_str!("../../../config/scenes/sphere.yaml")),
    (
        "clutter",
        include_str!("../../../config/scenes/clutter.yaml"),
    ),
    (
        "desk_dynamic",
        include_str!("../../../config/scenes/desk_dynamic.yaml"),
    ),
    (
        "plant_leaves_view",
        include_str!("../../../config/scenes/plant_leaves_view.yaml"),
    ),
];

/// Names of the built-in scenes, for help texts and error messages.
pub fn builtin_scene_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// A loaded, validated scene.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Set from the file name or built-in name, not read from YAML.
    #[serde(skip)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Orbit target and origin of the ground-truth light direction (the Mitsuba README's (0,0,0.45)).
    #[serde(default = "default_reference_point")]
    pub reference_point: [f32; 3],
    /// Radiance of the constant white environment that surrounds the scene.
    pub environment_radiance: [f32; 3],
    pub lamp: LampSpec,
    #[serde(default)]
    pub camera: CameraPath,
    pub objects: Vec<Object>,
}

fn default_reference_point() -> [f32; 3] {
    [0.0, 0.0, 0.45]
}

/// The rectangular, one-sided (Lambertian) area lamp and where it may stand.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampSpec {
    /// Edge lengths in metres.
    pub size: [f32; 2],
    /// Emitted radiance, the same over the lamp and over directions.
    pub radiance: [f32; 3],
    /// Distance of the lamp centre from the reference point.
    pub distance: f32,
    /// Named placements; the half circle of [`default_placements`] when absent.
    #[serde(default = "default_placements")]
    pub placements: BTreeMap<String, Placement>,
    /// `switch` moves the lamp from the first to the second placement halfway through.
    #[serde(default = "default_switch")]
    pub switch: [String; 2],
}

/// A lamp position on the sphere around the reference point; the lamp faces the reference point.
/// World direction (cos el cos az, cos el sin az, sin el), as in the Mitsuba README.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    pub azimuth_deg: f32,
    pub elevation_deg: f32,
}

/// Five placements in a half circle on the camera's side of the scene (the orbit looks from −y
/// toward +y), like the paper's lamp set-up, and one behind the scene facing the camera
/// (`back`); `front_left` is the Mitsuba reference's lamp.
pub fn default_placements() -> BTreeMap<String, Placement> {
    [
        ("left", 180.0),
        ("front_left", -135.0),
        ("front", -90.0),
        ("front_right", -45.0),
        ("right", 0.0),
        ("back", 90.0),
    ]
    .into_iter()
    .map(|(n, az)| {
        (
            n.to_owned(),
            Placement {
                azimuth_deg: az,
                elevation_deg: 50.0,
            },
        )
    })
    .collect()
}

fn default_switch() -> [String; 2] {
    ["front_left".into(), "front_right".into()]
}

/// How the camera moves; the orbit defaults reproduce the Mitsuba reference's path exactly.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum CameraPath {
    /// Orbit-and-bob around the reference point, looking at it, with a gentle roll. Per frame i:
    /// azimuth = start + step·i, horizontal radius = r + r_amp·sin(r_freq·i + r_phase),
    /// height = h + h_amp·sin(h_freq·i + h_phase), roll = roll_amp·sin(roll_freq·i).
    Orbit(Orbit),
    /// A fixed camera at `eye` looking at the reference point.
    Static { eye: [f32; 3] },
}

/// Parameters of [`CameraPath::Orbit`] (angles in degrees, frequencies in degrees per frame).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Orbit {
    pub start_azimuth_deg: f64,
    pub azimuth_step_deg: f64,
    pub radius: f64,
    pub radius_amplitude: f64,
    pub radius_freq_deg: f64,
    pub radius_phase_rad: f64,
    pub height: f64,
    pub height_amplitude: f64,
    pub height_freq_deg: f64,
    pub height_phase_rad: f64,
    pub roll_amplitude_deg: f64,
    pub roll_freq_deg: f64,
}

impl Default for Orbit {
    /// Fitted to `../shared/data/mitsuba/desk_front_left/groundtruth.txt` (residual < 1e-9 m):
    /// ~5 cm and 1.5° between frames, a hand-held camera's motion at 30 Hz.
    fn default() -> Self {
        Self {
            start_azimuth_deg: -111.75,
            azimuth_step_deg: 1.5,
            radius: 1.5,
            radius_amplitude: 0.25,
            radius_freq_deg: 4.5,
            radius_phase_rad: 0.3,
            height: 1.0,
            height_amplitude: 0.15,
            height_freq_deg: 7.2,
            height_phase_rad: 1.1,
            roll_amplitude_deg: 3.0,
            roll_freq_deg: 6.0,
        }
    }
}

impl Default for CameraPath {
    fn default() -> Self {
        Self::Orbit(Orbit::default())
    }
}

/// One named primitive; `velocity` (m/s) makes it move: its offset at time t is velocity·t.
/// The shape sits under its own `shape:` key because serde cannot deny unknown fields of a
/// flattened struct.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    pub name: String,
    pub shape: Primitive,
    pub albedo: [f32; 3],
    #[serde(default)]
    pub velocity: Option<[f32; 3]>,
}

impl Object {
    /// Where the object is at time `t` seconds after the first frame.
    pub fn offset_at(&self, t: f32) -> Vec3 {
        self.velocity.map_or(Vec3::ZERO, |v| Vec3::from(v) * t)
    }
}

impl Scene {
    /// A built-in scene by name, or a scene file when `name_or_path` names an existing file or
    /// ends in `.yaml`/`.yml`.
    pub fn load(name_or_path: &str) -> Result<Self, SynthError> {
        if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, name, &format!("`{name}` (built in)"));
        }
        let path = Path::new(name_or_path);
        let looks_like_file = path.extension().is_some_and(|e| e == "yaml" || e == "yml");
        if !looks_like_file && !path.is_file() {
            return Err(SynthError::UnknownScene {
                name: name_or_path.into(),
                known: builtin_scene_names().join(", "),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|source| SynthError::SceneIo {
            path: path.to_owned(),
            source,
        })?;
        let name = path
            .file_stem()
            .map_or_else(|| name_or_path.to_owned(), |s| s.to_string_lossy().into());
        Self::parse(&text, &name, &path.display().to_string())
    }

    /// Parses scene YAML; `origin` names the source in errors.
    pub fn parse(text: &str, name: &str, origin: &str) -> Result<Self, SynthError> {
        let value: serde_yaml::Value =
            serde_yaml::from_str(text).map_err(|e| SynthError::SceneSyntax {
                origin: origin.into(),
                message: e.to_string(),
            })?;
        let mut scene: Scene =
            serde_path_to_error::deserialize(value).map_err(|e| SynthError::SceneKey {
                origin: origin.into(),
                key: e.path().to_string(),
                message: e.inner().to_string(),
            })?;
        scene.name = name.into();
        scene.validate(origin)?;
        Ok(scene)
    }

    fn validate(&self, origin: &str) -> Result<(), SynthError> {
        let bad = |what: String, value: String, reason: &str| SynthError::SceneInvalid {
            origin: origin.into(),
            what,
            value,
            reason: reason.into(),
        };
        for o in &self.objects {
            if let Err(reason) = o.shape.validate() {
                return Err(bad(
                    format!("object `{}`", o.name),
                    format!("{:?}", o.shape),
                    reason,
                ));
            }
            if o.albedo.iter().any(|a| !(0.0..=1.0).contains(a)) {
                return Err(bad(
                    format!("object `{}` albedo", o.name),
                    format!("{:?}", o.albedo),
                    "each channel must lie in 0..=1 (energy conservation)",
                ));
            }
        }
        let l = &self.lamp;
        if !(l.size.iter().all(|s| *s > 0.0) && l.distance > 0.0) {
            return Err(bad(
                "lamp size/distance".into(),
                format!("{:?} / {}", l.size, l.distance),
                "must be positive metres",
            ));
        }
        for s in &l.switch {
            if !l.placements.contains_key(s) {
                return Err(bad(
                    "lamp.switch".into(),
                    s.clone(),
                    "must name one of lamp.placements",
                ));
            }
        }
        Ok(())
    }

    /// The reference point as a vector.
    pub fn reference(&self) -> Vec3 {
        Vec3::from(self.reference_point)
    }
}
