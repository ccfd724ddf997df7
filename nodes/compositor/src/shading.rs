//! The shading buffers of differential rendering (Section 5.4): Rd = T·l on Gr (real) and
//! R′d = T′·l on G′ (real + virtual), with T the illumination stage's own transfer (eqs 6–8, the
//! same K/χ visibility against the same auxiliary buffers), and the indirect light R′i (eqs
//! 10–12, module [`crate::indirect`]) from the same samples as T′.
//!
//! On a real pixel Rd and R′d come from the same samples in one walk: R′d = Rd + (T′ − T)·l,
//! the difference made only by samples that meet a virtual object, so eq 13's T(R′d) − T(Rd) is
//! exactly 0 wherever the object has no influence, and both are computed only in the [`zone`]
//! where it can have one.
use crate::directional::{real_visibility_at, Casters, Cone, Sun};
use crate::field::{self, Smooth, NO_SURFACE};
use crate::indirect::Sources;
use crate::raster::REAL;
use arlight_core::sh::{ShCoeffs, COEFFS, Y00};
use arlight_core::{GBuffer, Image, LightEstimate};
use arlight_illumination::bounce::{pixel_noise, FarMarch};
use arlight_illumination::selection::linear_intensity;
use arlight_illumination::transfer::surface;
use arlight_illumination::{Occluders, RadianceTransfer, SampleVisit, TransferMode};
use glam::Vec3;
use rayon::prelude::*;
use std::f32::consts::PI;

/// Which light shaded a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightUsed {
    /// The estimate's l, with its dominant direction for the indirect light.
    Estimate,
    /// The estimate had confidence 0 (or was not finite): a constant ambient light as bright as
    /// the camera image's mean real intensity, no indirect light. The virtual objects still
    /// appear, with ambient occlusion and contact shadows but no directional shadow — a
    /// direction the fit did not trust would put it in the wrong place.
    Ambient,
}

/// The light a frame is shaded with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub sh: ShCoeffs,
    /// The light without the dominant one (the estimate's `ambient_sh_world`), which
    /// `shadows: directional` shades beside its explicit direct term.
    pub ambient: ShCoeffs,
    /// Unit direction toward the dominant light and its intensity I_D (no indirect light without).
    pub dominant: Option<(Vec3, f32)>,
    pub used: LightUsed,
}

impl Light {
    /// The estimate's light when it may be used, else the ambient fallback from `gr`'s colors.
    pub fn for_frame(estimate: &LightEstimate, gr: &GBuffer) -> Self {
        let trusted = estimate.confidence > 0.0
            && estimate.confidence.is_finite()
            && estimate.sh_world.iter().all(|c| c.is_finite());
        if trusted {
            let d = estimate.dominant_direction_world.try_normalize();
            let i = estimate.intensity;
            return Self {
                sh: estimate.sh_world,
                ambient: estimate.ambient_sh_world,
                dominant: d.filter(|_| i.is_finite() && i > 0.0).map(|d| (d, i)),
                used: LightUsed::Estimate,
            };
        }
        let (mut sum, mut n) = (0f64, 0usize);
        if let Some(color) = &gr.color {
            for (rgb, z) in color.as_slice().iter().zip(gr.depth.as_slice()) {
                if z.is_finite() {
                    sum += linear_intensity(*rgb)[0] as f64;
                    n += 1;
                }
            }
        }
        let mean = if n == 0 { 0.5 } else { (sum / n as f64) as f32 };
        let mut sh = [0.0; COEFFS];
        // An open surface's T has T₀ = π·Y₀₀ (the clamped cosine), so T·l = mean.
        sh[0] = mean / (PI * Y00);
        Self {
            sh,
            ambient: sh,
            dominant: None,
            used: LightUsed::Ambient,
        }
    }
}

#[inline]
fn dot(t: &ShCoeffs, l: &ShCoeffs) -> f32 {
    t.iter().zip(l).map(|(a, b)| a * b).sum()
}

