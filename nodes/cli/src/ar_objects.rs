//! The AR check's objects: a compositor config's virtual objects made real for the path tracer
//! (`arlight synth --ar-objects`), and the check that a dataset's truth shows the objects the
//! compositor inserts (`arlight eval --ar`). One conversion, so the two can never disagree.
use anyhow::{bail, Context, Result};
use arlight_compositor::mesh::world_from_object;
use arlight_compositor::{CompositorConfig, VirtualShape};
use arlight_core::config::ConfigFile;
use arlight_synth::dataset::{AR_OBJECTS_FILE, AR_RGB_DIR};
use arlight_synth::geometry::Primitive;
use arlight_synth::scene::Object;
use glam::Vec3;
use std::path::Path;

/// The compositor section of `spec`: `default` for the compositor's defaults, else a parameter
/// file's `compositor:` section.
pub fn compositor_config(spec: &str) -> Result<CompositorConfig> {
    if spec == "default" {
        return Ok(CompositorConfig::default());
    }
    let file = ConfigFile::load(Path::new(spec))?;
    Ok(CompositorConfig::from_file(&file)?)
}

/// The virtual objects of `config` as real objects of the path tracer, in the world frame.
/// Spheres and boxes turned about the vertical only: the tracer has no meshes and its boxes turn
/// by a yaw.
pub fn real_objects(config: &CompositorConfig) -> Result<Vec<Object>> {
    config
        .objects
        .iter()
        .map(|o| {
            let (scale, rotation, translation) =
                world_from_object(o).to_scale_rotation_translation();
            let center = translation.to_array();
            let shape = match &o.shape {
                VirtualShape::Sphere { radius } => Primitive::Sphere {
                    center,
                    radius: radius * scale.x,
                },
                VirtualShape::Box { size } => {
                    let (axis, angle) = rotation.to_axis_angle();
                    let yaw = if angle.abs() < 1e-6 {
                        0.0
                    } else if axis.z.abs() > 1.0 - 1e-5 {
                        angle * axis.z.signum()
                    } else {
                        bail!(
                            "object `{}`: the path tracer's boxes turn about the vertical only; \
                             give its t_world_object a yaw_deg (or a quaternion about z)",
                            o.name
                        );
                    };
                    Primitive::Box {
                        center,
                        size: (Vec3::from(*size) * scale).to_array(),
                        yaw_deg: yaw.to_degrees(),
                    }
                }
                VirtualShape::Mesh { path } => bail!(
                    "object `{}` is the mesh {}: the path tracer renders spheres and boxes only; \
                     give the AR check spheres and boxes",
                    o.name,
                    path.display()
                ),
            };
            Ok(Object {
                name: o.name.clone(),
                shape,
                albedo: o.albedo,
                velocity: None,
            })
        })
        .collect()
}

/// Fails unless `folder` holds the truth of inserting exactly `config`'s objects: `rgb_ar/` and
/// an `ar_objects.json` equal to [`real_objects`] of `config`.
pub fn check_dataset(folder: &Path, config: &CompositorConfig) -> Result<()> {
    let file = folder.join(AR_OBJECTS_FILE);
    let render_hint = "render it with `arlight synth --ar-objects <the same config> …`";
    if !folder.join(AR_RGB_DIR).is_dir() || !file.is_file() {
        bail!(
            "{} has no {AR_RGB_DIR}/ and {AR_OBJECTS_FILE} (the truth of inserting the virtual \
             objects): {render_hint}",
            folder.display()
        );
    }
    let text =
        std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
    let recorded: Vec<Object> = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a list of objects", file.display()))?;
    if recorded != real_objects(config)? {
        bail!(
            "{} shows other objects than the compositor config inserts: {render_hint}",
            file.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_compositor::{ObjectPose, VirtualObject};

    fn object(shape: VirtualShape, pose: ObjectPose, scale: f32) -> CompositorConfig {
        CompositorConfig {
            objects: vec![VirtualObject {
                name: "o".into(),
                shape,
                albedo: [0.5, 0.6, 0.7],
                t_world_object: pose,
                scale,
            }],
            ..CompositorConfig::default()
        }
    }

    #[test]
    fn spheres_and_yawed_boxes_convert_with_their_scale() {
        let pose = ObjectPose {
            translation: [1.0, 2.0, 3.0],
            yaw_deg: 30.0,
            quaternion: None,
        };
        let sphere = real_objects(&object(
            VirtualShape::Sphere { radius: 0.1 },
            pose.clone(),
            2.0,
        ))
        .unwrap();
        let Primitive::Sphere { center, radius } = sphere[0].shape else {
            panic!("{sphere:?}");
        };
        assert_eq!(center, [1.0, 2.0, 3.0]);
        assert!((radius - 0.2).abs() < 1e-6);
        assert_eq!(sphere[0].albedo, [0.5, 0.6, 0.7]);
        let size = [0.1, 0.2, 0.3];
        let boxed = real_objects(&object(VirtualShape::Box { size }, pose, 1.0)).unwrap();
        let Primitive::Box {
            size: s, yaw_deg, ..
        } = boxed[0].shape
        else {
            panic!("{boxed:?}");
        };
        assert!((yaw_deg - 30.0).abs() < 1e-3, "{yaw_deg}");
        assert!(s.iter().zip(size).all(|(a, b)| (a - b).abs() < 1e-6));
    }

    #[test]
    fn tilted_boxes_and_meshes_are_refused_by_name() {
        let tilted = ObjectPose {
            quaternion: Some([0.3826834, 0.0, 0.0, 0.9238795]),
            ..ObjectPose::default()
        };
        let box_size = VirtualShape::Box { size: [0.1; 3] };
        let e = real_objects(&object(box_size, tilted, 1.0)).unwrap_err();
        assert!(
            e.to_string().contains("`o`") && e.to_string().contains("yaw_deg"),
            "{e}"
        );
        let mesh = VirtualShape::Mesh {
            path: "bunny.obj".into(),
        };
        let e = real_objects(&object(mesh, ObjectPose::default(), 1.0)).unwrap_err();
        assert!(e.to_string().contains("bunny.obj"), "{e}");
    }

    #[test]
    fn a_dataset_without_the_truth_or_with_other_objects_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let config = CompositorConfig::default();
        let e = check_dataset(dir.path(), &config).unwrap_err();
        assert!(e.to_string().contains("arlight synth --ar-objects"), "{e}");
        std::fs::create_dir(dir.path().join(AR_RGB_DIR)).unwrap();
        let mut other = real_objects(&config).unwrap();
        other[0].albedo = [0.1; 3];
        let json = serde_json::to_string(&other).unwrap();
        std::fs::write(dir.path().join(AR_OBJECTS_FILE), json).unwrap();
        let e = check_dataset(dir.path(), &config).unwrap_err();
        assert!(e.to_string().contains("other objects"), "{e}");
        let json = serde_json::to_string(&real_objects(&config).unwrap()).unwrap();
        std::fs::write(dir.path().join(AR_OBJECTS_FILE), json).unwrap();
        check_dataset(dir.path(), &config).unwrap();
    }
}
