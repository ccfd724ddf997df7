//! Synthetic RGB-D frames for the depth filter's tests and benchmark: a slanted wall, a box in
//! front of it and an optional paddle (the paper's waving hand), rendered as noiseless truth, as
//! a Kinect-like sensor frame (depth-dependent noise, shadow and dropout holes) and as the
//! volume's raycast Gv.
#![allow(dead_code)] // each test binary uses a different part

use arlight_core::{ColorImage, DepthImage, GBuffer, Image, Intrinsics, Projection, Se3};
use glam::Vec3;

pub const WALL_GRAY: u8 = 120;
pub const BOX_RGB: [u8; 3] = [200, 60, 60];
pub const PADDLE_RGB: [u8; 3] = [250, 220, 60];
pub const BOX_Z: f32 = 1.5;
pub const PADDLE_Z: f32 = 1.0;

/// A `width × height` camera with the Kinect's field of view.
pub fn camera(width: u32, height: u32) -> Intrinsics {
    let s = width as f32 / 640.0;
    Intrinsics {
        width,
        height,
        fx: 525.0 * s,
        fy: 525.0 * s,
        cx: (width as f32 - 1.0) / 2.0,
        cy: (height as f32 - 1.0) / 2.0,
    }
}

/// Axis-aligned pixel rectangle `[u0, u1) × [v0, v1)`.
#[derive(Debug, Clone, Copy)]
pub struct Rect {
    pub u0: u32,
    pub v0: u32,
    pub u1: u32,
    pub v1: u32,
}

impl Rect {
    pub fn contains(&self, u: u32, v: u32) -> bool {
        (self.u0..self.u1).contains(&u) && (self.v0..self.v1).contains(&v)
    }
    /// The rectangle shrunk by `m` pixels on every side.
    pub fn eroded(&self, m: u32) -> Rect {
        Rect {
            u0: self.u0 + m,
            v0: self.v0 + m,
            u1: self.u1 - m,
            v1: self.v1 - m,
        }
    }
    /// Pixels of the rectangle.
    pub fn pixels(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (self.v0..self.v1).flat_map(move |v| (self.u0..self.u1).map(move |u| (u, v)))
    }
}

/// The scene's layout, scaled to the image size.
#[derive(Debug, Clone, Copy)]
pub struct Scene {
    pub width: u32,
    pub height: u32,
    pub box_rect: Rect,
    pub paddle: Option<Rect>,
}

impl Scene {
    pub fn new(width: u32, height: u32) -> Self {
        let (w, h) = (width, height);
        Self {
            width,
            height,
            box_rect: Rect {
                u0: w * 3 / 16,
                v0: h * 5 / 12,
                u1: w * 7 / 16,
                v1: h * 5 / 6,
            },
            paddle: None,
        }
    }

    /// The same scene with a 16×30-pixel (at 160×120) paddle whose top-left is at (u, v).
    pub fn with_paddle(mut self, u: u32, v: u32) -> Self {
        let s = self.width / 160;
        self.paddle = Some(Rect {
            u0: u,
            v0: v,
            u1: u + 16 * s,
            v1: v + 30 * s,
        });
        self
    }

    /// The wall: slanted, 2 m at the image centre, 3 mm deeper per pixel to the right.
    pub fn wall_z(&self, u: u32) -> f32 {
        2.0 + 0.003 * (u as f32 - self.width as f32 / 2.0) * 160.0 / self.width as f32
    }

    /// Noiseless depth Dtrue and color Ic (with ±2 levels of camera noise on the color).
    pub fn render(&self) -> (DepthImage, ColorImage) {
        let depth = Image::from_fn(self.width, self.height, |u, v| match self.surface(u, v) {
            Surface::Paddle => PADDLE_Z,
            Surface::Box => BOX_Z,
            Surface::Wall => self.wall_z(u),
        });
        let mut rng = Rng(0x5eed);
        let color = Image::from_fn(self.width, self.height, |u, v| {
            let base = match self.surface(u, v) {
                Surface::Paddle => PADDLE_RGB,
                Surface::Box => BOX_RGB,
                Surface::Wall => [WALL_GRAY; 3],
            };
            let n = (rng.uniform() * 5.0) as i32 - 2;
            base.map(|c| (c as i32 + n).clamp(0, 255) as u8)
        });
        (depth, color)
    }

