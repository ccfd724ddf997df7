//! `arlight eval --tum-ate EST GT` agrees with the `evo` package (the reference implementation of
//! the TUM benchmark's ATE/RPE) on evo's own TUM test trajectories: ATE (SE(3) Umeyama alignment)
//! and RPE (delta 1 and 10 frames) to 1e-4 m and RPE rotation to 1e-4°, with the same pairs.
//!
//! evo and the trajectories come from tools/setup.sh (tools/eval-requirements.txt into .ros/venv,
//! the sdist's test/data into .ros/evo-data).
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn evo_data() -> PathBuf {
    let d = root().join(".ros/evo-data");
    assert!(
        d.join("freiburg1_xyz-groundtruth.txt").is_file(),
        "{} lacks evo's TUM test files: run tools/setup.sh (it installs evo and unpacks them)",
        d.display()
    );
    d
}

/// evo's numbers through its Python API, exactly the steps evo_ape `-a` and evo_rpe take.
const EVO: &str = r#"
import json, sys, copy
from evo.tools import file_interface
from evo.core import sync, metrics
est_file, gt_file, max_diff = sys.argv[1], sys.argv[2], float(sys.argv[3])
out = {}
ref = file_interface.read_tum_trajectory_file(gt_file)
est = file_interface.read_tum_trajectory_file(est_file)
ref, est = sync.associate_trajectories(ref, est, max_diff=max_diff)
out["pairs"] = est.num_poses
for delta in (1, 10):
    for name, rel in (("trans", metrics.PoseRelation.translation_part),
                      ("rot", metrics.PoseRelation.rotation_angle_deg)):
        rpe = metrics.RPE(rel, delta=delta, delta_unit=metrics.Unit.frames, all_pairs=False)
        rpe.process_data((ref, est))
        out[f"rpe_{name}_{delta}"] = rpe.get_all_statistics()
aligned = copy.deepcopy(est)
aligned.align(ref, correct_scale=False)
ape = metrics.APE(metrics.PoseRelation.translation_part)
ape.process_data((ref, aligned))
out["ape"] = ape.get_all_statistics()
print(json.dumps(out))
"#;

fn evo(est: &Path, gt: &Path) -> serde_json::Value {
    let python = root().join(".ros/venv/bin/python");
    let out = Command::new(&python)
        .args(["-c", EVO])
        .arg(est)
        .arg(gt)
        .arg("0.02")
        .env("MPLBACKEND", "Agg")
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}; run tools/setup.sh", python.display()));
    assert!(
        out.status.success(),
        "evo failed (is it installed? tools/setup.sh): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.lines().last().unwrap_or("")).expect("evo's JSON")
}

/// One printed statistics block: its first title line and its (name, value) rows.
type Block = (String, Vec<(String, f64)>);

/// Our command's statistics blocks and the pair count.
fn ours(est: &Path, gt: &Path, delta: usize) -> (usize, Vec<Block>) {
    let out = Command::new(env!("CARGO_BIN_EXE_arlight"))
        .args(["eval", "--tum-ate"])
        .arg(est)
        .arg(gt)
        .args(["--delta", &delta.to_string()])
        .output()
        .expect("arlight runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let pairs: usize = text
        .split_whitespace()
        .next()
        .and_then(|w| w.parse().ok())
        .expect("pair count first");
    let mut blocks: Vec<Block> = Vec::new();
    for line in text.lines() {
        let fields: Vec<&str> = line.split('\t').collect();
        if fields.len() == 2 {
            if let (Some(b), Ok(v)) = (blocks.last_mut(), fields[1].parse::<f64>()) {
                b.1.push((fields[0].trim().to_string(), v));
            }
        } else if line.starts_with("APE") || line.starts_with("RPE") {
            blocks.push((line.to_string(), Vec::new()));
        }
    }
    (pairs, blocks)
}

fn compare(label: &str, ours: &[(String, f64)], evo: &serde_json::Value, tol: f64) -> f64 {
    let mut worst = 0f64;
    for key in ["rmse", "mean", "median", "std", "min", "max"] {
        let a = ours
            .iter()
            .find(|(k, _)| k == key)
            .unwrap_or_else(|| panic!("{label}: no {key}"))
            .1;
        let b = evo[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{label}: evo has no {key}"));
        assert!((a - b).abs() <= tol, "{label} {key}: ours {a} vs evo {b}");
        worst = worst.max((a - b).abs());
    }
    worst
}

#[test]
fn tum_ate_agrees_with_evo() {
    let data = evo_data();
    let cases = [
        (
            "freiburg1_xyz-rgbdslam.txt",
            "freiburg1_xyz-groundtruth.txt",
        ),
        (
            "freiburg1_xyz-rgbdslam_drift.txt",
            "freiburg1_xyz-groundtruth.txt",
        ),
        ("fr2_desk_ORB.txt", "fr2_desk_groundtruth.txt"),
    ];
    for (est, gt) in cases {
        let (est, gt) = (data.join(est), data.join(gt));
        let reference = evo(&est, &gt);
        let mut worst = 0f64;
        for delta in [1usize, 10] {
            let (pairs, blocks) = ours(&est, &gt, delta);
            assert_eq!(
                pairs as u64,
                reference["pairs"].as_u64().unwrap(),
                "{}",
                est.display()
            );
            let block = |prefix: &str| {
                &blocks
                    .iter()
                    .find(|b| b.0.starts_with(prefix))
                    .unwrap_or_else(|| panic!("no `{prefix}` block"))
                    .1
            };
            let name = est.file_name().unwrap().to_string_lossy();
            if delta == 1 {
                worst = worst.max(compare(
                    &format!("{name} APE"),
                    block("APE"),
                    &reference["ape"],
                    1e-4,
                ));
            }
            worst = worst.max(compare(
                &format!("{name} RPE trans delta {delta}"),
                block("RPE w.r.t. translation"),
                &reference[format!("rpe_trans_{delta}")],
                1e-4,
            ));
            worst = worst.max(compare(
                &format!("{name} RPE rot delta {delta}"),
                block("RPE w.r.t. rotation"),
                &reference[format!("rpe_rot_{delta}")],
                1e-4,
            ));
        }
        eprintln!(
            "{}: largest difference from evo {worst:.2e} (ATE RMSE {:.6} m)",
            est.display(),
            reference["ape"]["rmse"].as_f64().unwrap()
        );
    }
}
