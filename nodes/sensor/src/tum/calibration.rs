//! Which camera a TUM folder was recorded with. In order of precedence: a `calibration.yaml` in
//! the folder (it travels with the images, so it wins; its keys: [`CAMERA_KEYS`] and
//! [`NOTE_KEYS`]), explicit `sensor.intrinsics`, then a preset: the published calibrations of the
//! TUM RGB-D Freiburg 1/2/3 color cameras, or the ROS default.
use crate::error::{InvalidOption, SourceError};
use arlight_core::Intrinsics;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// TUM's depth PNG scale: a value of 5000 is one metre.
pub const TUM_DEPTH_SCALE: f32 = 5000.0;

/// A named camera calibration (TUM RGB-D "file formats" page, color cameras at 640×480).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntrinsicsPreset {
    /// `fr1`/`fr2`/`fr3` from a `freiburg1/2/3` in the folder name (TUM's own naming,
    /// `rgbd_dataset_freiburg1_xyz`), the ROS default otherwise.
    #[default]
    Auto,
    Fr1,
    Fr2,
    Fr3,
    /// fx = fy = 525, principal point at the image centre: what TUM recommends when unsure.
    RosDefault,
}

impl IntrinsicsPreset {
    /// Replaces `Auto` by the preset the folder name implies.
    pub fn resolve(self, folder: &Path) -> Self {
        if self != Self::Auto {
            return self;
        }
        let name = folder
            .file_name()
            .map(|n| n.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        [
            ("freiburg1", Self::Fr1),
            ("freiburg2", Self::Fr2),
            ("freiburg3", Self::Fr3),
        ]
        .into_iter()
        .find(|(tag, _)| name.contains(tag))
        .map_or(Self::RosDefault, |(_, p)| p)
    }

    /// fx, fy, cx, cy of the preset (`Auto` as the ROS default; call [`Self::resolve`] first).
    pub fn intrinsics(self) -> Intrinsics {
        let (fx, fy, cx, cy) = match self {
            Self::Fr1 => (517.3, 516.5, 318.6, 255.3),
            Self::Fr2 => (520.9, 521.0, 325.1, 249.7),
            Self::Fr3 => (535.4, 539.2, 320.1, 247.6),
            Self::Auto | Self::RosDefault => (525.0, 525.0, 319.5, 239.5),
        };
        Intrinsics {
            width: 640,
            height: 480,
            fx,
            fy,
            cx,
            cy,
        }
    }

    /// The published plumb_bob coefficients: fr1 and fr2 images are not undistorted, fr3 are.
    pub fn distortion(self) -> [f64; 5] {
        match self {
            Self::Fr1 => [0.2624, -0.9531, -0.0054, 0.0026, 1.1633],
            Self::Fr2 => [0.2312, -0.7849, -0.0033, -0.0001, 0.9172],
            Self::Fr3 | Self::Auto | Self::RosDefault => [0.0; 5],
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Fr1 => "fr1",
            Self::Fr2 => "fr2",
            Self::Fr3 => "fr3",
            Self::RosDefault => "ros_default",
        }
    }
}

/// The camera a folder's images are read with.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub intrinsics: Intrinsics,
    pub distortion: [f64; 5],
    /// Depth PNG units per metre.
    pub depth_scale: f32,
    /// Where the calibration came from, for error messages ("preset fr1", a file path …).
    pub origin: String,
}

/// The keys of `calibration.yaml` that set the camera (`depth_scale` and `distortion` optional).
pub const CAMERA_KEYS: [&str; 8] = [
    "width",
    "height",
    "fx",
    "fy",
    "cx",
    "cy",
    "depth_scale",
    "distortion",
];

/// Keys our renderers (and the Mitsuba reference sequences) write to describe the images: for
/// people and other tools (`arlight eval` reads `depth_noise`), not read here.
pub const NOTE_KEYS: [&str; 6] = [
    "camera_model",
    "fps",
    "depth_type",
    "color_encoding",
    "exposure",
    "depth_noise",
];

