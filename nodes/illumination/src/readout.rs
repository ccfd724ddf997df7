//! Dominant-light readouts from the fitted light l (Section 5.2's T·l = Ic).
//!
//! - `band1`, the paper's: LD is the direction of l's second to fourth SH coefficients (the
//!   band-1 vector, Section 5.3). A single view of a diffuse scene constrains bands 2–3 poorly
//!   (the clamped cosine has no band-3 energy, module [`crate::solve`]), and the energy it
//!   cannot separate aliases into band 1, so this direction can be far from the lamp.
//! - `directional_ambient` (ours, the default): one directional light of strength a toward ω
//!   plus ambient light (sky and ground hemispheres, [`ambient_terms`]) fitted through the same
//!   transfer, visibility included: Ic(x) ≈ T(x)·(a·Y(ω) + Σk bk·Hk), the best ω by residual.
//!   With a direction and three strengths instead of 16 free coefficients, the bands the view
//!   cannot separate have nothing to alias into. Its least squares needs only the normal
//!   equations (TᵀT, TᵀIc), so each candidate direction costs O(16²), not O(M).
//!
//! Both report the strength a of the directional + ambient fit along their direction. The two
//! are compared by `arlight eval --suite default` (docs/results.md).
use crate::solve::NormalEquations;
use arlight_core::sh::{basis, ShCoeffs, COEFFS};
use glam::Vec3;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Which dominant-direction readout the estimate reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Readout {
    /// The paper's: the direction of the band-1 coefficients.
    Band1,
    /// The best directional + ambient model through the transfer.
    #[default]
    DirectionalAmbient,
}

/// SH of the indicator of the upper hemisphere z > 0: zonal, l₀ = √π, l₁₀ = √(3π)/2,
/// l₂₀ = 0, l₃₀ = −√(7π)/8.
const SKY: ShCoeffs = {
    let mut c = [0.0; COEFFS];
    c[0] = 1.772_453_8;
    c[2] = 1.534_990_1;
    c[12] = -0.586_176_8;
    c
};

/// The SH at radiance 1 of the ambient terms of the directional + ambient model: separate
/// constant radiances over the upper (sky) and lower (ground) hemisphere of the world (z up). The
/// floor's bounce light comes from below with its own strength, which a single constant over the
/// sphere cannot express and which otherwise drags the directional light down.
pub fn ambient_terms() -> [ShCoeffs; 2] {
    let ground = std::array::from_fn(|i| if i == 0 { SKY[0] } else { -SKY[i] });
    [SKY, ground]
}

/// A dominant light: unit direction toward it (world) and its strength a (the SH of the light
/// is a·Y(ω): radiance × solid angle, times albedo — module [`crate::solve`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dominant {
    pub direction: Vec3,
    pub intensity: f32,
    /// The strength of the same direction fitted to r, g and b separately: the light's colour
    /// (a white lamp on coloured surfaces stays white, as the albedo is in every channel's l).
    pub intensity_rgb: [f32; 3],
    /// The same fit's ambient light Σk bk·Hk as SH: the light without the dominant one, which a
    /// renderer that shades the dominant light explicitly (with shadows) adds beside it.
    pub ambient: ShCoeffs,
}

impl Dominant {
    /// Mean radiance of the ambient light over the sphere.
    pub fn ambient_mean(&self) -> f32 {
        self.ambient[0] / AMBIENT_L0 as f32
    }
}

/// The directional + ambient model through the normal equations: Ic ≈ T·(a·Y(ω) + Σk bk·Hk)
/// with a > 0, bk ≥ 0 (non-negative least squares by enumerating the ambient terms' active
/// sets, at most 4 tiny solves).
#[derive(Debug, Clone)]
pub struct DirectionalAmbientFit<'a> {
    eq: &'a NormalEquations,
    /// Hk and TᵀT·Hk.
    ambient: Vec<([f64; COEFFS], [f64; COEFFS])>,
}

/// One fitted model: strength a, ambient radiances bk, sum of squared residuals.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFit {
    pub a: f64,
    pub b: Vec<f64>,
    pub sse: f64,
}

