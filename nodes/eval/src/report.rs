//! Everything `arlight eval` writes into its output folder, from the per-frame records:
//!
//! ```text
//! DIR/results.json                  every sequence, its summary and every frame (docs/evaluation.md)
//! DIR/report.md                     the tables and the pictures below
//! DIR/boxplot_<scene>.png           angular error per lamp of each scene (Fig. 8)
//! DIR/<sequence>/trajectory.txt     the tracked poses, TUM format
//! DIR/<sequence>/error.png          angular error over time
//! DIR/<sequence>/environment.png    estimated vs true light of the last frame
//! DIR/<sequence>/trajectory.png     trajectory from above, estimated vs true
//! DIR/<sequence>/ar/NNNN.png        AR check: truth | ours | camera | error (written by the runner)
//! DIR/<sequence>/ar_true_light/     the same under the true light
//! DIR/<sequence>/ar_paper/          the same through the paper's path (eq 13 exactly)
//! DIR/<sequence>/ar_pasted/         the same with the objects pasted under a constant light
//! ```
//!
//! A value that was not measured is printed as "—", never NaN.
use crate::plots::{self, BoxGroup, PlotError};
use crate::records::ResultsFile;
use arlight_core::pose::format_tum_trajectory;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("cannot encode results.json: {0}")]
    Json(#[from] serde_json::Error),
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })
}

/// `value` with `digits` decimals, or "—" when absent or not finite.
pub fn fmt(value: Option<f64>, digits: usize) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "—".into(),
    }
}

/// A sequence name made safe as a folder name.
pub fn folder_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The summary table of every sequence (also what `--report` writes into docs/results.md).
pub fn summary_table(results: &ResultsFile) -> String {
    let mut t = String::from(
        "| sequence | frames | angle median / p90 (°) | re-converged after switch (s) | ATE RMSE (mm) | RPE trans / rot (mm, °) | depth error Gr / Dc (mm) | Gr/Dc | untracked |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for seq in &results.sequences {
        let s = &seq.summary;
        let mm = |v: Option<f64>| fmt(v.map(|x| x * 1000.0), 1);
        let reconv = match (s.reconverged, s.reconvergence_s) {
            (Some(true), t) => fmt(t, 2),
            (Some(false), _) => "never".into(),
            (None, _) => "—".into(),
        };
        let _ = writeln!(
            t,
            "| {} | {} | {} / {} | {} | {} | {} / {} | {} / {} | {} | {} |",
            seq.name,
            s.frames,
            fmt(s.angle_median_deg, 1),
            fmt(s.angle_p90_deg, 1),
            reconv,
            mm(s.ate.map(|a| a.rmse)),
            mm(s.rpe_translation.map(|a| a.rmse)),
            fmt(s.rpe_rotation_deg.map(|a| a.rmse), 2),
            mm(s.depth_gr_mean_abs_m),
            mm(s.depth_dc_mean_abs_m),
            fmt(s.depth_ratio_gr_dc, 2),
            s.untracked_frames,
        );
    }
    t
}

