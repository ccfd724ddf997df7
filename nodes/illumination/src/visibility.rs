//! Visibility K(x, ωj) of the SSDO-style test (Section 5.1, Fig. 5a): a sample point yj near x is
//! projected into a G-buffer to find the surface sj there; when sj is closer to that buffer's
//! camera than yj, something lies between and light from ωj is (partly) blocked. Every buffer —
//! the main Gr and the auxiliary ones around the frustum — is tested the same way through its
//! [`Projection`] and `t_world_view`, so occluders outside the camera's view block light too.
use arlight_core::{GBuffer, Projection};
use glam::{Affine3A, Vec3};
use serde::{Deserialize, Serialize};

/// How a blocked direction is weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VisibilityMode {
    /// Eq 8: K rises from 0 to 1 with the angle between ωj and the direction tj to the occluder,
    /// which removes the false self-occlusion of a binary test (Fig. 5c → 5d).
    #[default]
    Continuous,
    /// K = 0 whenever the depth test fails (standard SSDO; for comparison).
    Binary,
}

/// Eq 8: K(x, ωj) = min(χ, 1 − tj·ωj)/χ with tj = (sj − x)/|sj − x|. An occluder exactly along
/// ωj gives 0; one at an angle whose 1 − cos exceeds χ does not block at all. `s` at `x` carries no
/// direction and does not block.
#[inline]
pub fn k_eq8(x: Vec3, s: Vec3, omega: Vec3, chi: f32) -> f32 {
    match (s - x).try_normalize() {
        Some(t) => chi.min(1.0 - t.dot(omega)) / chi,
        None => 1.0,
    }
}

/// `x.round() as i64` (the pixel nearest to image coordinate x, halves away from zero) for every
/// f32, NaN and infinities included, without the libm call `round` compiles to, and without a
/// branch on the fraction (which a march mispredicts at every other step). For |x| < 2²³ the
/// truncation and x − trunc(x) are exact; above, x is an integer and the fraction is 0.
#[inline]
pub fn nearest_pixel(x: f32) -> i64 {
    let t = x as i64;
    let f = x - t as f32;
    t.saturating_add(i64::from(f >= 0.5))
        .saturating_sub(i64::from(f <= -0.5))
}

/// One G-buffer prepared for depth tests of world points.
#[derive(Debug, Clone)]
pub struct OcclusionView<'a> {
    buffer: &'a GBuffer,
    view_from_world: Affine3A,
    world_from_view: Affine3A,
}

impl<'a> OcclusionView<'a> {
    pub fn new(buffer: &'a GBuffer) -> Self {
        let world_from_view = buffer.t_world_view.to_affine();
        Self {
            buffer,
            view_from_world: world_from_view.inverse(),
            world_from_view,
        }
    }

    pub fn buffer(&self) -> &GBuffer {
        self.buffer
    }

    /// The world point sj of the surface that hides world point `y` in this view — the buffer's
    /// surface at y's pixel, closer to the view by more than `bias` metres along its axis — or
    /// `None` when y is visible, off the buffer, behind a perspective view, or over a hole.
    #[inline]
    pub fn occluder(&self, y: Vec3, bias: f32) -> Option<Vec3> {
        self.occluder_pixel(y, bias).map(|(s, _)| s)
    }

    /// [`Self::occluder`] with the buffer pixel (u, v) sj was read from, so a caller can look up
    /// that pixel's normal, color or label (the compositor's indirect light, eqs 10–12).
    #[inline]
    pub fn occluder_pixel(&self, y: Vec3, bias: f32) -> Option<(Vec3, (u32, u32))> {
        let projection: &Projection = &self.buffer.projection;
        let (uv, depth_y) = projection.project(self.view_from_world.transform_point3(y))?;
        let (u, v) = (nearest_pixel(uv.x), nearest_pixel(uv.y));
        let depth_s = *self.buffer.depth.get_checked(u, v)?;
        (depth_s < depth_y - bias).then(|| {
            let s = self
                .world_from_view
                .transform_point3(projection.unproject(u as f32, v as f32, depth_s));
            (s, (u as u32, v as u32))
        })
    }
}

/// The surface that blocks a sample: world point sj, the index of the view it was found in (0 =
/// Gr, then the auxiliary buffers in their order) and its pixel there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Occluder {
    pub s: Vec3,
    pub view: usize,
    pub pixel: (u32, u32),
}

/// The buffers a sample point is tested against, and how a failed test is weighted.
#[derive(Debug, Clone)]
pub struct Occluders<'a> {
    views: Vec<OcclusionView<'a>>,
    mode: VisibilityMode,
    chi: f32,
    bias: f32,
    /// Occluders sj farther than this from x do not block (metres; unbounded by default).
    reach: f32,
}

impl<'a> Occluders<'a> {
    /// `views`: Gr first, then any auxiliary buffers; `chi` from eq 9; `bias` in metres.
    pub fn new(views: Vec<OcclusionView<'a>>, mode: VisibilityMode, chi: f32, bias: f32) -> Self {
        Self {
            views,
            mode,
            chi,
            bias,
            reach: f32::INFINITY,
        }
    }

