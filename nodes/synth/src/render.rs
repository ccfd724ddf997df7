//! Rendering one frame: exact z-depth at pixel centres, colour by path tracing (rayon over rows),
//! linear radiance × exposure → sRGB 8-bit clipped (the Mitsuba reference's convention), optional
//! Kinect-like depth noise, and the frame's ground-truth light.
use crate::error::SynthError;
use crate::geometry::Ray;
use crate::lamp::LightSchedule;
use crate::noise::{self, DepthNoise};
use crate::rng::Rng;
use crate::scene::Scene;
use crate::tracer::{FrameGeometry, Surface};
use crate::trajectory;
use crate::truth;
use arlight_core::ground_truth::FrameLight;
use arlight_core::{ColorImage, DepthImage, Image, Intrinsics, Se3, Stamp};
use glam::{Mat3, Vec3};
use rayon::prelude::*;

/// How frames are rendered.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    pub intrinsics: Intrinsics,
    /// Camera samples per pixel; the first-vertex lamp samples are stratified over them.
    pub spp: u32,
    /// Longest path in segments, as Mitsuba counts (2 = direct light, 4 = two diffuse bounces).
    pub max_depth: u32,
    /// Linear radiance × exposure is what sRGB encodes (1.0 in the Mitsuba reference).
    pub exposure: f32,
    pub seed: u64,
    pub noise: DepthNoise,
}

impl Default for RenderSettings {
    /// 16 spp (colour noise ≈ ±1–2 sRGB levels on lit surfaces) and Mitsuba's path length 4.
    fn default() -> Self {
        Self {
            intrinsics: Intrinsics::kinect_vga(),
            spp: 16,
            max_depth: 4,
            exposure: 1.0,
            seed: 0,
            noise: DepthNoise::None,
        }
    }
}

/// One rendered RGB-D frame and its ground truth.
#[derive(Debug, Clone)]
pub struct RenderedFrame {
    pub index: usize,
    pub stamp: Stamp,
    pub color: ColorImage,
    /// The depth a sensor would give: noisy when the settings ask for noise, else exact.
    pub depth: DepthImage,
    /// Exact z-depth along the optical axis; NaN where no surface.
    pub depth_noiseless: DepthImage,
    pub t_world_camera: Se3,
    pub light: FrameLight,
}

/// Renders the frames of one scene under one light choice.
#[derive(Debug, Clone)]
pub struct Renderer {
    scene: Scene,
    schedule: LightSchedule,
    settings: RenderSettings,
    frames: usize,
}