/// The AR frames' errors per sequence that has them (sRGB levels 0–255, module [`crate::ar`]);
/// `None` when no sequence has the truth of inserting its virtual objects.
pub fn ar_table(results: &ResultsFile) -> Option<String> {
    let mut t = String::from(
        "| sequence | AR frames | object (bias) | effect | no shadow | effect / no shadow | outside mean / max | true light: object (bias) | true light: effect / no shadow | paper: object | paper: effect / no shadow | pasted: object |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut any = false;
    for seq in &results.sequences {
        let Some(a) = seq.summary.ar else { continue };
        any = true;
        let (truth, paper) = (seq.summary.ar_true_light, seq.summary.ar_paper);
        let pasted = seq.summary.ar_pasted;
        let _ = writeln!(
            t,
            "| {} | {} | {:.1} ({:+.1}) | {:.1} | {:.1} | {:.2} | {:.3} / {:.0} | {} | {} | {} | {} | {} |",
            seq.name,
            a.frames,
            a.object,
            a.object_bias,
            a.effect,
            a.no_shadow,
            a.effect_ratio,
            a.outside_mean,
            a.outside_max,
            truth.map_or("—".into(), |t| format!("{:.1} ({:+.1})", t.object, t.object_bias)),
            fmt(truth.map(|t| t.effect_ratio), 2),
            fmt(paper.map(|p| p.object), 1),
            fmt(paper.map(|p| p.effect_ratio), 2),
            pasted.map_or("—".into(), |p| format!("{:.1} ({:+.1})", p.object, p.object_bias)),
        );
    }
    any.then_some(t)
}

/// The groups of the box plots: per scene (sequences without one under "other"), one box per
/// sequence, labelled by its lamp.
fn box_groups(results: &ResultsFile) -> BTreeMap<String, Vec<BoxGroup>> {
    let mut scenes: BTreeMap<String, Vec<BoxGroup>> = BTreeMap::new();
    for seq in &results.sequences {
        let values: Vec<f64> = seq
            .frames
            .iter()
            .filter_map(|f| f.angle_error_deg)
            .collect();
        let scene = seq.scene.clone().unwrap_or_else(|| "other".into());
        let label = seq.lamp.clone().unwrap_or_else(|| seq.name.clone());
        // Noise variants of the same lamp get their own box, so say which is which.
        let label = if seq.name.contains("kinect") {
            format!("{label} (noise)")
        } else {
            label
        };
        scenes
            .entry(scene)
            .or_default()
            .push(BoxGroup { label, values });
    }
    scenes
}

/// Writes results.json, the trajectories, the pictures and report.md into `dir`; returns the
/// files written.
pub fn write_all(dir: &Path, results: &ResultsFile) -> Result<Vec<PathBuf>, ReportError> {
    let mut written = Vec::new();
    let mkdir = |p: &Path| {
        std::fs::create_dir_all(p).map_err(|source| ReportError::Io {
            path: p.to_owned(),
            source,
        })
    };
    mkdir(dir)?;
    let json = dir.join("results.json");
    write(&json, &serde_json::to_string_pretty(results)?)?;
    written.push(json);

    let mut md = format!(
        "# arlight evaluation\n\nMode `{}`, {} sequences. Angular error is the angle between the \
         estimated and the true dominant light direction (world frame); ATE is after rigid \
         alignment of the tracked onto the true positions (TUM/evo); RPE over 1 frame; depth \
         errors are mean absolute errors against the noiseless depth on the pixels Gr, Dc and \
         the truth share. \"—\": not measured (no ground truth).\n\n## Summary\n\n{}\n",
        results.mode,
        results.sequences.len(),
        summary_table(results)
    );

    if let Some(table) = ar_table(results) {
        let _ = writeln!(
            md,
            "## AR frames against the truth of inserting the objects\n\nMean absolute sRGB \
             error (levels 0–255): object = where a virtual object is in front, with its mean signed \
             error in brackets (> 0: drawn too bright as a whole); effect = the \
             other pixels the objects change by more than {} levels (shadows, bounce light); no \
             shadow = the camera frame itself over the effect region; outside = the AR frame \
             against the camera frame everywhere else (differential rendering leaves it as it \
             was). True light: the same frames shaded with the true light instead of the \
             estimate, the compositor's own share of the error. Paper: the same frames through \
             the paper's path (SSDO shadows and Reinhard's operator, eq 13) with the estimate, \
             the baseline. Pasted: the objects shaded by a constant light as bright as the \
             camera frame's mean (an AR app without light estimation) and pasted over it with no \
             shadow (its effect error is the no-shadow column). Pictures: `<sequence>/ar/` (and \
             `<sequence>/ar_true_light/`, `<sequence>/ar_paper/`, `<sequence>/ar_pasted/`).\n\n{table}",
            crate::ar::EFFECT_THRESHOLD
        );
    }

    let groups = box_groups(results);
    if groups.values().flatten().any(|g| !g.values.is_empty()) {
        md.push_str("## Angular error per scene and lamp (Fig. 8)\n\n");
    }
    for (scene, boxes) in &groups {
        if boxes.iter().all(|b| b.values.is_empty()) {
            continue;
        }
        let file = format!("boxplot_{}.png", folder_name(scene));
        let path = dir.join(&file);
        plots::boxplot(&path, &format!("{scene}: light direction error"), boxes)?;
        let _ = writeln!(md, "![{scene}]({file})\n");
        written.push(path);
    }

    for seq in &results.sequences {
        let name = folder_name(&seq.name);
        let sub = dir.join(&name);
        mkdir(&sub)?;
        let traj = sub.join("trajectory.txt");
        write(&traj, &format_tum_trajectory(&seq.trajectory()))?;
        written.push(traj);
        let _ = writeln!(md, "## {}\n\nSource: `{}`\n", seq.name, seq.path);
        if seq.not_processed.count() > 0 {
            let _ = writeln!(md, "Not processed: {}.\n", seq.not_processed.describe());
        }
        if seq.frames.iter().any(|f| f.angle_error_deg.is_some()) {
            let p = sub.join("error.png");
            plots::error_over_time(&p, seq)?;
            let _ = writeln!(md, "![error over time]({name}/error.png)\n");
            written.push(p);
        }
        if let Some((last, estimate)) = seq
            .frames
            .iter()
            .rev()
            .find_map(|f| Some((f, f.estimate.as_ref()?)))
        {
            let p = sub.join("environment.png");
            let title = format!("frame {}", last.index);
            plots::environment(&p, &title, estimate, last.true_light.as_ref())?;
            let _ = writeln!(
                md,
                "![environment light, last frame with an estimate]({name}/environment.png)\n"
            );
            written.push(p);
        }
        let p = sub.join("trajectory.png");
        plots::trajectory_top_view(&p, seq)?;
        let _ = writeln!(md, "![trajectory]({name}/trajectory.png)\n");
        written.push(p);
        md.push_str(
            "| frame | stamp | tracking | angle (°) | intensity | confidence | ATE (mm) | Gr err (mm) | Dc err (mm) |\n\
             |---|---|---|---|---|---|---|---|---|\n",
        );
        for f in &seq.frames {
            let mm = |v: Option<f64>| fmt(v.map(|x| x * 1000.0), 1);
            let _ = writeln!(
                md,
                "| {} | {:.6} | {} | {} | {} | {} | {} | {} | {} |",
                f.index,
                f.stamp,
                f.tracking,
                fmt(f.angle_error_deg, 1),
                fmt(f.estimate.as_ref().map(|e| e.intensity as f64), 3),
                fmt(f.estimate.as_ref().map(|e| e.confidence as f64), 2),
                mm(f.position_error_m),
                mm(f.depth.and_then(|d| d.gr_mean_abs_m)),
                mm(f.depth.and_then(|d| d.dc_mean_abs_m)),
            );
        }
        md.push('\n');
    }
    let report = dir.join("report.md");
    write(&report, &md)?;
    written.push(report);
    Ok(written)
}