/// Per-pixel class of `buffer` for the fast mode's joint upsampling: `labels` where given
/// (virtual objects), [`REAL`] on other surfaces, [`NO_SURFACE`] where there is none.
pub fn classes(buffer: &GBuffer, labels: Option<&Image<u16>>) -> Image<u16> {
    Image::par_from_fn(buffer.depth.width(), buffer.depth.height(), |u, v| {
        let (z, n) = (*buffer.depth.get(u, v), *buffer.normals.get(u, v));
        if !(z.is_finite() && z > 0.0 && n.is_finite()) {
            NO_SURFACE
        } else {
            labels.map_or(REAL, |l| *l.get(u, v))
        }
    })
}

/// The pixels whose shading a virtual object can change, as classes of G′ (module [`field`]):
/// every virtual pixel, and the real pixels within `reach` of an object's bounding sphere (its
/// occlusion and bounce light, whose samples reach no farther) or, with `cone`, whose rays
/// toward the light can meet one (its shadow). Every other real pixel is [`NO_SURFACE`]: there
/// R′d = Rd and eq 13 leaves the camera image as it is, so neither is computed.
///
/// With `directions` (the SSDO's ωj, in `full` with `shadows: directional`, where a sample is
/// blocked by a virtual object exactly when [`Casters::blocks`] says so), a pixel within reach
/// counts only if one of its samples above the surface can meet an object's bounding sphere
/// ([`Casters::may_block`]), or one of a pixel within two pixels' can: [`real_pixels`]' tent
/// mixes (T′ − T)·l and R′i over 3×3 neighbours, so a pixel next to an affected one may
/// change, and its own neighbours must keep their (zero) share of the tent. A pixel farther
/// from every affected one has R′d = Rd whatever its neighbours. In `fast` the grid's bicubic
/// taps reach two cells, and every pixel within reach stays.
pub fn zone(
    g_prime: &GBuffer,
    labels: &Image<u16>,
    casters: &Casters,
    reach: f32,
    cone: Option<&Cone>,
    directions: Option<&[Vec3]>,
) -> Image<u16> {
    const OUT: u8 = 0;
    const KEEP: u8 = 1;
    const UNAFFECTED: u8 = 2;
    const AFFECTED: u8 = 3;
    let world_from_view = g_prime.t_world_view.to_affine();
    let mut class = classes(g_prime, Some(labels));
    let state_of = |u: u32, v: u32, c: u16| {
        if c != REAL {
            return KEEP;
        }
        let Some(s) = surface(g_prime, &world_from_view, u, v) else {
            return KEEP;
        };
        let shadowed = cone
            .is_some_and(|cone| s.n.dot(cone.toward) > 0.0 && casters.may_shadow(s.x, s.n, cone));
        let near = casters.near(s.x, reach);
        if !(shadowed || near) {
            return OUT;
        }
        let affected = match directions {
            None => near,
            Some(dirs) => casters.may_block(s.x, s.n, dirs, reach),
        };
        match (affected, shadowed) {
            (true, _) => AFFECTED,
            (false, true) => KEEP,
            (false, false) => UNAFFECTED,
        }
    };
    if directions.is_none() {
        // No pixel is UNAFFECTED: one pass.
        class.par_update(|u, v, c| {
            if state_of(u, v, *c) == OUT {
                *c = NO_SURFACE;
            }
        });
        return class;
    }
    let state = Image::par_from_fn(class.width(), class.height(), |u, v| {
        state_of(u, v, *class.get(u, v))
    });
    class.par_update(|u, v, c| match *state.get(u, v) {
        OUT => *c = NO_SURFACE,
        UNAFFECTED => {
            let near_affected = (-2..=2i64).any(|dv| {
                (-2..=2i64)
                    .any(|du| state.get_checked(u as i64 + du, v as i64 + dv) == Some(&AFFECTED))
            });
            if !near_affected {
                *c = NO_SURFACE;
            }
        }
        _ => {}
    });
    class
}

/// `class` with the pixels of the other kind (virtual when `real`, real otherwise) removed.
pub fn only(class: &Image<u16>, real: bool) -> Image<u16> {
    class.par_map(|&c| {
        if c == NO_SURFACE || (c == REAL) == real {
            c
        } else {
            NO_SURFACE
        }
    })
}

/// Channels of [`real_pixels`]: T·l, then (T′ − T)·l and R′i, which are smoothed.
pub const REAL_CHANNELS: usize = 5;

