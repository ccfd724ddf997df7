//! `arlight bench --peer open3d`: the same frames through Open3D's TSDF fusion (tensor
//! VoxelBlockGrid on the CPU, `tools/peer_open3d.py` in the peer venv `.ros/peer` that
//! tools/setup.sh installs), at the bench's voxel size, truncation and depth range, each frame
//! from its ground-truth pose, in the same run as our pipeline. Compared: Open3D's integrate +
//! ray cast against our `integrate` + `raycast` spans (ours also casts the auxiliary views on
//! their schedule, so the comparison favours the peer).
use anyhow::{bail, Context, Result};
use arlight_fusion::FusionConfig;
use arlight_pipeline::RowStats;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

/// What the peer measured.
pub struct PeerMeasured {
    pub version: String,
    /// Pixels of the last frame's ray cast that found a surface (a wrong pose finds none).
    pub hit_share: f64,
    pub integrate: RowStats,
    pub ray_cast: RowStats,
}

/// Runs Open3D on the first `frames` frames of `data` with `fusion`'s volume; the first
/// `warmup` frames are left out as in our rows.
pub fn open3d(
    root: &Path,
    data: &Path,
    fusion: &FusionConfig,
    frames: usize,
    warmup: usize,
) -> Result<PeerMeasured> {
    let python = root.join(".ros/peer/bin/python");
    if !python.exists() {
        bail!(
            "{} not found: run tools/setup.sh, which installs Open3D for --peer there",
            python.display()
        );
    }
    let voxel = fusion.volume.size_m / fusion.volume.resolution as f32;
    let out = std::process::Command::new(&python)
        .arg(root.join("tools/peer_open3d.py"))
        .arg(data)
        .args([
            voxel.to_string(),
            fusion.volume.truncation_voxels.to_string(),
            fusion.depth_range.max.to_string(),
            frames.to_string(),
        ])
        .output()
        .with_context(|| format!("cannot run {}", python.display()))?;
    if !out.status.success() {
        bail!(
            "tools/peer_open3d.py failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).context("tools/peer_open3d.py printed no JSON")?;
    let times = |key: &str| -> Result<RowStats> {
        let ms = v[key]
            .as_array()
            .with_context(|| format!("tools/peer_open3d.py: no `{key}`"))?;
        Ok(RowStats::of(ms.iter().skip(warmup).filter_map(|x| {
            x.as_f64().map(|ms| Duration::from_secs_f64(ms * 1e-3))
        })))
    };
    Ok(PeerMeasured {
        version: v["open3d"].as_str().unwrap_or("?").to_owned(),
        hit_share: v["hit_share_last_frame"].as_f64().unwrap_or(0.0),
        integrate: times("integrate_ms")?,
        ray_cast: times("ray_cast_ms")?,
    })
}

/// The table: the peer's rows beside our spans, and the ratio.
pub fn table(p: &PeerMeasured, ours_integrate_ms: f64, ours_raycast_ms: f64) -> String {
    let mut t = format!(
        "Fusion beside Open3D {} (VoxelBlockGrid, CPU) on the same frames, voxel size and truncation; mean ms per frame\n\n",
        p.version
    );
    t += "| | integrate | ray cast | total |\n|---|---:|---:|---:|\n";
    let ours = ours_integrate_ms + ours_raycast_ms;
    let peer = p.integrate.mean_ms + p.ray_cast.mean_ms;
    let _ = writeln!(
        t,
        "| arlight (spans `integrate`, `raycast`) | {ours_integrate_ms:.1} | {ours_raycast_ms:.1} | {ours:.1} |"
    );
    let _ = writeln!(
        t,
        "| Open3D | {:.1} | {:.1} | {peer:.1} |",
        p.integrate.mean_ms, p.ray_cast.mean_ms
    );
    let _ = writeln!(t, "| arlight / Open3D | | | {:.2} |", ours / peer);
    let _ = writeln!(
        t,
        "\nOpen3D's last ray cast found a surface for {:.0}% of the pixels.",
        p.hit_share * 100.0
    );
    t
}

pub fn json(p: &PeerMeasured, ours_integrate_ms: f64, ours_raycast_ms: f64) -> serde_json::Value {
    let peer = p.integrate.mean_ms + p.ray_cast.mean_ms;
    serde_json::json!({
        "open3d": p.version,
        "hit_share_last_frame": p.hit_share,
        "integrate_ms_mean": p.integrate.mean_ms,
        "ray_cast_ms_mean": p.ray_cast.mean_ms,
        "ours_integrate_ms_mean": ours_integrate_ms,
        "ours_raycast_ms_mean": ours_raycast_ms,
        "ratio": (ours_integrate_ms + ours_raycast_ms) / peer,
    })
}