impl Renderer {
    /// `light` is a lamp placement of the scene or `switch`; `frames` fixes when `switch` happens.
    pub fn new(
        scene: Scene,
        light: &str,
        frames: usize,
        settings: RenderSettings,
    ) -> Result<Self, SynthError> {
        let bad = |what, value: String, reason| SynthError::BadSettings {
            what,
            value,
            reason,
        };
        if settings.intrinsics.validate().is_err() {
            return Err(bad(
                "intrinsics",
                format!("{:?}", settings.intrinsics),
                "need a positive size and focal lengths",
            ));
        }
        if settings.spp == 0 {
            return Err(bad("spp", "0".into(), "need at least 1 sample per pixel"));
        }
        if settings.max_depth < 2 {
            return Err(bad(
                "max_depth",
                settings.max_depth.to_string(),
                "need at least 2 (direct light)",
            ));
        }
        if !(settings.exposure.is_finite() && settings.exposure > 0.0) {
            return Err(bad(
                "exposure",
                settings.exposure.to_string(),
                "must be positive",
            ));
        }
        let schedule = LightSchedule::new(&scene, light, frames)?;
        Ok(Self {
            scene,
            schedule,
            settings,
            frames,
        })
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn schedule(&self) -> &LightSchedule {
        &self.schedule
    }
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// T_world_camera of frame `index` on the scene's camera path.
    pub fn pose(&self, index: usize) -> Se3 {
        trajectory::pose(&self.scene, index)
    }

    /// Frame `index` on the scene's camera path.
    pub fn render_frame(&self, index: usize) -> RenderedFrame {
        self.render_at(index, self.pose(index))
    }

    /// Frame `index` (its time, objects and lamp) seen from `t_world_camera`.
    pub fn render_at(&self, index: usize, t_world_camera: Se3) -> RenderedFrame {
        let _span = tracing::info_span!("synth_render", frame = index).entered();
        let stamp = trajectory::stamp(index);
        let (geo, origin, rot) = self.frame_setup(index, &t_world_camera);
        let k = self.settings.intrinsics;
        let (w, h) = (k.width, k.height);
        let mut color = vec![[0u8; 3]; k.pixel_count()];
        let mut depth = vec![f32::NAN; k.pixel_count()];
        let mut cos_view = vec![0f32; k.pixel_count()];
        color
            .par_chunks_mut(w as usize)
            .zip(depth.par_chunks_mut(w as usize))
            .zip(cos_view.par_chunks_mut(w as usize))
            .enumerate()
            .for_each(|(v, ((crow, drow), vrow))| {
                for u in 0..w as usize {
                    let pixel = (v * w as usize + u) as u64;
                    let px = self.shade_pixel(&geo, origin, rot, u as f32, v as f32, pixel, index);
                    crow[u] = px.color;
                    drow[u] = px.depth;
                    vrow[u] = px.cos_view;
                }
            });
        let depth_noiseless = Image::from_vec(w, h, depth).expect("buffer sized from intrinsics");
        let depth = noise::apply(
            self.settings.noise,
            &depth_noiseless,
            &cos_view,
            &k,
            &|p_cam: Vec3| {
                // Kinect projector 7.5 cm to the camera's right: is the point lit by its pattern?
                let projector = origin + rot * Vec3::new(noise::BASELINE_M, 0.0, 0.0);
                let target = origin + rot * p_cam;
                let d = target - projector;
                let len = d.length();
                let ray = Ray {
                    origin: projector,
                    dir: d / len,
                };
                geo.trace(&ray).is_some_and(|s| s.t() < len - 2e-3)
            },
            self.settings.seed ^ (index as u64).wrapping_mul(0x9E37_79B9),
        );
        RenderedFrame {
            index,
            stamp,
            color: Image::from_vec(w, h, color).expect("buffer sized from intrinsics"),
            depth,
            depth_noiseless,
            t_world_camera,
            light: truth::frame_light(&self.scene, &self.schedule, index, stamp, &t_world_camera),
        }
    }

    /// Only the exact z-depth of frame `index` seen from `t_world_camera` (one ray per pixel):
    /// what geometry checks and a depth-only sensor stream need, at a fraction of the cost.
    pub fn depth_at(&self, index: usize, t_world_camera: Se3) -> DepthImage {
        let (geo, origin, rot) = self.frame_setup(index, &t_world_camera);
        let k = self.settings.intrinsics;
        let mut depth = vec![f32::NAN; k.pixel_count()];
        depth
            .par_chunks_mut(k.width as usize)
            .enumerate()
            .for_each(|(v, row)| {
                for (u, d) in row.iter_mut().enumerate() {
                    let (d_cam, ray) = camera_ray(&k, origin, rot, u as f32, v as f32);
                    *d = geo.trace(&ray).map_or(f32::NAN, |s| s.t() / d_cam.length());
                }
            });
        Image::from_vec(k.width, k.height, depth).expect("buffer sized from intrinsics")
    }

    /// The frame's geometry (objects at the frame's time, its lamp) and the camera centre and
    /// rotation in f32.
    pub(crate) fn frame_setup(
        &self,
        index: usize,
        t_world_camera: &Se3,
    ) -> (FrameGeometry, Vec3, Mat3) {
        let lamp = self.schedule.active(index).1;
        let time = trajectory::seconds(index);
        let cam = t_world_camera.to_affine();
        (
            FrameGeometry::new(&self.scene, lamp, time),
            Vec3::from(cam.translation),
            Mat3::from(cam.matrix3),
        )
    }

    /// Depth, view cosine and colour of one pixel.
    #[allow(clippy::too_many_arguments)]
    fn shade_pixel(
        &self,
        geo: &FrameGeometry,
        origin: Vec3,
        rot: Mat3,
        u: f32,
        v: f32,
        pixel: u64,
        frame: usize,
    ) -> Pixel {
        let k = &self.settings.intrinsics;
        let ray_at = |du: f32, dv: f32| camera_ray(k, origin, rot, u + du, v + dv);
        // Depth: the ray through the pixel centre (README: integer (u, v) is a pixel centre).
        let (d_cam, centre) = ray_at(0.0, 0.0);
        let first = geo.trace(&centre);
        let (depth, cos_view) = match first {
            Some(s) => {
                let z = s.t() / d_cam.length();
                let cos = match s {
                    Surface::Object { normal, .. } => normal.dot(centre.dir).abs(),
                    Surface::Lamp { .. } => geo.lamp.normal.dot(centre.dir).abs(),
                };
                (z, cos)
            }
            None => (f32::NAN, 0.0),
        };
        let spp = self.settings.spp;
        let strata = (spp as f32).sqrt().ceil() as u32;
        let mut rng = Rng::new(self.settings.seed, frame as u64, pixel, 0);
        let mut sum = Vec3::ZERO;
        for s in 0..spp {
            let (jx, jy) = (rng.next_f32() - 0.5, rng.next_f32() - 0.5);
            let (_, ray) = ray_at(jx, jy);
            let hit = geo.trace(&ray);
            let lamp_uv = (
                ((s % strata) as f32 + rng.next_f32()) / strata as f32,
                (((s / strata) % strata) as f32 + rng.next_f32()) / strata as f32,
            );
            sum += geo.radiance(&ray, hit, lamp_uv, self.settings.max_depth, &mut rng);
        }
        let linear = sum * (self.settings.exposure / spp as f32);
        Pixel {
            color: linear.to_array().map(srgb8),
            depth,
            cos_view,
        }
    }
}

/// The camera ray through image point (u, v): its optical-frame direction with z = 1 (so that
/// z-depth = distance / |d_cam|) and the unit world ray.
#[inline]
fn camera_ray(k: &Intrinsics, origin: Vec3, rot: Mat3, u: f32, v: f32) -> (Vec3, Ray) {
    let d_cam = Vec3::new((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    let ray = Ray {
        origin,
        dir: (rot * d_cam).normalize(),
    };
    (d_cam, ray)
}

struct Pixel {
    color: [u8; 3],
    depth: f32,
    cos_view: f32,
}

pub use arlight_core::image::{linear_to_srgb8 as srgb8, srgb_to_linear};
