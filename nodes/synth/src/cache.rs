//! The renderings `arlight demo` and `arlight bench` play, kept in `<root>/target/demo-cache/`
//! under a name made of their options, so a second run (or a test that checks the demo's
//! sequence) starts at once. Tests render a missing one here too, so they run on a fresh
//! checkout instead of skipping.
//!
//! A sequence is rendered into a folder of its own and renamed into place once complete: a run
//! that stops halfway leaves no folder that looks cached, and two processes rendering the same
//! sequence at once (test binaries, a demo beside them) each find a whole one.
use crate::dataset::{write_dataset, DatasetOptions, DatasetSummary};
use crate::error::SynthError;
use crate::noise::DepthNoise;
use crate::render::RenderSettings;
use std::path::{Path, PathBuf};

/// Written last into a cached sequence: its presence means every frame is there.
const COMPLETE: &str = "complete";

/// A rendering of the built-in renderer with Kinect depth noise: what names its cache folder.
#[derive(Debug, Clone, Copy)]
pub struct Sequence<'a> {
    pub scene: &'a str,
    pub light: &'a str,
    pub frames: usize,
    pub spp: u32,
}

impl Sequence<'static> {
    /// What `arlight demo` plays by default: the desk lit from the front left, 30 frames at
    /// the renderer's default 16 samples per pixel.
    pub const DEMO: Self = Self {
        scene: "desk",
        light: "front_left",
        frames: 30,
        spp: 16,
    };
}

impl Sequence<'_> {
    /// `<root>/target/demo-cache/<scene>_<light>_<frames>f_kinect_<spp>spp`.
    pub fn dir(&self, root: &Path) -> PathBuf {
        root.join("target/demo-cache").join(format!(
            "{}_{}_{}f_kinect_{}spp",
            self.scene, self.light, self.frames, self.spp
        ))
    }
}

/// A cached sequence's folder, and what rendering it took (`None` when it was cached).
#[derive(Debug, Clone)]
pub struct Cached {
    pub dir: PathBuf,
    pub rendered: Option<DatasetSummary>,
}

/// The folder of `seq` under `root`, rendered first (`progress(done, total)` after each frame)
/// unless a complete one is there.
pub fn cached_sequence(
    seq: &Sequence,
    root: &Path,
    progress: impl FnMut(usize, usize),
) -> Result<Cached, SynthError> {
    let dir = seq.dir(root);
    if dir.join(COMPLETE).is_file() {
        return Ok(Cached {
            dir,
            rendered: None,
        });
    }
    let name = dir.file_name().unwrap_or_default().to_string_lossy();
    let partial = dir.with_file_name(format!("{name}.partial-{}", std::process::id()));
    let opts = DatasetOptions {
        scene: seq.scene.into(),
        light: seq.light.into(),
        frames: seq.frames,
        settings: RenderSettings {
            spp: seq.spp,
            noise: DepthNoise::Kinect,
            ..RenderSettings::default()
        },
        out: partial.clone(),
        force: true,
        ar_objects: Vec::new(),
    };
    let summary = write_dataset(&opts, progress)?;
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| SynthError::WriteIo { path, source }
    };
    std::fs::write(
        partial.join(COMPLETE),
        format!("{:.3} s per frame\n", summary.seconds_per_frame),
    )
    .map_err(io(&partial.join(COMPLETE)))?;
    // An incomplete folder of an older run that stopped halfway is replaced.
    if dir.exists() && !dir.join(COMPLETE).is_file() {
        std::fs::remove_dir_all(&dir).map_err(io(&dir))?;
    }
    if let Err(e) = std::fs::rename(&partial, &dir) {
        // Another process put a complete one there first: use it.
        if !dir.join(COMPLETE).is_file() {
            return Err(io(&dir)(e));
        }
        std::fs::remove_dir_all(&partial).map_err(io(&partial))?;
    }
    let rendered = Some(DatasetSummary {
        out: dir.clone(),
        ..summary
    });
    Ok(Cached { dir, rendered })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tiny frames: rendered once into the named folder, complete, then found cached.
    #[test]
    fn renders_once_then_finds_the_complete_folder() {
        let root = tempfile::tempdir().unwrap();
        let seq = Sequence {
            scene: "desk",
            light: "front_left",
            frames: 2,
            spp: 1,
        };
        let first = cached_sequence(&seq, root.path(), |_, _| {}).unwrap();
        let dir = root
            .path()
            .join("target/demo-cache/desk_front_left_2f_kinect_1spp");
        assert_eq!(first.dir, dir);
        let rendered = first.rendered.expect("nothing was cached");
        assert_eq!((rendered.out, rendered.frames), (dir.clone(), 2));
        for f in [COMPLETE, "depth.txt", "groundtruth.txt", "lights.json"] {
            assert!(dir.join(f).is_file(), "{f}");
        }
        let depth_gt = std::fs::read_dir(dir.join("depth_gt")).unwrap().count();
        assert_eq!(depth_gt, 2, "the exact depth of both frames");
        let siblings = std::fs::read_dir(dir.parent().unwrap()).unwrap().count();
        assert_eq!(siblings, 1, "no partial folder is left");
        let again = cached_sequence(&seq, root.path(), |_, _| panic!("rendered again")).unwrap();
        assert!(again.rendered.is_none());
        assert_eq!(again.dir, dir);
    }

    #[test]
    fn the_demo_renders_at_the_default_samples_per_pixel() {
        assert_eq!(Sequence::DEMO.spp, RenderSettings::default().spp);
    }

    /// A folder without `complete` (a run stopped halfway) is rendered again, not trusted.
    #[test]
    fn an_incomplete_folder_is_rendered_again() {
        let root = tempfile::tempdir().unwrap();
        let seq = Sequence {
            scene: "desk",
            light: "front_left",
            frames: 1,
            spp: 1,
        };
        let dir = seq.dir(root.path());
        std::fs::create_dir_all(dir.join("rgb")).unwrap();
        std::fs::write(dir.join("stale.txt"), "from a run that stopped").unwrap();
        let got = cached_sequence(&seq, root.path(), |_, _| {}).unwrap();
        assert!(got.rendered.is_some());
        assert!(dir.join(COMPLETE).is_file());
        assert!(
            !dir.join("stale.txt").exists(),
            "the old folder was replaced"
        );
    }
}
