//! Ground truth written beside the frames: `lights.json` in the schema of
//! [`arlight_core::ground_truth`] (the Mitsuba reference's) and `objects.json`.
//!
//! The lamp's SH is the exact incident radiance at the reference point, integrated over the
//! rectangle (not a small-lamp approximation): Σ L·Y(ωᵢ)·dΩᵢ with dΩ = dA·cosθₗ/r² over a grid of
//! lamp cells; the environment adds L_env·√(4π) to the constant coefficient. Occlusion by the scene
//! and bounce light are not included, as in the reference.
use crate::geometry::Primitive;
use crate::lamp::{LightSchedule, RectLamp};
use crate::scene::Scene;
use crate::trajectory;
use arlight_core::ground_truth::{AreaLamp, FrameLight, Lamp, LightsFile};
use arlight_core::sh::{self, COEFFS};
use arlight_core::{Se3, Stamp};
use glam::{DMat3, DQuat, Vec3};
use serde_json::{json, Value};

/// Lamp cells per edge for the SH integral (the SH varies slowly over a 0.5 m lamp at 2 m).
const SH_GRID: usize = 48;

/// Per-channel SH of lamp + environment radiance at the reference point, directions rotated by
/// `to_frame` (world → the frame the SH is expressed in).
pub fn incident_sh(scene: &Scene, lamp: &RectLamp, to_frame: DQuat) -> Vec<[f64; 3]> {
    let reference = scene.reference();
    let rot = DMat3::from_quat(to_frame).as_mat3();
    let cell = lamp.area() / (SH_GRID * SH_GRID) as f32;
    let mut acc = [0f64; COEFFS];
    for i in 0..SH_GRID {
        for j in 0..SH_GRID {
            let p = lamp.point(
                (i as f32 + 0.5) / SH_GRID as f32,
                (j as f32 + 0.5) / SH_GRID as f32,
            );
            let w = p - reference;
            let r2 = w.length_squared();
            let dir = w / r2.sqrt();
            let cos_l = (-lamp.normal.dot(dir)).max(0.0);
            let d_omega = (cell * cos_l / r2) as f64;
            for (a, b) in acc.iter_mut().zip(sh::basis(rot * dir)) {
                *a += b as f64 * d_omega;
            }
        }
    }
    let env = Vec3::from(scene.environment_radiance).as_dvec3();
    let l = lamp.radiance.as_dvec3();
    let y00_integral = (4.0 * std::f64::consts::PI).sqrt();
    (0..COEFFS)
        .map(|i| {
            let c = |ch: usize| acc[i] * l[ch] + if i == 0 { env[ch] * y00_integral } else { 0.0 };
            [c(0), c(1), c(2)].map(round6)
        })
        .collect()
}

/// Six decimals, as the reference file prints them.
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

fn v3(v: Vec3) -> [f64; 3] {
    v.as_dvec3().to_array().map(round6)
}

/// The ground-truth light of frame `index` seen from `t_world_camera`.
pub fn frame_light(
    scene: &Scene,
    schedule: &LightSchedule,
    index: usize,
    stamp: Stamp,
    t_world_camera: &Se3,
) -> FrameLight {
    let (name, lamp) = schedule.active(index);
    let r_cw = t_world_camera.rotation.conjugate();
    let dir = crate::lamp::direction(lamp.placement);
    let to_cam = |v: Vec3| (r_cw * v.as_dvec3()).as_vec3();
    FrameLight {
        index,
        timestamp: stamp.secs_f64(),
        active_light: name.clone(),
        dominant_light_dir_world: v3(dir),
        dominant_light_dir_camera: v3(to_cam(dir)),
        // The lamp centre as a point in the camera frame (T_camera_world · centre).
        light_center_camera: v3(t_world_camera
            .inverse()
            .transform_point(lamp.center.as_dvec3())
            .as_vec3()),
        sh_camera_rgb: incident_sh(scene, lamp, r_cw),
    }
}