/// The [`CAMERA_KEYS`] of `calibration.yaml`. Only those keys reach it, so `deny_unknown_fields`
/// turns a camera key without a field here into an error instead of a value skipped.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CalibrationFile {
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    width: u32,
    height: u32,
    depth_scale: Option<f32>,
    /// plumb_bob k1 k2 p1 p2 k3; absent = images without distortion.
    distortion: Option<[f64; 5]>,
}

/// Why `key` is not a key of `calibration.yaml`: the closest known key when it is a likely
/// misspelling, and every key there is. A key the reader does not know is refused rather than
/// skipped, because a misspelt `depth_scale` would otherwise fall back to the default and scale
/// every depth image wrongly without a word.
fn unknown_key(key: &str) -> String {
    let lower = key.to_lowercase();
    let closest = CAMERA_KEYS
        .iter()
        .chain(&NOTE_KEYS)
        .map(|k| (strsim::damerau_levenshtein(&lower, k), *k))
        .min_by_key(|(d, _)| *d)
        .filter(|(d, _)| *d <= (key.len() / 3).max(1));
    let hint = closest.map_or(String::new(), |(_, k)| format!(" (did you mean {k}?)"));
    format!(
        "unknown key `{key}`{hint}; the keys are {} (the camera) and {} (notes)",
        CAMERA_KEYS.join(" "),
        NOTE_KEYS.join(" ")
    )
}

/// The camera keys of a `calibration.yaml` mapping, after refusing keys that are neither camera
/// nor note keys.
fn camera_keys(text: &str) -> Result<serde_yaml::Mapping, String> {
    let value: serde_yaml::Value = serde_yaml::from_str(text).map_err(|e| e.to_string())?;
    let serde_yaml::Value::Mapping(map) = value else {
        return Err("not a mapping of `key: value` lines".into());
    };
    let mut camera = serde_yaml::Mapping::new();
    for (key, value) in map {
        let name = match key.as_str() {
            Some(name) => name.to_owned(),
            None => serde_yaml::to_string(&key)
                .map_or_else(|_| format!("{key:?}"), |s| s.trim().to_owned()),
        };
        if CAMERA_KEYS.contains(&name.as_str()) {
            camera.insert(key, value);
        } else if !NOTE_KEYS.contains(&name.as_str()) {
            return Err(unknown_key(&name));
        }
    }
    Ok(camera)
}

const DEPTH_SCALE_RULE: &str =
    "must be finite and positive (depth PNG units per metre, 5000 for TUM)";

fn depth_scale_ok(scale: f32) -> bool {
    scale.is_finite() && scale > 0.0
}

/// Checks a configured depth scale (`sensor.depth_scale`).
pub fn check_depth_scale(scale: f32) -> Result<f32, InvalidOption> {
    if depth_scale_ok(scale) {
        Ok(scale)
    } else {
        Err(InvalidOption {
            key: "depth_scale",
            value: scale.to_string(),
            reason: DEPTH_SCALE_RULE.into(),
        })
    }
}

/// Checks explicit intrinsics (`sensor.intrinsics`).
pub fn check_intrinsics(k: &Intrinsics) -> Result<(), InvalidOption> {
    k.validate().map_err(|e| InvalidOption {
        key: "intrinsics",
        value: format!(
            "{{width: {}, height: {}, fx: {}, fy: {}, cx: {}, cy: {}}}",
            k.width, k.height, k.fx, k.fy, k.cx, k.cy
        ),
        reason: e.to_string(),
    })
}