impl<'a> DirectionalAmbientFit<'a> {
    pub fn new(eq: &'a NormalEquations) -> Self {
        let ambient = ambient_terms()
            .into_iter()
            .map(|h| {
                let h = h.map(f64::from);
                (h, gram_times(eq, &h))
            })
            .collect();
        Self { eq, ambient }
    }

    /// The best non-negative fit with the directional term toward `omega`; `None` when no
    /// positive directional term fits.
    ///
    /// Columns: the directional D = T·Y(ω) and each ambient T·Hk; the k×k Gram matrix of the
    /// columns and their products with Ic come from the normal equations alone.
    pub fn fit(&self, omega: Vec3) -> Option<ModelFit> {
        self.fit_channel(omega, 0)
    }

    /// [`Self::fit`] against channel `c` of Ic ([`crate::solve::CHANNELS`] order: luminance,
    /// then r, g, b): the same columns, that channel's right-hand side.
    pub fn fit_channel(&self, omega: Vec3, c: usize) -> Option<ModelFit> {
        let y = basis(omega).map(f64::from);
        let gy = gram_times(self.eq, &y);
        let k = 1 + self.ambient.len();
        let mut gram = DMatrix::zeros(k, k);
        let mut rhs = DVector::zeros(k);
        gram[(0, 0)] = dot(&y, &gy);
        rhs[0] = dot(&self.eq.rhs[c], &y);
        for (i, (h, gh)) in self.ambient.iter().enumerate() {
            gram[(0, i + 1)] = dot(h, &gy);
            rhs[i + 1] = dot(&self.eq.rhs[c], h);
            for (j, (h2, _)) in self.ambient.iter().enumerate() {
                gram[(i + 1, j + 1)] = dot(h2, gh);
            }
        }
        for i in 1..k {
            gram[(i, 0)] = gram[(0, i)];
        }
        nonnegative_fit(&gram, &rhs, self.eq.sq[c])
    }

    /// The best model over `candidates`, refined locally.
    pub fn best(&self, candidates: &[Vec3]) -> Option<Dominant> {
        let direction = search(candidates, |d| self.fit(d).map(|f| -f.sse))?;
        self.dominant(direction)
    }

    /// The fit along `direction` as a [`Dominant`] (strength 0 when none fits).
    pub fn dominant(&self, direction: Vec3) -> Option<Dominant> {
        Some(Dominant::from_fits(
            direction,
            self.fit(direction),
            std::array::from_fn(|c| self.fit_channel(direction, c + 1)),
        ))
    }
}

impl Dominant {
    /// The dominant light toward `direction` from the fits of one model: `luminance` gives the
    /// strength and the ambient SH, `rgb` the strength per channel (0 where a channel has no fit).
    pub fn from_fits(
        direction: Vec3,
        luminance: Option<ModelFit>,
        rgb: [Option<ModelFit>; 3],
    ) -> Self {
        let (a, ambient) = luminance.map_or((0.0, [0.0; COEFFS]), |f| {
            let terms = ambient_terms();
            let sh = std::array::from_fn(|i| {
                let c: f64 = terms.iter().zip(&f.b).map(|(h, b)| b * h[i] as f64).sum();
                c as f32
            });
            (f.a, sh)
        });
        Dominant {
            direction,
            intensity: a as f32,
            intensity_rgb: rgb.map(|f| f.map_or(0.0, |f| f.a as f32)),
            ambient,
        }
    }
}

