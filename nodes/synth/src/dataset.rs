//! Writes a rendered sequence in the TUM RGB-D layout of the Mitsuba reference folder:
//! `rgb/<t>.png`, `depth/<t>.png` (16-bit, 5000 per metre, 0 = missing), `rgb.txt`, `depth.txt`,
//! `associations.txt`, `groundtruth.txt` (T_world_camera), `calibration.yaml`, `lights.json`,
//! `objects.json`; with depth noise also `depth_gt/<t>.png`, the exact depth; with AR objects
//! also `rgb_ar/<t>.png` and `ar_objects.json` ([`DatasetOptions::ar_objects`]).
use crate::error::SynthError;
use crate::noise::DepthNoise;
use crate::render::{RenderSettings, RenderedFrame, Renderer};
use crate::scene::{Object, Scene};
use crate::truth;
use arlight_core::pose::{format_tum_trajectory, StampedPose};
use arlight_core::{ColorImage, DepthImage, Stamp};
use std::path::{Path, PathBuf};

/// The folder of the renderings with the AR objects made real.
pub const AR_RGB_DIR: &str = "rgb_ar";
/// The AR objects of those renderings (JSON list of [`Object`]).
pub const AR_OBJECTS_FILE: &str = "ar_objects.json";

/// TUM RGB-D depth PNG scale: units per metre.
pub const DEPTH_SCALE: f32 = 5000.0;

/// What to render and where.
#[derive(Debug, Clone)]
pub struct DatasetOptions {
    /// A built-in scene name or a scene .yaml path.
    pub scene: String,
    /// A lamp placement of the scene, or `switch`.
    pub light: String,
    pub frames: usize,
    pub settings: RenderSettings,
    pub out: PathBuf,
    /// Write into a non-empty `out` (files of the same name are overwritten).
    pub force: bool,
    /// Objects to make real in a second rendering of every frame, written to `rgb_ar/` (same file
    /// names as `rgb/`) with the objects in `ar_objects.json`: the ground truth of inserting them
    /// as virtual objects into the AR frame. Same seed, so the two renderings differ by the
    /// objects' light transport, not by sampling noise. Empty: no second rendering.
    pub ar_objects: Vec<Object>,
}

/// What was written.
#[derive(Debug, Clone)]
pub struct DatasetSummary {
    pub out: PathBuf,
    pub frames: usize,
    /// Mean wall time per frame (render + write), seconds.
    pub seconds_per_frame: f64,
}

/// Renders and writes the dataset; `progress(done, total)` is called after every frame.
pub fn write_dataset(
    opts: &DatasetOptions,
    mut progress: impl FnMut(usize, usize),
) -> Result<DatasetSummary, SynthError> {
    let scene = Scene::load(&opts.scene)?;
    let renderer = Renderer::new(scene, &opts.light, opts.frames, opts.settings.clone())?;
    prepare_out_dir(&opts.out, opts.force)?;
    let noisy = opts.settings.noise != DepthNoise::None;
    let mut dirs = vec!["rgb", "depth"];
    if noisy {
        dirs.push("depth_gt");
    }
    let with_objects = if opts.ar_objects.is_empty() {
        None
    } else {
        dirs.push(AR_RGB_DIR);
        let mut scene = renderer.scene().clone();
        scene.objects.extend(opts.ar_objects.iter().cloned());
        Some(Renderer::new(
            scene,
            &opts.light,
            opts.frames,
            opts.settings.clone(),
        )?)
    };
    for d in &dirs {
        let p = opts.out.join(d);
        std::fs::create_dir_all(&p).map_err(|source| SynthError::WriteIo { path: p, source })?;
    }
    let start = std::time::Instant::now();
    let mut poses = Vec::with_capacity(opts.frames);
    let mut lights = Vec::with_capacity(opts.frames);
    for i in 0..opts.frames {
        let frame = renderer.render_frame(i);
        write_frame(&opts.out, &frame, noisy)?;
        if let Some(r) = &with_objects {
            let truth = r.render_frame(i);
            write_color(
                &opts.out.join(AR_RGB_DIR).join(frame_file(frame.stamp)),
                &truth.color,
            )?;
        }
        poses.push(StampedPose {
            stamp: frame.stamp,
            t_world_camera: frame.t_world_camera,
        });
        lights.push(frame.light);
        progress(i + 1, opts.frames);
    }
    write_lists(&opts.out, &renderer, &poses)?;
    let s = renderer.settings();
    let file = truth::lights_file(
        renderer.scene(),
        renderer.schedule(),
        s.exposure as f64,
        lights,
    );
    let json = serde_json::to_string_pretty(&file).unwrap_or_default();
    write_text(&opts.out.join("lights.json"), &json)?;
    let objects = truth::objects_json(renderer.scene(), opts.frames);
    write_text(
        &opts.out.join("objects.json"),
        &serde_json::to_string_pretty(&objects).unwrap_or_default(),
    )?;
    if with_objects.is_some() {
        write_text(
            &opts.out.join(AR_OBJECTS_FILE),
            &serde_json::to_string_pretty(&opts.ar_objects).unwrap_or_default(),
        )?;
    }
    Ok(DatasetSummary {
        out: opts.out.clone(),
        frames: opts.frames,
        seconds_per_frame: start.elapsed().as_secs_f64() / opts.frames.max(1) as f64,
    })
}

