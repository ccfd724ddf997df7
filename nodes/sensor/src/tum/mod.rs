//! The `tum` source: a folder in the TUM RGB-D benchmark layout (Sturm et al., IROS 2012) —
//! `rgb.txt`, `depth.txt`, `rgb/*.png`, `depth/*.png`, optionally `associations.txt`,
//! `groundtruth.txt`, and our additions `calibration.yaml` and `lights.json` (the Mitsuba
//! reference sequences and our synthetic renderer write both).
//!
//! Frames are read on demand (two PNG decodes in parallel), so a long sequence costs no memory
//! and a bad file costs one frame, not the run.
pub mod calibration;
pub mod decode;
pub mod lists;
pub mod trajectory;

use crate::error::{InvalidOption, SourceError};
use crate::frame::{FrameSource, GroundTruth, RgbdFrame};
use arlight_core::ground_truth::LightsFile;
use arlight_core::{Image, Intrinsics, LightEstimate};
use calibration::{resolve_camera, Camera, IntrinsicsPreset, TUM_DEPTH_SCALE};
use lists::{associate, Association, FramePair, ListFile};
use std::path::{Path, PathBuf};
use trajectory::Trajectory;

/// How to read a TUM folder where the folder itself does not say.
#[derive(Debug, Clone, PartialEq)]
pub struct TumOptions {
    /// Used when there is neither a `calibration.yaml` nor explicit intrinsics.
    pub preset: IntrinsicsPreset,
    /// Explicit intrinsics; a `calibration.yaml` in the folder still wins.
    pub intrinsics: Option<Intrinsics>,
    /// Depth PNG units per metre (5000 for TUM) unless `calibration.yaml` sets one.
    pub depth_scale: f32,
    /// Largest color–depth (and color–ground-truth) stamp difference that still pairs, seconds.
    pub association_tolerance_s: f64,
    /// Read images the lists name outside the dataset folder ([`lists::stays_inside`]).
    pub allow_outside_paths: bool,
}

impl Default for TumOptions {
    fn default() -> Self {
        Self {
            preset: IntrinsicsPreset::Auto,
            intrinsics: None,
            depth_scale: TUM_DEPTH_SCALE,
            association_tolerance_s: 0.02,
            allow_outside_paths: false,
        }
    }
}

/// A TUM RGB-D folder played as a [`FrameSource`].
#[derive(Debug, Clone)]
pub struct TumSource {
    folder: PathBuf,
    camera: Camera,
    pairs: Vec<FramePair>,
    trajectory: Option<Trajectory>,
    lights: Option<LightsFile>,
    tolerance: f64,
    cursor: usize,
}

/// What `association_tolerance_s` must be.
pub(crate) const TOLERANCE_RULE: &str = "must be a finite number of seconds ≥ 0";

const LISTS_FIX: &str = "a TUM folder holds rgb.txt and depth.txt (or associations.txt): is `sensor.path` the dataset's top folder?";

fn read_text(path: &Path) -> Result<String, SourceError> {
    std::fs::read_to_string(path).map_err(|source| SourceError::Io {
        path: path.to_owned(),
        source,
        fix: LISTS_FIX,
    })
}

fn list<'a>(path: &'a Path, options: &TumOptions) -> ListFile<'a> {
    ListFile {
        path,
        allow_outside_paths: options.allow_outside_paths,
    }
}

/// The folder's frames: `associations.txt` when present, else rgb.txt ⋈ depth.txt.
fn read_association(folder: &Path, options: &TumOptions) -> Result<Association, SourceError> {
    let assoc = folder.join("associations.txt");
    if assoc.is_file() {
        return list(&assoc, options).parse_associations(&read_text(&assoc)?);
    }
    let (rgb_path, depth_path) = (folder.join("rgb.txt"), folder.join("depth.txt"));
    let rgb = list(&rgb_path, options).parse_list(&read_text(&rgb_path)?)?;
    let depth = list(&depth_path, options).parse_list(&read_text(&depth_path)?)?;
    if rgb.is_empty() || depth.is_empty() {
        let empty = if rgb.is_empty() { rgb_path } else { depth_path };
        return Err(SourceError::NoFrames {
            path: empty,
            reason: "the list names no images".into(),
        });
    }
    let tolerance = options.association_tolerance_s;
    let a = associate(&rgb, &depth, tolerance);
    if a.pairs.is_empty() {
        return Err(SourceError::NoFrames {
            path: folder.to_owned(),
            reason: format!(
                "no color image of rgb.txt has a depth image of depth.txt within {tolerance} s: raise `sensor.association_tolerance_s` or provide associations.txt"
            ),
        });
    }
    if let Some(first) = a.unmatched.first() {
        tracing::warn!(
            "{} of {} color images of {} have no depth image of {} within {tolerance} s and are left out, the first {} at {}: raise `sensor.association_tolerance_s` if the clocks drift apart",
            a.unmatched.len(),
            rgb.len(),
            rgb_path.display(),
            depth_path.display(),
            first.file.display(),
            first.stamp
        );
    }
    Ok(a)
}