/// The whole `lights.json` for `frames` of a sequence.
pub fn lights_file(
    scene: &Scene,
    schedule: &LightSchedule,
    exposure: f64,
    frames: Vec<FrameLight>,
) -> LightsFile {
    let n = frames.len();
    let last = n.saturating_sub(1);
    let mut lights: Vec<Lamp> = schedule
        .lamps
        .iter()
        .enumerate()
        .map(|(k, (name, lamp))| {
            let active = match schedule.switch_frame {
                Some(s) if k == 0 => [0, s.saturating_sub(1)],
                Some(s) => [s, last],
                None => [0, last],
            };
            let radiance = lamp.radiance.as_dvec3();
            let area = scene.lamp.size[0] as f64 * scene.lamp.size[1] as f64;
            Lamp {
                name: name.clone(),
                kind: "area_rectangle (one-sided, Lambertian emitter)".into(),
                color_rgb: [1.0; 3],
                radiance_rgb: v3(lamp.radiance),
                active_frames: active,
                area: Some(AreaLamp {
                    center_world: v3(lamp.center),
                    emitting_normal_world: v3(lamp.normal),
                    size_m: scene.lamp.size.map(f64::from),
                    power_rgb: (radiance * std::f64::consts::PI * area)
                        .to_array()
                        .map(round6),
                    azimuth_deg: lamp.placement.azimuth_deg as f64,
                    elevation_deg: lamp.placement.elevation_deg as f64,
                    distance_m: lamp.distance as f64,
                    direction_world: v3(crate::lamp::direction(lamp.placement)),
                    sh_world_rgb: incident_sh(scene, lamp, DQuat::IDENTITY),
                }),
                irradiance_unoccluded_rgb: None,
            }
        })
        .collect();
    let env = Vec3::from(scene.environment_radiance);
    lights.push(Lamp {
        name: "ambient".into(),
        kind: "constant_environment".into(),
        color_rgb: [1.0; 3],
        radiance_rgb: v3(env),
        active_frames: [0, last],
        area: None,
        irradiance_unoccluded_rgb: Some(v3(env * std::f32::consts::PI)),
    });
    let conventions = json!({
        "world": "right-handed, z up, metres, origin = floor centre",
        "camera": "OpenCV/TUM optical frame: x right, y down, z forward",
        "direction": "unit vector FROM the reference point (scene centre) TOWARD the light centre",
        "power": "radiant power = pi * area * radiance (renderer units)",
        "sh": "real SH l<=3, order (0,0),(1,-1),(1,0),(1,1),(2,-2)..(3,3), no Condon-Shortley phase (Y1-1=0.488603*y, Y10=..*z, Y11=..*x); coefficients of incident radiance at the reference point: lamp rectangle (no occlusion) + constant env over the full sphere (floor occlusion/bounce NOT included)",
        "color": "RGB png = sRGB(clip(exposure * linear radiance)), exposure fixed for the whole sequence",
        "renderer": "arlight-synth (path tracer, nodes/synth)",
    });
    LightsFile {
        conventions: match conventions {
            Value::Object(m) => m,
            _ => serde_json::Map::new(),
        },
        exposure,
        reference_point_world: scene.reference_point.map(f64::from),
        lights,
        dominant_switch_frame: schedule.switch_frame.filter(|s| *s < n),
        frames,
    }
}

/// `objects.json`: every primitive in the reference's layout; moving ones under `dynamic` with
/// their offset per frame.
pub fn objects_json(scene: &Scene, frames: usize) -> Value {
    let entry = |name: &str, shape: &Primitive, albedo: [f32; 3]| {
        let mut v = match shape {
            Primitive::Plane { center, size } => {
                json!({"type": "plane", "center": center, "size": size})
            }
            Primitive::Box {
                center,
                size,
                yaw_deg,
            } => {
                json!({"type": "box", "center": center, "size": size, "yaw_deg": yaw_deg})
            }
            Primitive::Sphere { center, radius } => {
                json!({"type": "sphere", "center": center, "radius": radius})
            }
            Primitive::Cylinder {
                base,
                radius,
                height,
            } => {
                json!({"type": "cylinder", "base": base, "radius": radius, "height": height})
            }
        };
        v["name"] = json!(name);
        v["albedo"] = json!(albedo);
        v
    };
    let (moving, fixed): (Vec<_>, Vec<_>) =
        scene.objects.iter().partition(|o| o.velocity.is_some());
    let dynamic: Vec<Value> = moving
        .iter()
        .map(|o| {
            let mut v = entry(&o.name, &o.shape, o.albedo);
            v["velocity"] = json!(o.velocity);
            v["offsets"] = (0..frames)
                .map(|i| {
                    let t = trajectory::seconds(i);
                    json!({"index": i, "timestamp": trajectory::stamp(i), "offset": v3(o.offset_at(t))})
                })
                .collect();
            v
        })
        .collect();
    json!({
        "world_frame": "right-handed, z up, metres, origin = floor centre",
        "static": fixed.iter().map(|o| entry(&o.name, &o.shape, o.albedo)).collect::<Vec<_>>(),
        "dynamic": dynamic,
    })
}