    /// The same occluders, counting only surfaces sj within `reach` metres of x. An image-space
    /// depth test finds sj anywhere along the view ray behind which yj lies, however far from x
    /// (the halo of SSAO at depth edges, and a whole column behind an object in an orthographic
    /// buffer); the compositor's virtual occluders use the sample radius as their reach, so a
    /// virtual object's occlusion stays in the neighbourhood the samples stand for and pixels
    /// away from it keep Rd (eq 13 then leaves them exactly as the camera saw them).
    pub fn with_reach(mut self, reach: f32) -> Self {
        self.reach = reach;
        self
    }

    /// K(x, ωj) for the sample point `y` = x + r·ωj: the smallest over all buffers (the most
    /// blocking one wins); 1 where no buffer sees an occluder.
    #[inline]
    pub fn k(&self, x: Vec3, y: Vec3, omega: Vec3) -> f32 {
        self.occlusion(x, y, omega).0
    }

    /// K(x, ωj) as [`Self::k`], and the occluder sj of the most blocking buffer (`None` when no
    /// buffer blocks y, K = 1): the point the indirect light of eq 10 comes from.
    #[inline]
    pub fn occlusion(&self, x: Vec3, y: Vec3, omega: Vec3) -> (f32, Option<Occluder>) {
        let mut k = 1.0f32;
        let mut by = None;
        for (index, view) in self.views.iter().enumerate() {
            if let Some((s, pixel)) = view.occluder_pixel(y, self.bias) {
                if (s - x).length_squared() > self.reach * self.reach {
                    continue;
                }
                let kv = match self.mode {
                    VisibilityMode::Binary => 0.0,
                    VisibilityMode::Continuous => k_eq8(x, s, omega, self.chi),
                };
                if by.is_none() || kv < k {
                    by = Some(Occluder {
                        s,
                        view: index,
                        pixel,
                    });
                }
                k = k.min(kv);
                if k == 0.0 {
                    break;
                }
            }
        }
        (k, by)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::{Image, Intrinsics, Se3};

    /// The depth tests must read the pixels `round` picks, or the shading would move.
    #[test]
    fn nearest_pixel_is_round_for_every_float() {
        let mut xs = vec![
            0.5,
            -0.5,
            1.5,
            -1.5,
            0.499_999_97,
            -0.499_999_97,
            2.5,
            8_388_607.5,
            8_388_608.0,
            1e19,
            -1e19,
            1e30,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
            -0.0,
        ];
        // Every float between −2 and 2 at a stride, and a sweep over an image's range.
        xs.extend(
            (-(1 << 30)..(1 << 30))
                .step_by(9973)
                .map(|i| i as f32 / (1 << 28) as f32),
        );
        xs.extend((0..200_000).map(|i| i as f32 * 0.003_7 - 20.0));
        for x in xs {
            assert_eq!(nearest_pixel(x), x.round() as i64, "{x}");
        }
    }

    #[test]
    fn k_is_zero_along_the_occluder_and_one_far_from_it() {
        let chi = 0.97;
        let x = Vec3::ZERO;
        assert_eq!(k_eq8(x, Vec3::Z, Vec3::Z, chi), 0.0);
        assert_eq!(k_eq8(x, Vec3::X, Vec3::Z, chi), 1.0);
        let k45 = k_eq8(x, Vec3::new(1.0, 0.0, 1.0), Vec3::Z, chi);
        assert!((k45 - (1.0 - 0.5f32.sqrt()) / chi).abs() < 1e-5, "{k45}");
        assert_eq!(k_eq8(x, x, Vec3::Z, chi), 1.0);
    }

    #[test]
    fn a_wall_in_front_blocks_a_point_behind_it() {
        let k = Intrinsics {
            width: 8,
            height: 8,
            fx: 8.0,
            fy: 8.0,
            cx: 3.5,
            cy: 3.5,
        };
        let wall = GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view: Se3::IDENTITY,
            depth: Image::filled(8, 8, 1.0),
            normals: Image::filled(8, 8, Vec3::NEG_Z),
            weights: None,
            color: None,
            source: None,
        };
        let view = OcclusionView::new(&wall);
        let s = view.occluder(Vec3::new(0.0, 0.0, 2.0), 0.01).unwrap();
        assert!(s.abs_diff_eq(Vec3::new(0.0, 0.0, 1.0), 0.1), "{s}");
        assert!(view.occluder(Vec3::new(0.0, 0.0, 0.995), 0.01).is_none());
        assert!(view.occluder(Vec3::new(0.0, 0.0, -1.0), 0.01).is_none());
        assert!(view.occluder(Vec3::new(50.0, 0.0, 2.0), 0.01).is_none());
        let occ = Occluders::new(vec![view], VisibilityMode::Binary, 0.97, 0.01);
        let (x, y) = (Vec3::new(0.0, 0.0, 3.0), Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(occ.k(x, y, Vec3::NEG_Z), 0.0);
        // The wall is 2 m from x: beyond a reach of 1.5 m it does not block, within 2.5 m it does.
        assert_eq!(occ.clone().with_reach(1.5).k(x, y, Vec3::NEG_Z), 1.0);
        assert_eq!(occ.with_reach(2.5).k(x, y, Vec3::NEG_Z), 0.0);
    }
}