/// Creates `out`, refusing one that holds files unless `force`.
fn prepare_out_dir(out: &Path, force: bool) -> Result<(), SynthError> {
    let io = |source| SynthError::WriteIo {
        path: out.to_owned(),
        source,
    };
    if out.exists() {
        let mut entries = std::fs::read_dir(out).map_err(io)?;
        if entries.next().is_some() && !force {
            return Err(SynthError::OutputNotEmpty {
                path: out.to_owned(),
            });
        }
    }
    std::fs::create_dir_all(out).map_err(io)
}

/// The file name of a frame: its stamp with microseconds, as TUM names them.
pub fn frame_file(stamp: Stamp) -> String {
    format!("{stamp:.6}.png")
}

fn write_frame(out: &Path, f: &RenderedFrame, noisy: bool) -> Result<(), SynthError> {
    let name = frame_file(f.stamp);
    write_color(&out.join("rgb").join(&name), &f.color)?;
    write_depth(&out.join("depth").join(&name), &f.depth)?;
    if noisy {
        write_depth(&out.join("depth_gt").join(&name), &f.depth_noiseless)?;
    }
    Ok(())
}

/// 8-bit sRGB PNG of a colour frame.
fn write_color(path: &Path, color: &ColorImage) -> Result<(), SynthError> {
    let rgb: Vec<u8> = color.as_slice().iter().flatten().copied().collect();
    image::RgbImage::from_raw(color.width(), color.height(), rgb)
        .map(|img| img.save(path))
        .unwrap_or(Ok(()))
        .map_err(|source| SynthError::Encode {
            path: path.to_owned(),
            source,
        })
}

/// 16-bit grey PNG of depth × [`DEPTH_SCALE`], 0 where no measurement.
pub fn write_depth(path: &Path, depth: &DepthImage) -> Result<(), SynthError> {
    let raw = depth.to_u16(DEPTH_SCALE);
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(depth.width(), depth.height(), raw)
        .map(|img| img.save(path))
        .unwrap_or(Ok(()))
        .map_err(|source| SynthError::Encode {
            path: path.to_owned(),
            source,
        })
}

fn write_text(path: &Path, text: &str) -> Result<(), SynthError> {
    std::fs::write(path, text).map_err(|source| SynthError::WriteIo {
        path: path.to_owned(),
        source,
    })
}

fn write_lists(out: &Path, r: &Renderer, poses: &[StampedPose]) -> Result<(), SynthError> {
    let s = r.settings();
    let origin = format!(
        "# file: 'arlight synth --scene {} --light {}' ({} spp, max depth {}, seed {})\n",
        r.scene().name,
        r.schedule()
            .lamps
            .iter()
            .map(|l| l.0.as_str())
            .collect::<Vec<_>>()
            .join("->"),
        s.spp,
        s.max_depth,
        s.seed
    );
    let list = |title: &str, dir: &str| {
        let mut t = format!("# {title}\n{origin}# timestamp filename\n");
        for p in poses {
            t.push_str(&format!("{:.6} {dir}/{}\n", p.stamp, frame_file(p.stamp)));
        }
        t
    };
    write_text(&out.join("rgb.txt"), &list("color images", "rgb"))?;
    write_text(&out.join("depth.txt"), &list("depth maps", "depth"))?;
    let mut assoc = String::new();
    for p in poses {
        let f = frame_file(p.stamp);
        assoc.push_str(&format!("{0:.6} rgb/{1} {0:.6} depth/{1}\n", p.stamp, f));
    }
    write_text(&out.join("associations.txt"), &assoc)?;
    let gt = format!(
        "# ground truth trajectory (T_world_camera, OpenCV camera frame x right y down z forward; world z up, metres)\n{origin}{}",
        format_tum_trajectory(poses)
    );
    write_text(&out.join("groundtruth.txt"), &gt)?;
    let k = s.intrinsics;
    let calib = format!(
        "# pinhole, no distortion; depth is registered to color (same camera); depth png value / depth_scale = z-depth in metres\n\
         camera_model: pinhole\nwidth: {}\nheight: {}\nfx: {:.6}\nfy: {:.6}\ncx: {:.6}\ncy: {:.6}\n\
         depth_scale: {:.1}\ndistortion: [0.0, 0.0, 0.0, 0.0, 0.0]\nfps: {:.1}\n\
         depth_type: z_along_optical_axis\ncolor_encoding: srgb_8bit (linear radiance * exposure, clipped)\n\
         exposure: {:.6}\ndepth_noise: {}\n",
        k.width,
        k.height,
        k.fx,
        k.fy,
        k.cx,
        k.cy,
        DEPTH_SCALE,
        crate::trajectory::FPS,
        s.exposure,
        match s.noise {
            DepthNoise::None => "none",
            DepthNoise::Kinect => "kinect",
        }
    );
    write_text(&out.join("calibration.yaml"), &calib)
}
