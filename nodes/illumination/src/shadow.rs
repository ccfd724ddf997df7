//! Shadows of the dominant light cast by the real scene, not in the paper: its SSDO (eq 8) only
//! tests sample points within the sample radius r, so a real surface farther away casts no
//! shadow. [`RealMarch`] marches from a surface toward the light through the real buffers (Gr
//! and the auxiliary views). The light fit (module [`crate::direct`]) and the compositor's direct
//! term shade the dominant light with the same march, so the strength the fit finds is the one
//! the compositor's shadows need.
use arlight_core::GBuffer;
use glam::{Affine3A, Vec3};

/// Metres a shadow ray starts off its surface (along the normal), against self-hits.
pub const RAY_OFFSET: f32 = 2e-3;
/// Metres between the steps of the real-occluder march: a 4 cm table top crossed at 40° holds
/// three of them, so the march does not step over thin occluders.
const MARCH_STEP: f32 = 0.015;
/// Most steps of one march (bounds the cost of a long `real_shadow_distance`).
const MAX_MARCH_STEPS: u32 = 128;
/// Metres from x where the march starts (nearer, the surface hides itself).
pub const MARCH_START: f32 = 0.02;
/// Metres a step must lie behind a buffer's surface to be hidden in that buffer. Smaller than
/// the SSDO's bias (eq 8): a step inside a 4 cm table top, or just inside an occluder's
/// silhouette, is hidden by less than 3 cm in the view facing that surface, and the march already
/// needs every buffer to agree before it calls a step inside, which keeps depth noise from
/// casting shadows.
pub const MARCH_BIAS: f32 = 0.01;
/// Metres a step may lie behind a buffer's surface and still be inside that surface's object:
/// the thickness of the real objects the march expects (a 40 cm sphere is crossed by steps
/// within 20 cm of its near side). A view whose surface is farther in front says nothing about
/// the step — without this bound a wall across the room in a side view, in front of every
/// step that leaves the camera's frustum, put the whole frame in shadow.
const MARCH_THICKNESS: f32 = 0.25;

/// Real occluders toward the light: a march from x toward the light that stops in shadow where
/// a step is inside real geometry — hidden, by more than the bias and less than
/// [`MARCH_THICKNESS`], in every buffer that has a surface at its pixel (the intersection of
/// what the views see as solid: the real scene's visual hull). Hidden in one buffer is no shadow test: a step toward a light behind the scene
/// passes behind every surface the camera sees, and in a side view nearly every point of the
/// scene is behind something, so a virtual object under a front or back lamp came out black.
#[derive(Debug, Clone)]
pub struct RealMarch<'a> {
    buffers: Vec<(&'a GBuffer, Affine3A)>,
    distance: f32,
}

impl<'a> RealMarch<'a> {
    /// `buffers`: Gr then the auxiliary buffers (real geometry only); `distance`: metres marched.
    pub fn new(buffers: impl IntoIterator<Item = &'a GBuffer>, distance: f32) -> Self {
        Self {
            buffers: buffers
                .into_iter()
                .map(|b| (b, b.t_world_view.to_affine().inverse()))
                .collect(),
            distance,
        }
    }

    /// Whether world point `y` is inside real geometry: hidden in every buffer with a surface
    /// at its pixel within [`MARCH_THICKNESS`] in front of it, and there is at least one.
    fn inside(&self, y: Vec3) -> bool {
        let mut hidden = false;
        for (buffer, view_from_world) in &self.buffers {
            let projection = &buffer.projection;
            let Some((uv, depth_y)) = projection.project(view_from_world.transform_point3(y))
            else {
                continue;
            };
            let at = buffer
                .depth
                .get_checked(uv.x.round() as i64, uv.y.round() as i64);
            let Some(&depth_s) = at.filter(|d| d.is_finite()) else {
                continue;
            };
            if depth_s >= depth_y - MARCH_BIAS {
                return false;
            }
            if depth_y - depth_s > MARCH_THICKNESS {
                // A surface this far in front is some other object along the view's ray (a
                // wall across the room in a side view), not one the step is inside of.
                continue;
            }
            hidden = true;
        }
        hidden
    }

    /// 0 when a step from surface (x, n) toward `toward` is inside real geometry, else 1;
    /// `jitter` in [0, 1) shifts the steps.
    pub fn visibility(&self, x: Vec3, n: Vec3, toward: Vec3, jitter: f32) -> f32 {
        let o = x + n * RAY_OFFSET;
        let span = (self.distance - MARCH_START).max(0.0);
        let steps = ((span / MARCH_STEP).ceil() as u32).clamp(1, MAX_MARCH_STEPS);
        let hidden = (0..steps).any(|k| {
            let t = MARCH_START + span * (k as f32 + jitter) / steps as f32;
            self.inside(o + toward * t)
        });
        if hidden {
            0.0
        } else {
            1.0
        }
    }
}
