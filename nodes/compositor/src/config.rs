//! The `compositor` section of a parameter file. A missing key means the default, a misspelt one
//! is an error naming it.
//!
//! ```yaml
//! compositor:
//!   objects:                    # the virtual objects (default: one sphere on the desk)
//!     - name: ball
//!       shape: { type: sphere, radius: 0.06 }   # sphere {radius} | box {size} | mesh {path}
//!       albedo: [0.8, 0.8, 0.8] # linear diffuse albedo, each in [0, 1]
//!       t_world_object: { translation: [0.3, -0.25, 0.46], yaw_deg: 0.0 }  # or quaternion: [x, y, z, w]
//!       scale: 1.0
//!   mode: full                  # full | fast (OursFast: 4×4 grid, bicubic upsampling)
//!   indirect: true              # one-bounce indirect light Ii (eqs 10–12, 14)
//!   tone_map: differential      # Ic + ρ·(R′d − Rd) | reinhard (eq 13's T)
//!   key: 0.18                   # Reinhard's key a (middle grey)
//!   shadows: directional        # sh (the paper's eq 13 path) | directional (shadow rays)
//!   light_radius_deg: 7.0       # directional: the light's angular radius (penumbra)
//!   shadow_rays: 16             # directional: rays per pixel over that disc
//!   real_shadows: true          # directional: march toward the light through the real buffers
//!   real_shadow_distance: 1.5   # metres of that march
//! ```
//!
//! The paper's path exactly is `shadows: sh` with `tone_map: reinhard`. T's sampling and A_r are
//! the top-level `transfer` section, the one the light was fitted with
//! (`arlight_illumination::transfer_config`).
//!
//! Virtual albedo and l: the light fit returns A_r·l (the real albedo absorbed, module
//! `arlight_illumination::estimator`), so T·l is the linear intensity of a real surface of
//! albedo A_r. A virtual surface of albedo A_v under the same light has intensity
//! (A_v/A_r)·T′·l; `transfer.reference_albedo` is that A_r (0.5: a grey room; the desk scene's floor is 0.5
//! and its table 0.6). A virtual object of albedo 0.5 then looks exactly as bright as a real
//! surface of the same orientation.
use arlight_core::config::{ConfigError, ConfigFile};
use arlight_illumination::{TransferConfig, TransferMode};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub use arlight_core::config::InvalidParameter;

/// The section's name in a parameter file (and the stage's name).
pub const SECTION: &str = "compositor";

/// The shape of a virtual object, in its own frame (metres, before `scale`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum VirtualShape {
    /// Centred on the object origin.
    Sphere { radius: f32 },
    /// Edge lengths along the object's x, y, z, centred on the object origin.
    Box { size: [f32; 3] },
    /// A Wavefront OBJ file (all its models, triangulated); relative paths are resolved against
    /// the working directory of the process.
    Mesh { path: PathBuf },
}

/// Where an object stands: T_world_object = translate · rotate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectPose {
    /// World position of the object origin (z up).
    pub translation: [f32; 3],
    /// Rotation about the world z axis, degrees (ignored when `quaternion` is set).
    pub yaw_deg: f32,
    /// Rotation as a unit quaternion [x, y, z, w]; set either this or `yaw_deg`.
    pub quaternion: Option<[f32; 4]>,
}

impl Default for ObjectPose {
    fn default() -> Self {
        Self {
            translation: [0.0; 3],
            yaw_deg: 0.0,
            quaternion: None,
        }
    }
}

/// One virtual object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VirtualObject {
    pub name: String,
    pub shape: VirtualShape,
    /// Linear diffuse albedo per channel, in [0, 1].
    #[serde(default = "default_albedo")]
    pub albedo: [f32; 3],
    #[serde(default)]
    pub t_world_object: ObjectPose,
    /// Uniform scale of the shape.
    #[serde(default = "one")]
    pub scale: f32,
}

fn default_albedo() -> [f32; 3] {
    [0.8; 3]
}

fn one() -> f32 {
    1.0
}