    pub fn surface(&self, u: u32, v: u32) -> Surface {
        if self.paddle.is_some_and(|p| p.contains(u, v)) {
            Surface::Paddle
        } else if self.box_rect.contains(u, v) {
            Surface::Box
        } else {
            Surface::Wall
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    Wall,
    Box,
    Paddle,
}

/// A deterministic xorshift generator (tests must not depend on a random seed).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Approximately standard normal (Irwin–Hall with 12 uniforms).
    pub fn normal(&mut self) -> f32 {
        (0..12).map(|_| self.uniform()).sum::<f32>() - 6.0
    }
}

/// Kinect v1 axial noise σ(z) = 1.2 mm + 1.9 mm·(z − 0.4 m)² (Nguyen et al. 2012).
pub fn kinect_sigma(z: f32) -> f32 {
    0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)
}

/// What the sensor gives for `truth`: depth noise, projector-shadow holes 3 pixels wide left of
/// every step towards the camera, square dropout holes (3–6 pixels) and 1 % single-pixel dropouts.
pub fn sensor_depth(truth: &DepthImage, seed: u64) -> DepthImage {
    let (w, h) = (truth.width(), truth.height());
    let mut rng = Rng(seed);
    let mut dc = truth.map(|&z| z);
    for z in dc.as_mut_slice() {
        *z += kinect_sigma(*z) * rng.normal();
    }
    for v in 0..h {
        for u in 1..w {
            if *truth.get(u, v) < *truth.get(u - 1, v) - 0.1 {
                for s in u.saturating_sub(3)..u {
                    dc.set(s, v, f32::NAN);
                }
            }
        }
    }
    let blocks = (w * h / 400) as usize;
    for _ in 0..blocks {
        let (u, v) = (
            (rng.uniform() * w as f32) as u32,
            (rng.uniform() * h as f32) as u32,
        );
        let size = 3 + (rng.uniform() * 4.0) as u32;
        for y in v..(v + size).min(h) {
            for x in u..(u + size).min(w) {
                dc.set(x, y, f32::NAN);
            }
        }
    }
    for z in dc.as_mut_slice() {
        if rng.uniform() < 0.01 {
            *z = f32::NAN;
        }
    }
    dc
}

/// The volume's raycast Gv of `scene` (a well-converged volume: 0.5 mm noise, weight 10,
/// fronto-parallel normals as all surfaces but the slight wall slant are).
pub fn volume(scene: &Scene, t_world_camera: Se3) -> GBuffer {
    let (truth, _) = scene.render();
    let mut rng = Rng(0xfeed);
    let depth = truth.map(|&z| z + 0.0005 * rng.normal());
    let (w, h) = (scene.width, scene.height);
    GBuffer {
        view: "camera".into(),
        projection: Projection::Perspective(camera(w, h)),
        t_world_view: t_world_camera,
        depth,
        normals: Image::filled(w, h, Vec3::NEG_Z),
        weights: Some(Image::filled(w, h, 10.0)),
        color: None,
        source: None,
    }
}

/// The folder of the demo's sequence (`arlight demo`'s default: the desk, Kinect noise, 30
/// frames at 16 spp) in the build folder's `target/demo-cache/`, rendered there first when
/// absent (half a second a frame on two cores), so the tests that hold its numbers always run.
pub fn demo_sequence() -> std::path::PathBuf {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let seq = arlight_synth::cache::Sequence::DEMO;
    let cached =
        arlight_synth::cache::cached_sequence(&seq, &root, |_, _| {}).unwrap_or_else(|e| {
            panic!(
                "rendering the demo sequence into {}: {e}",
                seq.dir(&root).display()
            )
        });
    if let Some(r) = &cached.rendered {
        eprintln!(
            "rendered {} ({:.2} s per frame)",
            r.out.display(),
            r.seconds_per_frame
        );
    }
    cached.dir
}
