//! The dominant light's strength a and the ambient light bk with the light's shadow traced (ours,
//! beside the readouts of module [`crate::readout`]).
//!
//! The direction search models the dominant light in SH, a·Y(ω), through T. Band-limited to
//! band 3, that light is a lobe some 40° wide, and T's visibility (eqs 7–8) takes from it only
//! the directions blocked near ω: a pixel in a compact object's shadow keeps most of the lobe.
//! The SH model cannot make a shadow dark, so fitted to real shadows it removes the light they
//! have from the sky instead (sky ≈ 0) and makes the lamp stronger to keep the lit surfaces as
//! bright. A renderer that shades the dominant light with a hard shadow (the compositor's
//! `shadows: directional`) then draws black shadows and overlit faces.
//!
//! Along the chosen direction ω the strengths are therefore fitted again with the light as that
//! renderer shades it:
//!
//! Ic(x) ≈ a·max(0, n·ω)·V(x, ω) + Σk bk·T(x)·Hk,   a > 0, bk ≥ 0,
//!
//! V from the shadow march through the real buffers ([`crate::shadow::RealMarch`], the one the
//! compositor shades real occluders with) and the ambient terms Hk (sky and ground,
//! [`crate::readout::ambient_terms`]) through T as in the search. Three columns: the rows' normal
//! equations are 3×3 and fold over frames with the SH fit's forgetting factor
//! ([`crate::temporal`]), so both fits see the same history.
//!
//! **With the bounce light** (`bounce`, [`crate::bounce::RealBounce`]): a real surface is lit
//! by the other real surfaces too, and the compositor lights a virtual one with their bounce
//! (eq 10, their observed Ic, as far as the far march reaches) instead of l in those
//! directions. Fitted without it, the ambient terms take the real surfaces' bounce between
//! each other on average — on the desk scene two to three times the ambient light there is —
//! and the compositor adds it to a virtual object a second time. So each row's Ic is first
//! reduced by the bounce from the sources the camera sees, its T keeps only the directions no
//! real surface was found along (T_open), and the bounce of sources only an auxiliary view
//! shows, eq 10's model max(0, n(sj)·ω), joins the dominant light's column:
//!
//! Ic(x) − Bobs(x) ≈ a·(max(0, n·ω)·V(x, ω) + Bω(x)) + Σk bk·T_open(x)·Hk.
use crate::bounce::{pixel_noise, RealBounce};
use crate::readout::{ambient_terms, nonnegative_fit, Dominant, ModelFit};
use crate::selection::Sample;
use crate::shadow::RealMarch;
use crate::solve::{LeastSquaresSums, CHANNELS};
use crate::transfer::Surface;
use arlight_core::sh::ShCoeffs;
use glam::Vec3;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Columns of the model: the shadowed directional light, then the sky and ground terms.
pub const TERMS: usize = 3;

/// Most rows of a frame the refit marches for: an even subset of the fit's M rows. Three
/// strengths need far fewer rows than the 16 SH coefficients, and the march (up to a hundred
/// steps through every buffer per row) is the refit's whole cost.
pub const MAX_ROWS: usize = 500;

/// One row of the light fit as this refit needs it: the sample, its surface and its T.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    pub sample: Sample,
    pub surface: Surface,
    pub t: ShCoeffs,
}

/// Normal equations of the model's [`TERMS`] columns for the [`crate::solve::CHANNELS`] right-hand sides.
pub type DirectEquations = LeastSquaresSums<TERMS>;

impl DirectEquations {
    /// The equations of an even subset of `rows` (at most [`MAX_ROWS`]) with the dominant
    /// light toward `omega` (world, unit), shadowed by `march`, with the real surfaces' bounce
    /// light from `bounce` where given (module docs); rows march in parallel.
    pub fn of_rows(
        rows: &[Row],
        omega: Vec3,
        march: &RealMarch,
        bounce: Option<&RealBounce>,
    ) -> Self {
        let terms = ambient_terms();
        let rows: Vec<&Row> = rows
            .iter()
            .step_by(rows.len().div_ceil(MAX_ROWS).max(1))
            .collect();
        let equations: Vec<([f64; TERMS], [f32; CHANNELS])> = rows
            .par_iter()
            .enumerate()
            .map(|(i, row)| {
                let cosine = row.surface.n.dot(omega).max(0.0);
                // Steps shifted per row by the golden ratio: rows sample the march's gaps evenly.
                let jitter = (i as f32 * 0.618_034).fract();
                let v = if cosine > 0.0 {
                    march.visibility(row.surface.x, row.surface.n, omega, jitter)
                } else {
                    0.0
                };
                let (mut ic, mut direct, mut t) = (row.sample.ic, cosine * v, row.t);
                if let Some(bounce) = bounce {
                    let (u, v) = row.sample.cell;
                    let b = bounce.at(row.surface, row.sample.cell, omega, pixel_noise(u, v));
                    for (c, o) in ic.iter_mut().zip(b.observed) {
                        *c -= o;
                    }
                    direct += b.per_strength;
                    t = b.t_open;
                }
                let ambient =
                    |h: &ShCoeffs| -> f64 { t.iter().zip(h).map(|(t, h)| (t * h) as f64).sum() };
                ([direct as f64, ambient(&terms[0]), ambient(&terms[1])], ic)
            })
            .collect();
        let mut eq = Self::default();
        for (row, (columns, ic)) in rows.iter().zip(equations) {
            eq.add_columns(&columns, ic, row.sample.weight);
        }
        eq
    }

