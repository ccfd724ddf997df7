//! The `synthetic` source: the built-in scenes of `arlight-synth` rendered frame by frame as they
//! are played, with their ground truth (pose and true light), so the graph runs with no files at
//! all. The path tracer takes about a second a frame on 2 cores: for real-time playback render a
//! dataset once with `arlight synth` and play it with the `tum` source.
use crate::error::SourceError;
use crate::frame::{FrameSource, GroundTruth, RgbdFrame};
use arlight_core::ground_truth::LightsFile;
use arlight_core::Intrinsics;
use arlight_synth::{DepthNoise, RenderSettings, Renderer, Scene};
use serde::{Deserialize, Serialize};

/// `sensor.synthetic.*`: what to render (the scene is `sensor.path`, a built-in name or a YAML path).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SyntheticOptions {
    /// A lamp placement of the scene (left, front_left, front, front_right, right) or `switch`.
    pub light: String,
    pub frames: usize,
    pub noise: DepthNoise,
    /// Samples per pixel of the path tracer.
    pub spp: u32,
    pub seed: u64,
}

impl Default for SyntheticOptions {
    fn default() -> Self {
        let r = RenderSettings::default();
        Self {
            light: "front_left".into(),
            frames: 60,
            noise: DepthNoise::None,
            spp: r.spp,
            seed: r.seed,
        }
    }
}

/// A synthetic scene played as a [`FrameSource`].
pub struct SyntheticSource {
    renderer: Renderer,
    /// The scene's lamps and their true SH, for each frame's true light.
    lights: LightsFile,
    next: usize,
}

impl SyntheticSource {
    /// Prepares `scene` (a built-in name or a scene YAML path); errors name the bad scene, lamp or
    /// setting and list what exists.
    pub fn open(scene: &str, opts: &SyntheticOptions) -> Result<Self, SourceError> {
        let synth = |e: arlight_synth::SynthError| SourceError::Synthetic(e.to_string());
        let settings = RenderSettings {
            spp: opts.spp,
            seed: opts.seed,
            noise: opts.noise,
            ..RenderSettings::default()
        };
        let renderer = Renderer::new(
            Scene::load(scene).map_err(synth)?,
            &opts.light,
            opts.frames,
            settings,
        )
        .map_err(synth)?;
        let lights = arlight_synth::truth::lights_file(
            renderer.scene(),
            renderer.schedule(),
            renderer.settings().exposure as f64,
            Vec::new(),
        );
        Ok(Self {
            renderer,
            lights,
            next: 0,
        })
    }
}

impl FrameSource for SyntheticSource {
    fn intrinsics(&self) -> Intrinsics {
        self.renderer.settings().intrinsics
    }

    fn next_frame(&mut self) -> Result<Option<RgbdFrame>, SourceError> {
        if self.next >= self.renderer.frames() {
            return Ok(None);
        }
        let f = self.renderer.render_frame(self.next);
        self.next += 1;
        let light = self.lights.true_light(&f.light);
        Ok(Some(RgbdFrame {
            stamp: f.stamp,
            color: f.color,
            depth: f.depth,
            ground_truth: Some(GroundTruth {
                t_world_camera: f.t_world_camera,
                light,
            }),
        }))
    }

    fn len_hint(&self) -> Option<usize> {
        Some(self.renderer.frames())
    }

    fn rewind(&mut self) -> Result<(), SourceError> {
        self.next = 0;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> SyntheticOptions {
        SyntheticOptions {
            frames: 2,
            spp: 1,
            ..Default::default()
        }
    }

    #[test]
    fn plays_the_sphere_scene_with_ground_truth() {
        let mut src = SyntheticSource::open("sphere", &small()).unwrap();
        assert_eq!(src.len_hint(), Some(2));
        let k = src.intrinsics();
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!((f.color.width(), f.depth.height()), (k.width, k.height));
        assert!(f.depth.valid_count() > 1000);
        let gt = f.ground_truth.clone().unwrap();
        let light = gt.light.expect("the true light of the frame");
        assert_eq!(light.stamp, f.stamp);
        // front_left: azimuth −135°, elevation 50°.
        let expected = glam::Vec3::new(-0.454519, -0.454519, 0.766044);
        assert!(light.dominant_direction_world.distance(expected) < 1e-3);
        let f2 = src.next_frame().unwrap().unwrap();
        assert!(f2.stamp > f.stamp);
        assert!(src.next_frame().unwrap().is_none());
        src.rewind().unwrap();
        let again = src.next_frame().unwrap().unwrap();
        assert_eq!(again.stamp, f.stamp);
        // The exact pixels of the renderer's own output, and the same again after a rewind.
        let settings = RenderSettings {
            spp: 1,
            ..RenderSettings::default()
        };
        let rendered = Renderer::new(Scene::load("sphere").unwrap(), "front_left", 2, settings)
            .unwrap()
            .render_frame(0);
        for frame in [&f, &again] {
            assert!(
                frame.color == rendered.color,
                "color differs from the renderer's"
            );
            let same_depth = frame
                .depth
                .as_slice()
                .iter()
                .zip(rendered.depth.as_slice())
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same_depth, "depth differs from the renderer's");
        }
    }

    #[test]
    fn unknown_scene_and_lamp_are_named() {
        let e = SyntheticSource::open("kitchen", &small())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("kitchen") && e.contains("desk"), "{e}");
        let opts = SyntheticOptions {
            light: "ceiling".into(),
            ..small()
        };
        let e = SyntheticSource::open("desk", &opts)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("ceiling") && e.contains("front_left"), "{e}");
    }
}
