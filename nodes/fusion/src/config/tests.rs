//! The `fusion` section: paper defaults, parsing, and every impossible value named.
use super::*;
use std::path::Path;

fn parse(text: &str) -> Result<FusionConfig, ConfigError> {
    FusionConfig::from_file(&ConfigFile::parse(text, Path::new("cfg.yaml"))?)
}

#[test]
fn defaults_are_the_papers_setup_and_valid() {
    let c = FusionConfig::default();
    assert_eq!((c.volume.resolution, c.volume.size_m), (256, 2.0));
    assert_eq!(c.tracking.iterations, [10, 5, 4]);
    assert_eq!(
        (c.tracking.distance_gate, c.tracking.normal_gate_deg),
        (0.1, 20.0)
    );
    assert_eq!(c.validate(), Ok(()));
    assert_eq!(parse("sensor: {}\n").unwrap(), c);
    assert_eq!(c.initial_pose.to_se3(), Se3::IDENTITY);
}

#[test]
fn partial_section_keeps_other_defaults() {
    let c = parse("fusion:\n  volume:\n    resolution: 64\n  aux:\n    enabled: false\n").unwrap();
    assert_eq!(c.volume.resolution, 64);
    assert_eq!(c.volume.size_m, 2.0);
    assert!(!c.aux.enabled);
    assert_eq!(c.tracking, TrackingConfig::default());
}

#[test]
fn impossible_values_are_rejected_naming_the_key() {
    type Spoil = fn(&mut FusionConfig);
    let cases: [(&str, Spoil); 15] = [
        ("volume.resolution", |c| c.volume.resolution = 100),
        ("volume.size_m", |c| c.volume.size_m = 0.0),
        ("volume.centre", |c| c.volume.centre[1] = f32::NAN),
        ("volume.truncation_voxels", |c| {
            c.volume.truncation_voxels = 0.5
        }),
        ("volume.max_weight", |c| c.volume.max_weight = 0.0),
        ("depth_range.max", |c| c.depth_range.max = 0.1),
        ("tracking.iterations", |c| c.tracking.iterations = [0; 3]),
        ("tracking.normal_gate_deg", |c| {
            c.tracking.normal_gate_deg = 120.0
        }),
        ("tracking.max_condition", |c| c.tracking.max_condition = 0.5),
        ("tracking.photometric_condition", |c| {
            c.tracking.photometric_condition = f64::NAN
        }),
        ("tracking.bilateral.sigma_depth", |c| {
            c.tracking.bilateral.sigma_depth = -1.0
        }),
        ("aux.every_n_frames", |c| c.aux.every_n_frames = 0),
        ("aux.light_lag_frames", |c| c.aux.light_lag_frames = 0),
        ("aux.light_wait_s", |c| c.aux.light_wait_s = f32::NAN),
        ("initial_pose.rotation_xyzw", |c| {
            c.initial_pose.rotation_xyzw = [0.0; 4]
        }),
    ];
    for (key, spoil) in cases {
        let mut c = FusionConfig::default();
        spoil(&mut c);
        let err = c.validate().unwrap_err();
        assert_eq!(err.key, key);
        assert!(
            err.to_string().starts_with(&format!("fusion.{key} = ")),
            "{err}"
        );
    }
}

#[test]
fn file_errors_name_file_and_full_key() {
    let err = parse("fusion:\n  volume:\n    resolution: 100\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("cfg.yaml"), "{err}");
    assert!(err.contains("`fusion.volume.resolution` = 100"), "{err}");
    let err = parse("fusion:\n  tracking:\n    distance_gat: 0.1\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("unknown field `distance_gat`"), "{err}");
}