/// How Rd and R′d change the camera image (module [`crate::tonemap`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToneMap {
    /// The paper's eq 13: Reinhard et al.'s global operator (ref [23]), Ls = a·R/R̄ with R̄ the
    /// log-average of Rd over the real surfaces, T(R) = Ls/(1 + Ls), Id = Ic·(1 + T(R′d) − T(Rd)).
    Reinhard,
    /// Debevec's differential rendering in the fitted units: Id = Ic + ρ·(R′d − Rd), ρ = Ic/Rd
    /// at most 1; a shadow darkens by the share of light it blocks, as the path tracer's do.
    #[default]
    #[serde(alias = "ratio")]
    Differential,
}

/// How the dominant light's shadow is rendered. The paper's SSDO path gives a virtual object
/// only the few of its N directions it blocks (2–3 at N = 64 for a 6 cm sphere), so its shadow
/// is faint and placed by the sampling; `directional` casts it explicitly toward the estimated
/// light. Scored against a path tracer under side, front and back lamps by tests/ar_truth.rs
/// (`cargo run --example ar_truth` prints the table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shadows {
    /// The paper's (eq 13): the light only through the SH transfer, Rd = T·l and R′d = T′·l;
    /// a virtual object shadows through the SSDO directions it blocks.
    Sh,
    /// The dominant light shaded and shadowed explicitly (module [`crate::directional`]):
    /// R = T·l_amb + a·max(0, n·LD)·V(x, LD) with the estimate's ambient l_amb, V from shadow
    /// rays against the virtual meshes and (`real_shadows`) a march through the real buffers.
    #[default]
    Directional,
}

/// The whole `compositor` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CompositorConfig {
    pub objects: Vec<VirtualObject>,
    /// The top-level `transfer` section (the file's, not a key of this section).
    pub transfer: TransferConfig,
    /// `fast`: transfer and indirect light on the 4×4 grid, upsampled bicubically (OursFast).
    pub mode: TransferMode,
    /// Add the one-bounce indirect light Ii (eqs 10–12, 14).
    pub indirect: bool,
    pub tone_map: ToneMap,
    /// Reinhard's key a.
    pub key: f32,
    pub shadows: Shadows,
    /// `directional`: angular radius of the light seen from the scene (the penumbra's size),
    /// degrees; 0 gives hard shadows from one ray. Default 7°: a 0.5 m lamp at 2 m.
    pub light_radius_deg: f32,
    /// `directional`: shadow rays per pixel over that disc. Every fourth ray is cast first and
    /// the rest only where those disagree (the penumbra), so umbra and lit pixels cost a quarter.
    pub shadow_rays: u32,
    /// `directional`: march toward the light through the real buffers, so the direct term is
    /// 0 in real shadows: a virtual object there gets no direct light, and a virtual shadow
    /// falling into a real one takes nothing more away. Without it Rd predicts direct light in
    /// the real shadows too, which also inflates the tone mapper's average.
    pub real_shadows: bool,
    /// Metres the real-shadow march goes toward the light.
    pub real_shadow_distance: f32,
}

impl Default for CompositorConfig {
    fn default() -> Self {
        Self {
            objects: vec![default_object()],
            transfer: TransferConfig::default(),
            mode: TransferMode::Full,
            indirect: true,
            tone_map: ToneMap::Differential,
            key: 0.18,
            shadows: Shadows::Directional,
            light_radius_deg: 7.0,
            shadow_rays: 16,
            real_shadows: true,
            real_shadow_distance: 1.5,
        }
    }
}

/// A 6 cm sphere standing on the built-in `desk` scene's table top (top face z = 0.40 m, x in
/// ±0.5, y in ±0.35), in its free front-right corner: 32 cm from the big sphere, clear of the
/// table edges, facing the default orbit (which looks from −y).
pub fn default_object() -> VirtualObject {
    VirtualObject {
        name: "sphere".into(),
        shape: VirtualShape::Sphere { radius: 0.06 },
        albedo: default_albedo(),
        t_world_object: ObjectPose {
            translation: [0.3, -0.25, 0.46],
            ..ObjectPose::default()
        },
        scale: 1.0,
    }
}