/// Non-negative least squares of a small model, min ‖A·x − Ic‖², from its Gram matrix AᵀA,
/// AᵀIc and IcᵀIc: column 0 is the directional light (x₀ > 0), the others ambient terms (xᵢ ≥ 0).
/// The active sets of the ambient terms are enumerated (2^(k−1) tiny Cholesky solves, k ≤ 3)
/// and the feasible one with the least residual wins; `None` when none is feasible.
pub fn nonnegative_fit(gram: &DMatrix<f64>, rhs: &DVector<f64>, sq: f64) -> Option<ModelFit> {
    let k = rhs.len();
    (0..1usize << (k - 1))
        .filter_map(|mask| {
            let active: Vec<usize> = std::iter::once(0)
                .chain((1..k).filter(|i| mask >> (i - 1) & 1 == 1))
                .collect();
            let n = active.len();
            let a = DMatrix::from_fn(n, n, |r, c| gram[(active[r], active[c])]);
            let r = DVector::from_fn(n, |i, _| rhs[active[i]]);
            let x = a.clone().cholesky()?.solve(&r);
            if x.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || x[0] <= 0.0 {
                return None;
            }
            let sse = (sq - 2.0 * x.dot(&r) + x.dot(&(&a * &x))).max(0.0);
            let mut b = vec![0.0; k - 1];
            for (i, &col) in active.iter().enumerate().skip(1) {
                b[col - 1] = x[i];
            }
            Some(ModelFit { a: x[0], b, sse })
        })
        .min_by(|p, q| p.sse.total_cmp(&q.sse))
}

fn gram_times(eq: &NormalEquations, v: &[f64; COEFFS]) -> [f64; COEFFS] {
    std::array::from_fn(|i| dot(&eq.gram[i], v))
}

