//! The AR check of `arlight eval --ar`: each AR frame scored per region against the dataset's
//! `rgb_ar/` (the scene rendered with the virtual objects made real), four composites of the
//! frame's own Gr and auxiliary buffers per frame:
//!
//! - `ar`: the pipeline's, the config's compositor with the estimate;
//! - `ar_true_light`: the same compositor with the dataset's true light ([`TrueLight`]), which
//!   separates what the compositor gets wrong from what the light estimate does;
//! - `ar_paper`: the paper's path exactly (`shadows: sh`, `tone_map: reinhard`, eq 13) with the
//!   estimate, the baseline the config's compositor is compared with ([`paper_path`]);
//! - `ar_pasted`: the objects as an AR app without light estimation draws them ([`pasted`]).
//!
//! Every compositor is built once per sequence; pictures go to `DIR/<sequence>/<record>/`.
use anyhow::{bail, Context, Result};
use arlight_compositor::{
    Composite, Compositor, CompositorConfig, CompositorInput, Shadows, ToneMap,
};
use arlight_core::ground_truth::LightsFile;
use arlight_core::{ColorImage, Image, LightEstimate};
use arlight_eval::ar::{focus, picture, ArScores, Regions};
use arlight_eval::FrameRecord;
use arlight_pipeline::{FrameResult, PipelineConfig};
use arlight_sensor::tum::decode::read_color;
use arlight_synth::dataset::{frame_file, AR_RGB_DIR};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// `config` with the paper's shadows and tone mapping: the SSDO directions alone shadow the
/// virtual objects (Rd = T·l, R′d = T′·l) and Reinhard's operator maps Rd and R′d (eq 13).
/// Everything else — objects, N, sampling, indirect light, mode — stays the config's, so the
/// comparison is of those two choices only.
pub fn paper_path(config: &CompositorConfig) -> CompositorConfig {
    CompositorConfig {
        shadows: Shadows::Sh,
        tone_map: ToneMap::Reinhard,
        ..config.clone()
    }
}

/// The pasted-object baseline of `r`'s frame: the objects of `composite` (the config's
/// compositor under a light estimate of confidence 0, which shades them with a constant light
/// as bright as the camera frame's mean and no indirect light) over the camera frame as it
/// was — no shadow, no bounce, no occlusion of their own on the real surfaces.
fn pasted(camera: &ColorImage, composite: Composite) -> Composite {
    let (w, h) = (camera.width(), camera.height());
    let pixels = camera
        .as_slice()
        .iter()
        .zip(composite.image.as_slice())
        .zip(composite.virtual_mask.as_slice())
        .map(|((c, o), &m)| if m == 1 { *o } else { *c })
        .collect();
    Composite {
        image: ColorImage::from_vec(w, h, pixels).expect("sized from the camera frame"),
        shadow: Image::filled(w, h, 0.0),
        ..composite
    }
}

/// The AR check of one sequence.
pub struct ArFrames {
    /// The dataset folder (its `rgb_ar/` holds the truth).
    folder: PathBuf,
    /// `DIR/<sequence>`.
    pictures: PathBuf,
    true_light: Option<TrueLight>,
    paper: Compositor,
    /// The config's compositor, for the pasted-object baseline.
    config: Compositor,
}

impl ArFrames {
    /// Refuses a dataset whose truth shows other objects than the config's, and builds the
    /// second and third compositors.
    pub fn open(folder: &Path, pictures: PathBuf, config: &PipelineConfig) -> Result<Self> {
        crate::ar_objects::check_dataset(folder, &config.compositor)?;
        let paper = Compositor::new(paper_path(&config.compositor))
            .context("the paper's path (compositor with shadows: sh, tone_map: reinhard)")?;
        Ok(Self {
            folder: folder.to_owned(),
            pictures,
            true_light: TrueLight::open(folder, config)?,
            paper,
            config: Compositor::new(config.compositor.clone())?,
        })
    }