impl TumSource {
    /// Opens a TUM folder: reads the lists, the calibration and any ground truth, but no image.
    pub fn open(folder: &Path, options: &TumOptions) -> Result<Self, SourceError> {
        let tolerance = options.association_tolerance_s;
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(InvalidOption {
                key: "association_tolerance_s",
                value: tolerance.to_string(),
                reason: TOLERANCE_RULE.into(),
            }
            .into());
        }
        if !folder.is_dir() {
            return Err(SourceError::FolderMissing {
                path: folder.to_owned(),
            });
        }
        let camera = resolve_camera(
            folder,
            options.intrinsics,
            options.preset,
            options.depth_scale,
        )?;
        let association = read_association(folder, options)?;
        let gt_path = folder.join("groundtruth.txt");
        let trajectory = gt_path
            .is_file()
            .then(|| arlight_core::pose::read_tum_trajectory(&gt_path).map(Trajectory::new))
            .transpose()?;
        let lights_path = folder.join("lights.json");
        let lights = lights_path
            .is_file()
            .then(|| LightsFile::load(&lights_path))
            .transpose()?;
        if lights.is_some() && trajectory.is_none() {
            tracing::warn!(folder = %folder.display(), "lights.json without groundtruth.txt: light ground truth is attached only to frames with a pose");
        }
        tracing::info!(
            folder = %folder.display(),
            frames = association.pairs.len(),
            camera = %camera.origin,
            ground_truth = trajectory.is_some(),
            lights = lights.is_some(),
            "opened TUM folder"
        );
        Ok(Self {
            folder: folder.to_owned(),
            camera,
            pairs: association.pairs,
            trajectory,
            lights,
            tolerance,
            cursor: 0,
        })
    }

    pub fn folder(&self) -> &Path {
        &self.folder
    }

    /// The camera the frames are read with, and where its calibration came from.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The associated color/depth files, in playback order.
    pub fn pairs(&self) -> &[FramePair] {
        &self.pairs
    }

    fn check_size<T>(&self, img: &Image<T>, path: &Path) -> Result<(), SourceError> {
        let k = &self.camera.intrinsics;
        if (img.width(), img.height()) == (k.width, k.height) {
            return Ok(());
        }
        Err(SourceError::Size {
            path: path.to_owned(),
            width: img.width(),
            height: img.height(),
            expected_width: k.width,
            expected_height: k.height,
            origin: self.camera.origin.clone(),
        })
    }

    /// Frame `index` of the playback order, `None` past the end; does not move the cursor.
    pub fn read_frame(&self, index: usize) -> Result<Option<RgbdFrame>, SourceError> {
        let Some(pair) = self.pairs.get(index) else {
            return Ok(None);
        };
        let _span = tracing::debug_span!("tum_read_frame", index).entered();
        let color_path = self.folder.join(&pair.rgb.file);
        let depth_path = self.folder.join(&pair.depth.file);
        let (color, depth) = rayon::join(
            || decode::read_color(&color_path),
            || decode::read_depth(&depth_path, self.camera.depth_scale),
        );
        let (color, depth) = (color?, depth?);
        self.check_size(&color, &color_path)?;
        self.check_size(&depth, &depth_path)?;
        let stamp = pair.rgb.stamp;
        let ground_truth = self
            .trajectory
            .as_ref()
            .and_then(|t| t.pose_at(stamp, self.tolerance))
            .map(|t_world_camera| GroundTruth {
                t_world_camera,
                light: self
                    .lights
                    .as_ref()
                    .and_then(|l| l.frame_at(stamp).and_then(|f| l.true_light(f)))
                    // The lights file's seconds name the frame; the frame's stamp is exact.
                    .map(|light| LightEstimate { stamp, ..light }),
            });
        Ok(Some(RgbdFrame {
            stamp,
            color,
            depth,
            ground_truth,
        }))
    }
}

impl FrameSource for TumSource {
    fn intrinsics(&self) -> Intrinsics {
        self.camera.intrinsics
    }

    fn distortion(&self) -> [f64; 5] {
        self.camera.distortion
    }

    fn next_frame(&mut self) -> Result<Option<RgbdFrame>, SourceError> {
        let index = self.cursor;
        self.cursor = (self.cursor + 1).min(self.pairs.len());
        self.read_frame(index)
    }

    fn len_hint(&self) -> Option<usize> {
        Some(self.pairs.len())
    }

    fn rewind(&mut self) -> Result<(), SourceError> {
        self.cursor = 0;
        Ok(())
    }
}
