//! Gr the way the ROS graph builds it: sensor depth → fusion (tracked pose, Gv) → depth filter
//! (D′ D″ D‴, Static/Dynamic mask, Nv on Static pixels) → Gr; and frames of the built-in
//! synthetic scenes.
use super::{Frame, RawFrame};
use arlight_core::Stage;
use arlight_depth_filter::{DepthFilter, DepthFilterConfig, FilterInput};
use arlight_fusion::{Fusion, FusionConfig, FusionInput};
use arlight_synth::{DepthNoise, RenderSettings, Renderer, Scene};
use glam::Vec3;

/// Gr of every frame through the depth filter; with `fuse`, the filter gets fusion's Gv and the
/// estimate fusion's tracked pose (bootstrapped from the true first pose), as in the graph;
/// without, no Gv (every pixel Dynamic) and the true pose.
pub fn through_graph(frames: &[RawFrame], fuse: bool) -> Vec<Frame> {
    let mut filter = DepthFilter::new(DepthFilterConfig::default()).expect("filter config");
    let mut fusion = fuse.then(|| Fusion::new(FusionConfig::default()).expect("fusion config"));
    frames
        .iter()
        .map(|f| {
            let (pose, volume) = match &mut fusion {
                Some(fusion) => {
                    let out = fusion
                        .process(FusionInput {
                            depth: f.depth.clone(),
                            intrinsics: f.intrinsics,
                            first_pose: Some(f.t_world_camera),
                            light_direction: None,
                            color: Some(f.color.clone()),
                        })
                        .expect("fusion");
                    (out.t_world_camera, Some(out.gv))
                }
                None => (f.t_world_camera, None),
            };
            let gr = filter
                .process(FilterInput {
                    depth: f.depth.clone(),
                    color: f.color.clone(),
                    intrinsics: f.intrinsics,
                    t_world_camera: pose,
                    volume,
                })
                .expect("depth filter");
            Frame {
                gr,
                stamp: f.stamp,
                light_world: f.light_world,
            }
        })
        .collect()
}

/// `frames` frames of built-in scene `scene` under lamp placement `light`, rendered at 640×480
/// downsampled by 2^`level` with 4 spp and the given depth noise.
pub fn synthetic_frames(
    scene: &str,
    light: &str,
    frames: usize,
    level: u32,
    noise: DepthNoise,
) -> Vec<RawFrame> {
    let settings = RenderSettings {
        intrinsics: arlight_core::Intrinsics::kinect_vga().downsampled(level),
        spp: 4,
        noise,
        ..Default::default()
    };
    let scene = Scene::load(scene).expect("built-in scene");
    let renderer = Renderer::new(scene, light, frames, settings.clone()).expect("renderer");
    (0..frames)
        .map(|i| {
            let r = renderer.render_frame(i);
            let [x, y, z] = r.light.dominant_light_dir_world;
            RawFrame {
                intrinsics: settings.intrinsics,
                depth: r.depth,
                color: r.color,
                t_world_camera: r.t_world_camera,
                stamp: r.stamp,
                light_world: Vec3::new(x as f32, y as f32, z as f32),
            }
        })
        .collect()
}