    /// The non-negative fit of channel `c` ([`crate::solve::CHANNELS`] order); `None` when no positive
    /// directional strength fits (no row lit, or no data).
    pub fn fit(&self, c: usize) -> Option<ModelFit> {
        let gram = DMatrix::from_fn(TERMS, TERMS, |i, j| self.gram[i][j]);
        let rhs = DVector::from_fn(TERMS, |i, _| self.rhs[c][i]);
        nonnegative_fit(&gram, &rhs, self.sq[c])
    }

    /// The dominant light toward `direction` with this model's strengths.
    pub fn dominant(&self, direction: Vec3) -> Dominant {
        Dominant::from_fits(
            direction,
            self.fit(0),
            std::array::from_fn(|c| self.fit(c + 1)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::sh::{basis, irradiance_from_radiance};
    use arlight_core::{GBuffer, Se3};
    use std::f32::consts::PI;

    /// A floor at z = 0 seen from 1 m above (camera looking down), with a box 20 cm tall
    /// standing on its left part (pixels u < 16), as the only buffer.
    fn floor_with_box() -> GBuffer {
        // View looking down −z from (0, 0, 1): view +z is world −z (a half turn about x).
        let t_world_view = Se3::new(
            glam::DQuat::from_rotation_x(std::f64::consts::PI),
            glam::DVec3::new(0.0, 0.0, 1.0),
        );
        crate::test_views::stepped_view(t_world_view, 16)
    }

    /// Floor points lit by a lamp toward `omega` of strength `a` plus a sky of radiance `sky`:
    /// Ic = a·cos·V + π·sky (the unoccluded sky's irradiance on an upward face), V = 0 for
    /// the points the box shadows.
    #[test]
    fn shadowed_floor_gives_the_lamp_and_the_sky_their_own_strengths() {
        let gr = floor_with_box();
        let march = RealMarch::new([&gr], 1.5);
        // Light from the left (−x) at 45°: the box's top edge (x = −0.19 m, 20 cm up) shadows
        // the floor up to x ≈ 0; rows within 3 cm of that edge are left out.
        let omega = Vec3::new(-1.0, 0.0, 1.0).normalize();
        let (a, sky) = (2.0f32, 0.1f32);
        let t = irradiance_from_radiance(&basis(Vec3::Z));
        let rows: Vec<Row> = (0..40)
            .map(|i| Vec3::new(-0.2 + 0.015 * i as f32, 0.05, 0.0))
            .filter(|x| x.x.abs() > 0.03)
            .enumerate()
            .map(|(i, x)| {
                let shadowed = x.x < 0.0;
                let ic = a * omega.z * if shadowed { 0.0 } else { 1.0 } + PI * sky;
                Row {
                    sample: Sample {
                        cell: (i as u32, 0),
                        ic: [ic; CHANNELS],
                        weight: 1.0,
                    },
                    surface: Surface { x, n: Vec3::Z },
                    t,
                }
            })
            .collect();
        let eq = DirectEquations::of_rows(&rows, omega, &march, None);
        let fit = eq.fit(0).expect("a lit floor fits");
        assert!((fit.a - a as f64).abs() < 0.05, "{fit:?}");
        // The sky term's irradiance on an upward face is π·sky (the hemisphere's SH through T).
        assert!((fit.b[0] - sky as f64).abs() < 0.01, "{fit:?}");
        let d = eq.dominant(omega);
        assert!(
            (d.ambient_mean() - 0.5 * sky).abs() < 0.01,
            "{}",
            d.ambient_mean()
        );
        // Forgetting: half the history plus the same frame again keeps the same fit.
        let mut twice = eq.clone();
        twice.decay_and_add(0.5, &eq);
        assert!((twice.fit(0).unwrap().a - fit.a).abs() < 1e-9);
        assert!((twice.rows - 1.5 * rows.len() as f64).abs() < 1e-9);
    }

    #[test]
    fn no_lit_row_has_no_fit() {
        let gr = floor_with_box();
        let march = RealMarch::new([&gr], 1.5);
        let rows = [Row {
            sample: Sample {
                cell: (0, 0),
                ic: [0.3; CHANNELS],
                weight: 1.0,
            },
            surface: Surface {
                x: Vec3::new(0.1, 0.0, 0.0),
                n: Vec3::Z,
            },
            t: irradiance_from_radiance(&basis(Vec3::Z)),
        }];
        // The light from below the floor: cos = 0 for every row, no directional strength.
        let eq = DirectEquations::of_rows(&rows, Vec3::NEG_Z, &march, None);
        assert!(eq.fit(0).is_none());
        assert_eq!(eq.dominant(Vec3::NEG_Z).intensity, 0.0);
    }
}