fn dot(a: &[f64; COEFFS], b: &[f64; COEFFS]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// √(4π): SH coefficient l₀ of a constant radiance of 1.
const AMBIENT_L0: f64 = 3.544_907_701_811_032;

/// The paper's readout: (l₁,₁, l₁,₋₁, l₁,₀) = (x, y, z) up to a positive factor.
pub fn band1_direction(l: &ShCoeffs) -> Option<Vec3> {
    Vec3::new(l[3], l[1], l[2]).try_normalize()
}

/// The dominant light by `readout`; its strength from the directional + ambient fit along the
/// chosen direction (0 when none fits), so intensities compare across readouts.
pub fn dominant(
    readout: Readout,
    eq: &NormalEquations,
    l: &ShCoeffs,
    candidates: &[Vec3],
) -> Option<Dominant> {
    let model = DirectionalAmbientFit::new(eq);
    match readout {
        Readout::Band1 => model.dominant(band1_direction(l)?),
        Readout::DirectionalAmbient => model.best(candidates),
    }
}

/// argmax of `score` over `candidates`, then a pattern search around it with halving steps from
/// the candidates' spacing down to 0.05°.
fn search(candidates: &[Vec3], score: impl Fn(Vec3) -> Option<f64>) -> Option<Vec3> {
    let (mut best, mut best_score) = candidates
        .iter()
        .filter_map(|&d| score(d).filter(|s| s.is_finite()).map(|s| (d, s)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let mut step = (4.0 * std::f32::consts::PI / candidates.len() as f32).sqrt();
    while step > 0.05f32.to_radians() {
        let (e1, e2) = best.any_orthonormal_pair();
        let moves = [e1, -e1, e2, -e2, e1 + e2, e1 - e2, -e1 + e2, -e1 - e2];
        let improved = moves
            .iter()
            .filter_map(|&m| {
                let d = (best + m * step).normalize();
                score(d)
                    .filter(|s| s.is_finite() && *s > best_score)
                    .map(|s| (d, s))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match improved {
            Some((d, s)) => (best, best_score) = (d, s),
            None => step *= 0.5,
        }
    }
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::sh::{fibonacci_sphere, irradiance_from_radiance};

    fn angle(a: Vec3, b: Vec3) -> f32 {
        a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// Unoccluded rows over all normals lit by a·Y(ω) + ambient.
    fn equations(light: Vec3, a: f32, ambient: f32) -> NormalEquations {
        let mut l = basis(light).map(|y| a * y);
        l[0] += ambient * AMBIENT_L0 as f32;
        let mut eq = NormalEquations::default();
        for n in fibonacci_sphere(400) {
            let t = irradiance_from_radiance(&basis(n));
            let ic: f32 = t.iter().zip(&l).map(|(a, b)| a * b).sum();
            eq.add_row(&t, [ic; 4]);
        }
        eq
    }

    #[test]
    fn all_readouts_find_a_directional_light_seen_from_all_sides() {
        let light = Vec3::new(-0.45, -0.45, 0.77).normalize();
        let eq = equations(light, 2.0, 0.1);
        let l = eq.solve(1e-6).unwrap().l[0];
        let candidates = fibonacci_sphere(1024);
        assert!(angle(band1_direction(&l).unwrap(), light) < 1.0);
        let d = dominant(Readout::DirectionalAmbient, &eq, &l, &candidates).unwrap();
        assert!(
            angle(d.direction, light) < 0.2,
            "{}",
            angle(d.direction, light)
        );
        assert!((d.intensity - 2.0).abs() < 0.01, "{}", d.intensity);
        assert!(
            (d.ambient_mean() - 0.1).abs() < 0.01,
            "{}",
            d.ambient_mean()
        );
    }

    /// A warm lamp (r 2.0, g 1.5, b 1.0) over a grey ambient: each channel's fit along the
    /// direction recovers that channel's strength.
    #[test]
    fn the_lamp_colour_is_fitted_per_channel() {
        let light = Vec3::new(0.2, -0.6, 0.77).normalize();
        let rgb = [2.0f32, 1.5, 1.0];
        let mut eq = NormalEquations::default();
        for n in fibonacci_sphere(400) {
            let t = irradiance_from_radiance(&basis(n));
            let channel = |a: f32| {
                let mut l = basis(light).map(|y| a * y);
                l[0] += 0.1 * AMBIENT_L0 as f32;
                t.iter().zip(&l).map(|(x, y)| x * y).sum::<f32>()
            };
            let [r, g, b] = rgb.map(channel);
            eq.add_row(&t, [0.2126 * r + 0.7152 * g + 0.0722 * b, r, g, b]);
        }
        let d = DirectionalAmbientFit::new(&eq).dominant(light).unwrap();
        for (got, want) in d.intensity_rgb.iter().zip(rgb) {
            assert!((got - want).abs() < 0.01 * want, "{:?}", d.intensity_rgb);
        }
        let luminance = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
        assert!(
            (d.intensity - luminance).abs() < 0.01 * luminance,
            "{}",
            d.intensity
        );
    }

    #[test]
    fn ground_light_is_told_apart_from_the_lamp() {
        // Lamp plus a bright ground (bounce) hemisphere: sky + ground recovers the lamp exactly.
        let light = Vec3::new(0.3, -0.5, 0.8).normalize();
        let mut eq = NormalEquations::default();
        let mut l = basis(light).map(|y| 2.0 * y);
        for (li, g) in l.iter_mut().zip(ambient_terms()[1]) {
            *li += 0.3 * g;
        }
        for n in fibonacci_sphere(400) {
            let t = irradiance_from_radiance(&basis(n));
            let ic: f32 = t.iter().zip(&l).map(|(a, b)| a * b).sum();
            eq.add_row(&t, [ic; 4]);
        }
        let fit = DirectionalAmbientFit::new(&eq);
        let d = fit.best(&fibonacci_sphere(1024)).unwrap();
        assert!(
            angle(d.direction, light) < 0.5,
            "{}",
            angle(d.direction, light)
        );
        let f = fit.fit(light).unwrap();
        assert!(
            (f.b[0]).abs() < 0.01 && (f.b[1] - 0.3).abs() < 0.01,
            "{f:?}"
        );
    }

    #[test]
    fn no_light_gives_no_direction() {
        let eq = equations(Vec3::Z, 0.0, 0.0);
        let fit = DirectionalAmbientFit::new(&eq);
        assert!(fit.best(&fibonacci_sphere(64)).is_none());
        assert!(band1_direction(&[0.0; COEFFS]).is_none());
        let empty = NormalEquations::default();
        let fit = DirectionalAmbientFit::new(&empty);
        assert!(fit.best(&fibonacci_sphere(64)).is_none());
    }
}