/// [`InvalidParameter::check`] for this section.
fn check(
    ok: bool,
    key: &'static str,
    value: impl ToString,
    reason: &'static str,
) -> Result<(), InvalidParameter> {
    InvalidParameter::check(SECTION, ok, key, value, reason)
}

fn positive(v: f32) -> bool {
    v.is_finite() && v > 0.0
}

impl CompositorConfig {
    /// Reads the `compositor` section of `file` and validates it; errors name the file and the
    /// full key, e.g. `compositor.sample_radius`.
    pub fn from_file(file: &ConfigFile) -> Result<Self, ConfigError> {
        file.validated_section(SECTION, Self::validate)
    }

    /// Rejects values the stage cannot work with, naming the first offending key (an object's
    /// error names the object in the value). Whether a mesh file loads is checked by
    /// [`crate::Compositor::new`].
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.transfer.validate()?;
        check(
            positive(self.key),
            "key",
            self.key,
            "Reinhard's key, finite and positive (0.18 = middle grey)",
        )?;
        check(
            self.light_radius_deg.is_finite() && (0.0..=45.0).contains(&self.light_radius_deg),
            "light_radius_deg",
            self.light_radius_deg,
            "an angle in degrees in [0, 45]",
        )?;
        check(
            (1..=1024).contains(&self.shadow_rays),
            "shadow_rays",
            self.shadow_rays,
            "between 1 and 1024 rays",
        )?;
        check(
            positive(self.real_shadow_distance),
            "real_shadow_distance",
            self.real_shadow_distance,
            "a distance in metres, finite and positive",
        )?;
        self.objects.iter().try_for_each(validate_object)
    }
}