/// On the real pixels of `class`: [T·l, (T′ − T)·l, R′i] from one walk over the samples. Each
/// sample is tested against the real buffers (K, Rd's own visibility) and against the virtual
/// objects. With `casters` (`shadows: directional`): a ray from x along ωj within the sample
/// radius ([`Casters::blocks`]), exact where the screen-space test darkens the surfaces behind
/// the object's silhouette, which its rays never meet; the ray takes away what the real scene
/// left open, K. Without (`shadows: sh`, the paper's SSDO): the sample point against the
/// virtual objects' buffers alone (`virtual_layers`, within the sample radius: K_v), which
/// take away K − min(K, K_v). The blocked part of the sample, lit by the virtual surface those
/// buffers show there, is the real pixel's bounce light from it (eq 14: only interaction with
/// virtual geometry). Where nothing virtual blocks a sample both differences are exactly 0.
/// Not clamped ([`finish`]).
#[allow(clippy::too_many_arguments)]
pub fn real_pixels(
    transfer: &RadianceTransfer,
    real: &Occluders,
    virtual_layers: &Occluders,
    casters: Option<&Casters>,
    g_prime: &GBuffer,
    class: &Image<u16>,
    mode: TransferMode,
    l: &ShCoeffs,
    sources: Option<&Sources>,
) -> Image<[f32; REAL_CHANNELS]> {
    let _span = tracing::info_span!("rd_real").entered();
    let world_from_view = g_prime.t_world_view.to_affine();
    let smooth = Smooth {
        depth: &g_prime.depth,
        channels: 1..REAL_CHANNELS,
    };
    field::evaluate_smoothed(mode, class, Some(smooth), |u, v, block| {
        let s = surface(g_prime, &world_from_view, u, v)?;
        let mut dt = [0.0f32; COEFFS];
        let mut ri = Vec3::ZERO;
        let reach = transfer.sample_radius();
        let t = transfer.transfer_t_visiting(real, s, block, |sample| {
            let (newly, occluder) = match casters {
                Some(c) if c.blocks(s.x, s.n, sample.omega, reach) => (sample.k, None),
                Some(_) => (0.0, None),
                None => {
                    let (k_v, occluder) = virtual_layers.occlusion(s.x, sample.y, sample.omega);
                    (sample.k - k_v.min(sample.k), occluder)
                }
            };
            if newly <= 0.0 {
                return;
            }
            for (d, y) in dt.iter_mut().zip(sample.weight) {
                *d -= newly * sample.cosine * y;
            }
            if let Some(src) = sources {
                let by_virtual = SampleVisit {
                    k: 1.0 - newly,
                    occluder: occluder
                        .or_else(|| virtual_layers.occlusion(s.x, sample.y, sample.omega).1),
                    ..*sample
                };
                ri += src.sample(s.x, s.n, &by_virtual, true);
            }
        });
        Some([dot(&t, l), dot(&dt, l), ri.x, ri.y, ri.z])
    })
}

