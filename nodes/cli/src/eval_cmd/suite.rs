//! The evaluation suite: datasets rendered with arlight-synth, reproducible from
//! `arlight eval --suite default` and never committed. Each render is cached in
//! `target/eval-cache/<scene>_<lamp>_<frames>f_kinect_<spp>spp/` (a `complete` file marks a
//! finished one), so a second run only evaluates.
//!
//! Each scene/lamp pair is rendered once, with Kinect-like depth noise; the synthetic renderer
//! keeps the exact depth of the same frames in `depth_gt/`, so the noiseless variant is the same
//! images with `depth/` pointing at `depth_gt/` (a sibling folder of links, `…_noiseless`) —
//! half the render time, and the two variants differ in depth noise only.
use super::run::Sequence;
use super::Mode;
use crate::synth_cmd::render_with_progress;
use anyhow::{Context, Result};
use arlight_compositor::CompositorConfig;
use arlight_synth::dataset::{AR_OBJECTS_FILE, AR_RGB_DIR};
use arlight_synth::scene::Object;
use arlight_synth::{DatasetOptions, DepthNoise, RenderSettings};
use std::path::{Path, PathBuf};

/// The four static scenes × Fig. 8's four lamp placements on the camera's side, and one behind
/// the scene facing the camera (`back`: the camera sees the shadows and few of the lit faces).
pub const SCENES: [&str; 4] = ["desk", "sphere", "clutter", "plant_leaves_view"];
pub const LAMPS: [&str; 5] = ["left", "front_left", "front_right", "right", "back"];

/// Frames and samples per pixel of each kind of sequence in a mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizes {
    /// Each static scene × lamp sequence.
    pub frames: usize,
    /// The lamp-switch sequence (the switch is halfway; the second half measures re-convergence).
    pub switch_frames: usize,
    /// The dynamic paddle sequence (desk_dynamic).
    pub dynamic_frames: usize,
    pub spp: u32,
}

/// fast: 24 frames per static sequence at 4 spp (the light fit averages thousands of pixels, so
/// 4 spp colour noise costs little), 48 frames for the switch, 24 for the paddle: the whole suite
/// in about a quarter of an hour on 2 cores.
/// full: 60 / 90 / 60 frames at 16 spp (the demo's quality).
pub fn sizes(mode: Mode) -> Sizes {
    match mode {
        Mode::Fast => Sizes {
            frames: 24,
            switch_frames: 48,
            dynamic_frames: 24,
            spp: 4,
        },
        Mode::Full => Sizes {
            frames: 60,
            switch_frames: 90,
            dynamic_frames: 60,
            spp: 16,
        },
    }
}

/// The cache folder of the workspace (beside the build outputs, ignored by git), as an absolute
/// path without `..` so results.json and the logs name the folders plainly.
fn cache_root() -> Result<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/eval-cache");
    std::fs::create_dir_all(&root).with_context(|| format!("creating {}", root.display()))?;
    Ok(root.canonicalize().unwrap_or(root))
}

/// Renders `scene`/`lamp` with Kinect noise unless the cache has it, and with `ar_objects` the
/// truth of inserting them ([`DatasetOptions::ar_objects`]); returns its folder.
fn render(
    scene: &str,
    lamp: &str,
    frames: usize,
    spp: u32,
    ar_objects: Vec<Object>,
) -> Result<PathBuf> {
    let ar = if ar_objects.is_empty() { "" } else { "_ar" };
    let dir = cache_root()?.join(format!("{scene}_{lamp}_{frames}f_kinect_{spp}spp{ar}"));
    if dir.join("complete").is_file() {
        return Ok(dir);
    }
    let opts = DatasetOptions {
        scene: scene.into(),
        light: lamp.into(),
        frames,
        settings: RenderSettings {
            spp,
            noise: DepthNoise::Kinect,
            ..RenderSettings::default()
        },
        out: dir.clone(),
        force: true,
        ar_objects,
    };
    render_with_progress(&opts)?;
    std::fs::write(dir.join("complete"), "")
        .with_context(|| format!("marking {} complete", dir.display()))?;
    Ok(dir)
}