fn validate_object(o: &VirtualObject) -> Result<(), InvalidParameter> {
    let name = &o.name;
    check(
        !name.is_empty(),
        "objects.name",
        "\"\"",
        "every object needs a name",
    )?;
    match &o.shape {
        VirtualShape::Sphere { radius } => check(
            positive(*radius),
            "objects.shape.radius",
            format!("{radius} (object `{name}`)"),
            "a radius in metres, finite and positive",
        )?,
        VirtualShape::Box { size } => check(
            size.iter().all(|s| positive(*s)),
            "objects.shape.size",
            format!("{size:?} (object `{name}`)"),
            "edge lengths in metres, finite and positive",
        )?,
        VirtualShape::Mesh { path } => check(
            !path.as_os_str().is_empty(),
            "objects.shape.path",
            format!("\"\" (object `{name}`)"),
            "the path of a Wavefront .obj file",
        )?,
    }
    check(
        o.albedo.iter().all(|a| (0.0..=1.0).contains(a)),
        "objects.albedo",
        format!("{:?} (object `{name}`)", o.albedo),
        "linear albedo, each channel in [0, 1]",
    )?;
    check(
        positive(o.scale),
        "objects.scale",
        format!("{} (object `{name}`)", o.scale),
        "a uniform scale, finite and positive",
    )?;
    let p = &o.t_world_object;
    check(
        p.translation.iter().all(|t| t.is_finite()) && p.yaw_deg.is_finite(),
        "objects.t_world_object",
        format!("{:?} yaw {} (object `{name}`)", p.translation, p.yaw_deg),
        "translation and yaw_deg must be finite",
    )?;
    if let Some(q) = p.quaternion {
        let norm = q.iter().map(|c| c * c).sum::<f32>().sqrt();
        check(
            norm.is_finite() && norm > 1e-6,
            "objects.t_world_object.quaternion",
            format!("{q:?} (object `{name}`)"),
            "a non-zero quaternion [x, y, z, w]",
        )?;
        check(
            p.yaw_deg == 0.0,
            "objects.t_world_object.yaw_deg",
            format!("{} (object `{name}`)", p.yaw_deg),
            "set either yaw_deg or quaternion, not both",
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn parse(text: &str) -> Result<CompositorConfig, ConfigError> {
        CompositorConfig::from_file(&ConfigFile::parse(text, Path::new("cfg.yaml"))?)
    }

    #[test]
    fn defaults_are_valid_and_the_transfer_section_is_read() {
        let c = CompositorConfig::default();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.transfer, TransferConfig::default());
        assert_eq!(parse("fusion: {}\n").unwrap(), c);
        assert_eq!(c.objects.len(), 1);
        let c = parse("transfer:\n  n_directions: 32\n  reference_albedo: 0.6\n").unwrap();
        assert_eq!(
            (c.transfer.n_directions, c.transfer.reference_albedo),
            (32, 0.6)
        );
        let err = parse("transfer:\n  n_directions: 4\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("`transfer.n_directions` = 4"), "{err}");
    }

    #[test]
    fn objects_parse_with_every_shape_and_rotation() {
        let c = parse(
            "compositor:\n  mode: fast\n  tone_map: reinhard\n  objects:\n    - name: a\n      shape: { type: box, size: [0.1, 0.2, 0.3] }\n      t_world_object: { translation: [1, 2, 3], quaternion: [0, 0, 0, 1] }\n    - name: b\n      shape: { type: mesh, path: bunny.obj }\n      albedo: [0.9, 0.1, 0.1]\n      scale: 2\n",
        )
        .unwrap();
        assert_eq!(c.mode, TransferMode::Fast);
        assert_eq!(c.shadows, Shadows::Directional);
        assert_eq!(
            parse("compositor:\n  shadows: sh\n").unwrap().shadows,
            Shadows::Sh
        );
        assert_eq!(c.tone_map, ToneMap::Reinhard);
        assert_eq!(
            c.objects[0].shape,
            VirtualShape::Box {
                size: [0.1, 0.2, 0.3]
            }
        );
        assert_eq!(
            c.objects[0].t_world_object.quaternion,
            Some([0.0, 0.0, 0.0, 1.0])
        );
        assert_eq!(c.objects[1].albedo, [0.9, 0.1, 0.1]);
        assert_eq!(c.objects[1].scale, 2.0);
        assert!(parse("compositor:\n  objects: []\n")
            .unwrap()
            .objects
            .is_empty());
    }

    #[test]
    fn impossible_values_are_rejected_naming_the_key() {
        type Spoil = fn(&mut CompositorConfig);
        let cases: [(&str, Spoil); 9] = [
            ("key", |c| c.key = f32::NAN),
            ("light_radius_deg", |c| c.light_radius_deg = -1.0),
            ("shadow_rays", |c| c.shadow_rays = 0),
            ("real_shadow_distance", |c| c.real_shadow_distance = 0.0),
            ("objects.shape.radius", |c| {
                c.objects[0].shape = VirtualShape::Sphere { radius: -1.0 }
            }),
            ("objects.albedo", |c| c.objects[0].albedo = [2.0, 0.0, 0.0]),
            ("objects.scale", |c| c.objects[0].scale = 0.0),
            ("objects.t_world_object.quaternion", |c| {
                c.objects[0].t_world_object.quaternion = Some([0.0; 4])
            }),
            ("objects.t_world_object.yaw_deg", |c| {
                c.objects[0].t_world_object.yaw_deg = 10.0;
                c.objects[0].t_world_object.quaternion = Some([0.0, 0.0, 0.0, 1.0]);
            }),
        ];
        for (key, spoil) in cases {
            let mut c = CompositorConfig::default();
            spoil(&mut c);
            let err = c.validate().unwrap_err();
            assert_eq!(err.key, key);
            assert!(err.to_string().starts_with(&format!("compositor.{key} = ")));
        }
    }

    #[test]
    fn file_errors_name_file_and_full_key() {
        let err = parse("compositor:\n  key: -1\n").unwrap_err().to_string();
        assert!(
            err.contains("cfg.yaml") && err.contains("`compositor.key`"),
            "{err}"
        );
        let err = parse("compositor:\n  tone_map: aces\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("compositor.tone_map"), "{err}");
        let err = parse("compositor:\n  objects:\n    - name: a\n      shape: { type: sphere, radius: 1 }\n      colour: [1, 1, 1]\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown field `colour`"), "{err}");
    }
}