/// On the virtual pixels of `class`: [T′·l, R′i] against G′ and the auxiliary buffers with the
/// virtual objects (`merged`), the bounce light from every source; smoothed over each object.
///
/// `sources`: those G′ shows, Gr's occluders with their sources, and Gr's far march. A sample
/// that G′ finds hidden behind a virtual surface is tested against Gr too: where a real surface
/// hides it there, that surface is its source — G′ cannot show the real surface behind the
/// object (the table under a virtual sphere, the brightest source of its shadowed half). A
/// sample nothing blocks within the sample radius is followed on through Gr ([`FarMarch`]):
/// where its direction meets a real surface, that surface is the direction's light instead of
/// l(ω) — its bounce (eq 10) is added and its share of T′ (eq 6's Y(ω)·cos·ΔΩ) taken away, as a
/// blocked sample's is.
pub fn virtual_pixels(
    transfer: &RadianceTransfer,
    merged: &Occluders,
    g_prime: &GBuffer,
    class: &Image<u16>,
    mode: TransferMode,
    l: &ShCoeffs,
    sources: Option<(&Sources, (&Occluders, &Sources), &FarMarch)>,
) -> Image<[f32; 4]> {
    let _span = tracing::info_span!("rd_virtual").entered();
    let world_from_view = g_prime.t_world_view.to_affine();
    let smooth = Smooth {
        depth: &g_prime.depth,
        channels: 0..4,
    };
    field::evaluate_smoothed(mode, class, Some(smooth), |u, v, block| {
        let s = surface(g_prime, &world_from_view, u, v)?;
        let mut ri = Vec3::ZERO;
        let t = match sources {
            Some((seen, (real, behind), far)) => {
                let noise = pixel_noise(u, v);
                let mut j = 0u32;
                let mut t_far = [0.0f32; COEFFS];
                let mut t = transfer.transfer_t_visiting(merged, s, block, |sample| {
                    j += 1;
                    if sample.k >= 1.0 {
                        let Some(occluder) = far.source(s, sample, (noise, j), &mut t_far) else {
                            return;
                        };
                        let by_real = SampleVisit {
                            k: 0.0,
                            occluder: Some(occluder),
                            ..*sample
                        };
                        ri += behind.sample(s.x, s.n, &by_real, false);
                        return;
                    }
                    let hidden_by_real =
                        sample
                            .occluder
                            .filter(|o| seen.is_virtual(o))
                            .and_then(|_| {
                                let (k, occluder) = real.occlusion(s.x, sample.y, sample.omega);
                                occluder.map(|o| SampleVisit {
                                    k,
                                    occluder: Some(o),
                                    ..*sample
                                })
                            });
                    ri += match &hidden_by_real {
                        Some(by_real) => behind.sample(s.x, s.n, by_real, false),
                        None => seen.sample(s.x, s.n, sample, false),
                    };
                });
                for (tz, fz) in t.iter_mut().zip(&t_far) {
                    *tz -= fz;
                }
                t
            }
            None => transfer.transfer_t(merged, s, block),
        };
        Some([dot(&t, l), ri.x, ri.y, ri.z])
    })
}

/// Pixels between the tone mapper's samples along each axis.
const TONE_STRIDE: u32 = 16;

/// Rd = T·l (+ the direct term) on a 16×16 pixel grid over Gr's surfaces: the samples of the
/// tone mapper's log-average (eq 13's "average intensity of each buffer"), the same in both modes
/// and without computing Rd over the whole frame where nothing changes (1200 samples at 640×480;
/// the log-average of a shading field that varies over tens of pixels needs no more).
/// Neighbouring samples take the four displacement sets in turn.
pub fn tone_samples(
    transfer: &RadianceTransfer,
    real: &Occluders,
    gr: &GBuffer,
    l: &ShCoeffs,
    sun: Option<&Sun>,
) -> Vec<f32> {
    let _span = tracing::info_span!("tone_samples").entered();
    let (w, h) = (gr.depth.width(), gr.depth.height());
    let (gw, gh) = (w.div_ceil(TONE_STRIDE), h.div_ceil(TONE_STRIDE));
    let world_from_view = gr.t_world_view.to_affine();
    let centre = TONE_STRIDE / 2;
    (0..gw * gh)
        .into_par_iter()
        .filter_map(|c| {
            let (i, j) = (c % gw, c / gw);
            let u = (i * TONE_STRIDE + centre).min(w - 1);
            let v = (j * TONE_STRIDE + centre).min(h - 1);
            let s = surface(gr, &world_from_view, u, v)?;
            let sh = dot(&transfer.transfer_t(real, s, (i, j)), l);
            let direct = sun.map_or(0.0, |sun| {
                let cos = s.n.dot(sun.cone.toward).max(0.0);
                sun.intensity * cos * real_visibility_at(sun, s.x, s.n, u, v)
            });
            Some((sh + direct).max(0.0))
        })
        .collect()
}

/// max(0, sh + direct) per pixel (`direct` absent: max(0, sh)); NaN stays NaN.
pub fn finish(sh: &Image<f32>, direct: Option<&Image<f32>>) -> Image<f32> {
    match direct {
        None => sh.par_map(|&r| if r.is_nan() { r } else { r.max(0.0) }),
        Some(d) => Image::par_from_fn(sh.width(), sh.height(), |u, v| {
            let (a, b) = (*sh.get(u, v), *d.get(u, v));
            if a.is_nan() {
                a
            } else {
                (a + if b.is_finite() { b } else { 0.0 }).max(0.0)
            }
        }),
    }
}