/// The noiseless twin of a Kinect-noise render: the same lists and truths, `rgb/` linked,
/// `depth/` linked to the render's `depth_gt/`, calibration.yaml saying `depth_noise: none`.
fn noiseless_twin(noisy: &Path) -> Result<PathBuf> {
    let name = noisy
        .file_name()
        .context("render folder has a name")?
        .to_string_lossy()
        .replace("_kinect_", "_noiseless_");
    let dir = noisy.with_file_name(name);
    if dir.join("complete").is_file() {
        return Ok(dir);
    }
    let io = |what: &str, p: &Path| format!("{what} {}", p.display());
    std::fs::create_dir_all(&dir).with_context(|| io("creating", &dir))?;
    for (link, target) in [
        ("rgb", "rgb"),
        ("depth", "depth_gt"),
        (AR_RGB_DIR, AR_RGB_DIR),
    ] {
        if !noisy.join(target).is_dir() {
            continue;
        }
        let l = dir.join(link);
        let _ = std::fs::remove_file(&l);
        std::os::unix::fs::symlink(noisy.join(target), &l).with_context(|| io("linking", &l))?;
    }
    for file in [
        "rgb.txt",
        "depth.txt",
        "associations.txt",
        "groundtruth.txt",
        "lights.json",
        AR_OBJECTS_FILE,
    ] {
        let from = noisy.join(file);
        if from.is_file() {
            std::fs::copy(&from, dir.join(file)).with_context(|| io("copying", &from))?;
        }
    }
    let calib = noisy.join("calibration.yaml");
    let text = std::fs::read_to_string(&calib).with_context(|| io("reading", &calib))?;
    let text: String = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("depth_noise:") {
                "depth_noise: none".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("calibration.yaml"), text + "\n")
        .with_context(|| io("writing", &dir))?;
    std::fs::write(dir.join("complete"), "").with_context(|| io("marking", &dir))?;
    Ok(dir)
}

fn sequence(name: String, path: PathBuf, scene: &str, lamp: &str) -> Sequence {
    Sequence {
        name,
        path,
        scene: Some(scene.into()),
        lamp: Some(lamp.into()),
    }
}

/// Renders (or finds in the cache) every dataset of the default suite and lists its sequences:
/// 4 scenes × 5 lamps, each noiseless and with Kinect noise; the paddle sequence (desk_dynamic,
/// front_left, Kinect noise); the lamp switch on the desk (Kinect noise).
pub fn prepare(mode: Mode) -> Result<Vec<Sequence>> {
    let s = sizes(mode);
    let mut out = Vec::new();
    for scene in SCENES {
        for lamp in LAMPS {
            let noisy = render(scene, lamp, s.frames, s.spp, Vec::new())?;
            let clean = noiseless_twin(&noisy)?;
            out.push(sequence(format!("{scene}_{lamp}"), clean, scene, lamp));
            out.push(sequence(
                format!("{scene}_{lamp}_kinect"),
                noisy,
                scene,
                lamp,
            ));
        }
    }
    let paddle = render(
        "desk_dynamic",
        "front_left",
        s.dynamic_frames,
        s.spp,
        Vec::new(),
    )?;
    out.push(sequence(
        "desk_dynamic_front_left_kinect".into(),
        paddle,
        "desk_dynamic",
        "front_left",
    ));
    let switch = render("desk", "switch", s.switch_frames, s.spp, Vec::new())?;
    out.push(sequence(
        "desk_switch_kinect".into(),
        switch,
        "desk",
        "switch",
    ));
    Ok(out)
}

/// The AR suite's lamps: beside the scene, in front of it (behind the camera) and behind it.
pub const AR_LAMPS: [&str; 4] = ["right", "left", "front", "back"];

/// Frames and samples per pixel of the AR suite: the truth's path-tracing noise must stay below
/// the effect region's 3-level threshold, so 32 spp at the least.
fn ar_sizes(mode: Mode) -> (usize, u32) {
    match mode {
        Mode::Fast => (6, 32),
        Mode::Full => (30, 64),
    }
}

/// The AR suite (`arlight eval --suite ar`): the desk under each of [`AR_LAMPS`], rendered with
/// `compositor`'s virtual objects made real beside the camera frames, noiseless and with Kinect
/// noise.
pub fn prepare_ar(mode: Mode, compositor: &CompositorConfig) -> Result<Vec<Sequence>> {
    let (frames, spp) = ar_sizes(mode);
    let objects = crate::ar_objects::real_objects(compositor)?;
    let mut out = Vec::new();
    for lamp in AR_LAMPS {
        let noisy = render("desk", lamp, frames, spp, objects.clone())?;
        let clean = noiseless_twin(&noisy)?;
        out.push(sequence(format!("ar_desk_{lamp}"), clean, "desk", lamp));
        out.push(sequence(
            format!("ar_desk_{lamp}_kinect"),
            noisy,
            "desk",
            lamp,
        ));
    }
    Ok(out)
}