    /// Scores `composite` (the pipeline's AR frame of `r`) and the true light's and the paper's
    /// composites of the same frame into `rec`.
    pub fn score(
        &self,
        rec: &mut FrameRecord,
        r: &FrameResult,
        composite: &Composite,
    ) -> Result<()> {
        let file = self.folder.join(AR_RGB_DIR).join(frame_file(r.frame.stamp));
        let truth = read_color(&file)?;
        let camera = &r.frame.color;
        if truth.width() != camera.width() || truth.height() != camera.height() {
            bail!(
                "{}: {}×{} against the camera's {}×{}: render the truth at the dataset's size",
                file.display(),
                truth.width(),
                truth.height(),
                camera.width(),
                camera.height()
            );
        }
        let check = |c: &Composite, record: &str| {
            ar_check(camera, &truth, c, &self.pictures.join(record), rec.index)
        };
        rec.ar = Some(check(composite, "ar")?);
        if let Some(t) = &self.true_light {
            rec.ar_true_light = t
                .composite(r)?
                .map(|c| check(&c, "ar_true_light"))
                .transpose()?;
        }
        // The pipeline composites only frames with an estimate, so this is every scored frame.
        if let Ok(estimate) = &r.light {
            let paper = self
                .paper
                .composite(&input(r, estimate.clone()))
                .context("the paper's path")?;
            rec.ar_paper = Some(check(&paper, "ar_paper")?);
            let unlit = LightEstimate {
                confidence: 0.0,
                ..estimate.clone()
            };
            let ambient = self
                .config
                .composite(&input(r, unlit))
                .context("the pasted-object baseline")?;
            rec.ar_pasted = Some(check(&pasted(camera, ambient), "ar_pasted")?);
        }
        Ok(())
    }
}

/// The compositor's input for `r`'s own Gr and auxiliary buffers under `light`.
fn input(r: &FrameResult, light: LightEstimate) -> CompositorInput {
    CompositorInput {
        gr: r.gr.clone(),
        aux: std::sync::Arc::clone(&r.aux),
        light,
    }
}

/// One composite scored per region against `truth`, and truth | composite | camera | 4× error
/// written to `pictures/NNNN.png`.
fn ar_check(
    camera: &ColorImage,
    truth: &ColorImage,
    composite: &Composite,
    pictures: &Path,
    index: usize,
) -> Result<ArScores> {
    let regions = Regions::new(camera, truth, &composite.virtual_mask);
    let scores = ArScores::new(camera, truth, &composite.image, &regions);
    std::fs::create_dir_all(pictures)
        .with_context(|| format!("creating {}", pictures.display()))?;
    let path = pictures.join(format!("{index:04}.png"));
    picture(camera, truth, &composite.image, focus(&regions, 8), 2)
        .save(&path)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(scores)
}

/// The AR check's second compositor: the frame's own Gr and auxiliary buffers shaded with the
/// dataset's true light (in image units for the compositor's reference albedo) instead of the
/// estimate, which separates what the compositor gets wrong from what the light estimate does.
/// The lamp is taken as seen from the virtual objects' centre ([`LightsFile::image_light_at`]).
struct TrueLight {
    compositor: Compositor,
    lights: LightsFile,
    /// Mean vertex of the virtual objects (world).
    at: Vec3,
}

impl TrueLight {
    /// `None` when the folder has no lights.json (then only the estimate's frames are scored).
    fn open(folder: &Path, config: &PipelineConfig) -> Result<Option<Self>> {
        let path = folder.join("lights.json");
        if !path.is_file() {
            say_err!(
                "{}: no lights.json, so the AR frames are not also scored under the true light",
                folder.display()
            );
            return Ok(None);
        }
        let compositor = Compositor::new(config.compositor.clone())?;
        let vertices: Vec<Vec3> = compositor
            .objects()
            .iter()
            .flat_map(|o| o.mesh.positions.iter().copied())
            .collect();
        let at = vertices.iter().sum::<Vec3>() / vertices.len().max(1) as f32;
        Ok(Some(Self {
            compositor,
            lights: LightsFile::load(&path)?,
            at,
        }))
    }

    /// The AR frame of `r` under the true light of its stamp.
    fn composite(&self, r: &FrameResult) -> Result<Option<Composite>> {
        let albedo = self.compositor.config().transfer.reference_albedo;
        let Some(light) = self
            .lights
            .frame_at(r.frame.stamp)
            .and_then(|f| self.lights.image_light_at(f, albedo, self.at))
        else {
            return Ok(None);
        };
        Ok(Some(self.compositor.composite(&input(r, light))?))
    }
}