/// Reads a folder's `calibration.yaml`; its `depth_scale`, when absent, is `default_scale`.
pub fn read_calibration(path: &Path, default_scale: f32) -> Result<Camera, SourceError> {
    let bad = |reason: String| SourceError::Calibration {
        path: path.to_owned(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let camera = serde_yaml::Value::Mapping(camera_keys(&text).map_err(bad)?);
    let file: CalibrationFile = serde_path_to_error::deserialize(camera).map_err(|e| {
        let key = e.path().to_string();
        if key == "." {
            bad(e.inner().to_string())
        } else {
            bad(format!("key `{key}`: {}", e.inner()))
        }
    })?;
    let intrinsics = Intrinsics {
        width: file.width,
        height: file.height,
        fx: file.fx,
        fy: file.fy,
        cx: file.cx,
        cy: file.cy,
    };
    intrinsics.validate().map_err(|e| bad(e.to_string()))?;
    let distortion = file.distortion.unwrap_or([0.0; 5]);
    if let Some(k) = distortion.iter().find(|k| !k.is_finite()) {
        return Err(bad(format!(
            "distortion holds {k}: the five plumb_bob coefficients k1 k2 p1 p2 k3 must be finite"
        )));
    }
    let depth_scale = match file.depth_scale {
        Some(s) if depth_scale_ok(s) => s,
        Some(s) => return Err(bad(format!("depth_scale = {s} {DEPTH_SCALE_RULE}"))),
        None => check_depth_scale(default_scale)?,
    };
    Ok(Camera {
        intrinsics,
        distortion,
        depth_scale,
        origin: path.display().to_string(),
    })
}

/// The camera of `folder`: its calibration.yaml, else `explicit`, else `preset`; `depth_scale`
/// unless calibration.yaml sets one.
pub fn resolve_camera(
    folder: &Path,
    explicit: Option<Intrinsics>,
    preset: IntrinsicsPreset,
    depth_scale: f32,
) -> Result<Camera, SourceError> {
    let file = folder.join("calibration.yaml");
    if file.is_file() {
        return read_calibration(&file, depth_scale);
    }
    let (intrinsics, distortion, origin) = match explicit {
        Some(k) => {
            check_intrinsics(&k)?;
            (k, [0.0; 5], "sensor.intrinsics".to_owned())
        }
        None => {
            let p = preset.resolve(folder);
            let origin = format!("preset {}", p.name());
            (p.intrinsics(), p.distortion(), origin)
        }
    };
    let depth_scale = check_depth_scale(depth_scale)?;
    Ok(Camera {
        intrinsics,
        distortion,
        depth_scale,
        origin,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_preset_follows_the_tum_folder_name() {
        let p = IntrinsicsPreset::Auto;
        assert_eq!(
            p.resolve(Path::new("/data/rgbd_dataset_freiburg1_xyz")),
            IntrinsicsPreset::Fr1
        );
        assert_eq!(
            p.resolve(Path::new("rgbd_dataset_Freiburg3_long_office")),
            IntrinsicsPreset::Fr3
        );
        assert_eq!(
            p.resolve(Path::new("/tmp/mine")),
            IntrinsicsPreset::RosDefault
        );
        assert_eq!(
            IntrinsicsPreset::Fr2.resolve(Path::new("freiburg1")),
            IntrinsicsPreset::Fr2
        );
    }

    #[test]
    fn presets_hold_the_published_values() {
        let k = IntrinsicsPreset::Fr2.intrinsics();
        assert_eq!((k.fx, k.fy, k.cx, k.cy), (520.9, 521.0, 325.1, 249.7));
        assert_eq!(
            IntrinsicsPreset::RosDefault.intrinsics(),
            Intrinsics::kinect_vga()
        );
        assert_eq!(IntrinsicsPreset::Fr1.distortion()[0], 0.2624);
        assert_eq!(IntrinsicsPreset::Fr3.distortion(), [0.0; 5]);
    }

    #[test]
    fn calibration_file_wins_with_its_notes_and_distortion() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("calibration.yaml"),
            "# note\ncamera_model: pinhole\nwidth: 320\nheight: 240\nfx: 300\nfy: 301\ncx: 160\ncy: 120\ndistortion: [0.1, -0.2, 0, 0, 0.3]\n",
        )
        .unwrap();
        let cam = resolve_camera(dir.path(), None, IntrinsicsPreset::Fr1, 5000.0).unwrap();
        assert_eq!((cam.intrinsics.width, cam.intrinsics.fy), (320, 301.0));
        assert_eq!(cam.depth_scale, 5000.0);
        assert_eq!(cam.distortion, [0.1, -0.2, 0.0, 0.0, 0.3]);
        assert!(cam.origin.ends_with("calibration.yaml"));
    }

    #[test]
    fn every_camera_and_note_key_is_read() {
        // What arlight synth writes: every key of CAMERA_KEYS and NOTE_KEYS once.
        let text = "camera_model: pinhole\nwidth: 640\nheight: 480\nfx: 525.0\nfy: 525.0\ncx: 319.5\ncy: 239.5\ndepth_scale: 1000.0\ndistortion: [0.0, 0.0, 0.0, 0.0, 0.0]\nfps: 30.0\ndepth_type: z_along_optical_axis\ncolor_encoding: srgb_8bit (linear radiance * exposure, clipped)\nexposure: 1.0\ndepth_noise: kinect\n";
        let keys: Vec<&str> = text.lines().map(|l| l.split(':').next().unwrap()).collect();
        let mut known: Vec<&str> = CAMERA_KEYS.iter().chain(&NOTE_KEYS).copied().collect();
        known.sort_unstable();
        assert_eq!(keys.len(), known.len());
        assert!(
            keys.iter().all(|k| known.binary_search(k).is_ok()),
            "{keys:?}"
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("calibration.yaml");
        std::fs::write(&path, text).unwrap();
        let cam = read_calibration(&path, 5000.0).unwrap();
        assert_eq!(cam.depth_scale, 1000.0);
        assert_eq!(cam.intrinsics, Intrinsics::kinect_vga());
    }

    #[test]
    fn unknown_keys_suggest_the_closest() {
        assert!(
            unknown_key("depthscale").starts_with("unknown key `depthscale` (did you mean depth_scale?); the keys are width height fx fy cx cy depth_scale distortion (the camera) and camera_model fps"),
            "{}",
            unknown_key("depthscale")
        );
        assert!(unknown_key("Depth_Scale").contains("did you mean depth_scale?"));
        assert!(unknown_key("fz").contains("did you mean fx?"));
        assert!(unknown_key("focal_length").starts_with("unknown key `focal_length`; the keys are"));
        let err = camera_keys("[1, 2]").unwrap_err();
        assert!(err.contains("not a mapping"), "{err}");
        let err = camera_keys("fx: 1\n3: 4\n").unwrap_err();
        assert!(err.starts_with("unknown key `3`"), "{err}");
    }

    #[test]
    fn explicit_intrinsics_beat_the_preset() {
        let dir = tempfile::tempdir().unwrap();
        let k = Intrinsics {
            fx: 600.0,
            ..Intrinsics::kinect_vga()
        };
        let cam = resolve_camera(dir.path(), Some(k), IntrinsicsPreset::Fr1, 1000.0).unwrap();
        assert_eq!(cam.intrinsics, k);
        assert_eq!(cam.depth_scale, 1000.0);
        let cam = resolve_camera(dir.path(), None, IntrinsicsPreset::Fr1, 5000.0).unwrap();
        assert_eq!(cam.origin, "preset fr1");
        let err = resolve_camera(dir.path(), None, IntrinsicsPreset::Fr1, 0.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`sensor.depth_scale` = 0: must be finite and positive (depth PNG units per metre, 5000 for TUM)"
        );
        let bad = Intrinsics { fy: f32::NAN, ..k };
        let err = resolve_camera(dir.path(), Some(bad), IntrinsicsPreset::Fr1, 5000.0).unwrap_err();
        assert!(
            err.to_string()
                .contains("`sensor.intrinsics` = {width: 640"),
            "{err}"
        );
        assert!(err.to_string().contains("fy = NaN"), "{err}");
    }
}
