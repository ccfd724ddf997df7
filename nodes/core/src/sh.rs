//! Real spherical harmonics, 4 bands (degrees 0..3, 16 coefficients), the basis in which the
//! paper stores radiance transfer Rd(x, z) and the light l(z) (Sections 5.1–5.2).
//!
//! Convention, fixed across the project, its messages and its ground-truth files:
//! orthonormal (∫ Y_lm² dω = 1), ordered (l, m) = (0,0), (1,−1), (1,0), (1,1), (2,−2) … (3,3),
//! no Condon–Shortley phase: Y₁,₋₁ = 0.488603·y, Y₁,₀ = 0.488603·z, Y₁,₁ = 0.488603·x. This is
//! the convention of `../shared/data/mitsuba/*/lights.json`, checked by a test below.
use glam::Vec3;

/// Number of bands the pipeline uses (the paper's 4 bands).
pub const BANDS: usize = 4;
/// Number of coefficients of [`BANDS`] bands.
pub const COEFFS: usize = BANDS * BANDS;

/// Coefficients of a function on the sphere in the basis above.
pub type ShCoeffs = [f32; COEFFS];

/// Index of (l, m) in the coefficient array.
pub const fn index(l: usize, m: isize) -> usize {
    l * l + (l as isize + m) as usize
}

/// Y₀₀ = 1/√(4π), the constant basis function.
pub const Y00: f32 = 0.282_094_8;

/// The 16 basis functions at a unit direction `d`.
#[inline]
pub fn basis(d: Vec3) -> ShCoeffs {
    let (x, y, z) = (d.x, d.y, d.z);
    let (x2, y2, z2) = (x * x, y * y, z * z);
    [
        Y00,
        0.488_602_5 * y,
        0.488_602_5 * z,
        0.488_602_5 * x,
        1.092_548_4 * x * y,
        1.092_548_4 * y * z,
        0.315_391_57 * (3.0 * z2 - 1.0),
        1.092_548_4 * x * z,
        0.546_274_2 * (x2 - y2),
        0.590_043_6 * y * (3.0 * x2 - y2),
        2.890_611_4 * x * y * z,
        0.457_045_8 * y * (5.0 * z2 - 1.0),
        0.373_176_33 * z * (5.0 * z2 - 3.0),
        0.457_045_8 * x * (5.0 * z2 - 1.0),
        1.445_305_7 * z * (x2 - y2),
        0.590_043_6 * x * (x2 - 3.0 * y2),
    ]
}

/// The function with coefficients `c` evaluated at unit direction `d`.
#[inline]
pub fn evaluate(c: &ShCoeffs, d: Vec3) -> f32 {
    basis(d).iter().zip(c).map(|(b, c)| b * c).sum()
}

/// Band of each coefficient index.
pub const fn band_of(i: usize) -> usize {
    match i {
        0 => 0,
        1..=3 => 1,
        4..=8 => 2,
        _ => 3,
    }
}

/// Zonal coefficients of the clamped cosine max(0, cos θ) convolved per band, Â_l = √(4π/(2l+1))·
/// (its band-l zonal coefficient): π, 2π/3, π/4, 0. Multiplying band l of a radiance SH by Â_l
/// gives the irradiance SH (Ramamoorthi & Hanrahan 2001); band 3 of a clamped cosine is zero,
/// which is why a diffuse surface cannot reveal band 3 of the light.
pub const CLAMPED_COSINE_BAND: [f32; BANDS] = [
    std::f32::consts::PI,
    2.0 * std::f32::consts::PI / 3.0,
    std::f32::consts::PI / 4.0,
    0.0,
];

/// Irradiance E(n) = ∫ L(ω) max(0, ω·n) dω of the radiance with SH `radiance`, as SH.
pub fn irradiance_from_radiance(radiance: &ShCoeffs) -> ShCoeffs {
    std::array::from_fn(|i| radiance[i] * CLAMPED_COSINE_BAND[band_of(i)])
}

/// `n` directions spread evenly over the unit sphere (spherical Fibonacci lattice), each standing
/// for 4π/n steradians. Deterministic, so quadrature in tests and ground truth is repeatable.
pub fn fibonacci_sphere(n: usize) -> Vec<Vec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32)
        })
        .collect()
}

/// Projects `f` onto the basis by quadrature over `n` Fibonacci directions.
pub fn project(f: impl Fn(Vec3) -> f32, n: usize) -> ShCoeffs {
    let mut acc = [0f64; COEFFS];
    for d in fibonacci_sphere(n) {
        let v = f(d) as f64;
        for (a, b) in acc.iter_mut().zip(basis(d)) {
            *a += v * b as f64;
        }
    }
    let w = 4.0 * std::f64::consts::PI / n as f64;
    std::array::from_fn(|i| (acc[i] * w) as f32)
}

/// The direction of pixel (u, v) of a `width × height` equirectangular image of the world sphere:
/// longitude φ = atan2(y, x) from −π at the left edge to π at the right, latitude from +z (up, the
/// top row) to −z (the bottom row), pixel centres at half-pixel offsets.
pub fn equirect_direction(u: u32, v: u32, width: u32, height: u32) -> Vec3 {
    let phi = ((u as f32 + 0.5) / width as f32 * 2.0 - 1.0) * std::f32::consts::PI;
    let theta = (v as f32 + 0.5) / height as f32 * std::f32::consts::PI;
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// The function with coefficients `c` as an equirectangular image (see [`equirect_direction`]):
/// how a person looks at an estimated environment light.
pub fn equirect(c: &ShCoeffs, width: u32, height: u32) -> crate::Image<f32> {
    crate::Image::from_fn(width, height, |u, v| {
        evaluate(c, equirect_direction(u, v, width, height))
    })
}

/// [`equirect`] as a picture for a person: radiance scaled so the brightest direction is white,
/// sRGB-encoded gray; negative SH ringing shows as black.
pub fn equirect_picture(c: &ShCoeffs, width: u32, height: u32) -> crate::ColorImage {
    let radiance = equirect(c, width, height);
    let peak = radiance
        .as_slice()
        .iter()
        .copied()
        .fold(0.0f32, f32::max)
        .max(1e-6);
    radiance.map(|&r| [crate::image::linear_to_srgb8((r / peak).clamp(0.0, 1.0)); 3])
}

/// The rgb SH of radiance in ARCore's ambient layout (`getEnvironmentalHdrAmbientSphericalHarmonics`):
/// bands 0..2, 9 coefficients interleaved r, g, b, in ARCore's basis, which carries the
/// Condon–Shortley phase that ours leaves out: its Y₁,₋₁, Y₁,₁, Y₂,₋₁, Y₂,₁ are −1 times ours, so
/// those coefficients change sign. An ARCore renderer multiplies coefficient k by its
/// `sphericalHarmonicFactors` (Y normalisation × Âₗ/π) and evaluates the polynomial basis
/// (1, y, z, x, xy, yz, 3z² − 1, xz, x² − y²): [`arcore_diffuse`], which gives E(n)/π, the
/// radiance an albedo-1 Lambertian surface sends back, with E the irradiance of this light.
pub fn to_arcore_rgb(r: &ShCoeffs, g: &ShCoeffs, b: &ShCoeffs) -> [f32; 27] {
    std::array::from_fn(|i| ARCORE_PHASE[i / 3] * [r, g, b][i % 3][i / 3])
}

/// The sign of each of the 9 coefficients in ARCore's basis against ours (module docs).
const ARCORE_PHASE: [f32; 9] = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0];

/// ARCore's shading of its 27 ambient coefficients at unit normal `n`, as its samples do it
/// (hello_ar: the coefficients times `sphericalHarmonicFactors`, then the polynomial basis of
/// `environmental_hdr.frag`): the diffuse radiance of an albedo-1 surface, per channel.
pub fn arcore_diffuse(coefficients: &[f32; 27], n: Vec3) -> [f32; 3] {
    const FACTORS: [f32; 9] = [
        0.282095, -0.325735, 0.325735, -0.325735, 0.273137, -0.273137, 0.078848, -0.273137,
        0.136569,
    ];
    let (x, y, z) = (n.x, n.y, n.z);
    let polynomial = [
        1.0,
        y,
        z,
        x,
        y * x,
        y * z,
        3.0 * z * z - 1.0,
        z * x,
        x * x - y * y,
    ];
    std::array::from_fn(|c| {
        (0..9)
            .map(|k| coefficients[3 * k + c] * FACTORS[k] * polynomial[k])
            .sum()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn basis_is_orthonormal() {
        let dirs = fibonacci_sphere(20_000);
        let w = 4.0 * std::f64::consts::PI / dirs.len() as f64;
        for i in 0..COEFFS {
            for j in 0..COEFFS {
                let s: f64 = dirs
                    .iter()
                    .map(|&d| (basis(d)[i] * basis(d)[j]) as f64)
                    .sum::<f64>()
                    * w;
                let expected = if i == j { 1.0 } else { 0.0 };
                assert_abs_diff_eq!(s, expected, epsilon = 2e-3);
            }
        }
    }

    #[test]
    fn index_ordering() {
        assert_eq!(index(0, 0), 0);
        assert_eq!(index(1, -1), 1);
        assert_eq!(index(1, 1), 3);
        assert_eq!(index(2, -2), 4);
        assert_eq!(index(3, 3), 15);
        // No Condon–Shortley phase: Y₁,₁ is +x.
        assert!(basis(Vec3::X)[index(1, 1)] > 0.0);
        assert!(basis(Vec3::Y)[index(1, -1)] > 0.0);
    }

    #[test]
    fn projection_reconstructs_a_band_limited_function() {
        let truth: ShCoeffs = std::array::from_fn(|i| ((i as f32) * 0.37).sin());
        let back = project(|d| evaluate(&truth, d), 50_000);
        for (a, b) in truth.iter().zip(&back) {
            assert_abs_diff_eq!(a, b, epsilon = 2e-3);
        }
    }

    #[test]
    fn irradiance_of_constant_radiance_is_pi() {
        let radiance = project(|_| 1.0, 10_000);
        let e = irradiance_from_radiance(&radiance);
        assert_abs_diff_eq!(evaluate(&e, Vec3::Z), std::f32::consts::PI, epsilon = 1e-3);
        // Against direct quadrature of the clamped cosine for a directional lobe.
        let lobe = |d: Vec3| (d.dot(Vec3::new(0.0, 0.6, 0.8)).max(0.0)).powi(2);
        let e = irradiance_from_radiance(&project(lobe, 40_000));
        let n = Vec3::new(0.0, 0.6, 0.8);
        let dirs = fibonacci_sphere(40_000);
        let direct: f32 = dirs
            .iter()
            .map(|&d| lobe(d) * d.dot(n).max(0.0))
            .sum::<f32>()
            * 4.0
            * std::f32::consts::PI
            / dirs.len() as f32;
        // Band-limited (4 bands) approximation of a sharp lobe: a few percent.
        assert_abs_diff_eq!(evaluate(&e, n), direct, epsilon = 0.03 * direct);
    }

    #[test]
    fn matches_mitsuba_light_sh_convention() {
        // lights.json of the Mitsuba sequence: a 0.5×0.5 m lamp of radiance 40 at 2 m toward
        // (−0.4545, −0.4545, 0.7660) plus a constant environment of 0.08. A small-lamp approximation
        // (solid angle A/d²) in our basis must reproduce its coefficients, signs and ordering.
        let truth: [f32; 16] = [
            0.978018, -0.54389, 0.916669, -0.54389, 0.54712, -0.922113, 0.581395, -0.922113, 0.0,
            -0.264475, 1.091847, -0.958979, -0.04495, -0.958979, 0.0, 0.264475,
        ];
        let dir = Vec3::new(-0.454519, -0.454519, 0.766044);
        let solid_angle = 0.25 / 4.0;
        let mut ours = basis(dir).map(|b| 40.0 * solid_angle * b);
        ours[0] += 0.08 * (4.0 * std::f32::consts::PI).sqrt();
        for (i, (a, b)) in truth.iter().zip(&ours).enumerate() {
            assert_abs_diff_eq!(*a, *b, epsilon = 0.06 * a.abs().max(0.1));
            assert!(
                a.signum() == b.signum() || a.abs() < 1e-3,
                "coefficient {i}"
            );
        }
    }

    #[test]
    fn equirect_peaks_toward_the_light() {
        let toward = Vec3::new(-0.454519, -0.454519, 0.766044);
        let c = project(|d| d.dot(toward).max(0.0).powi(4), 20_000);
        let img = equirect(&c, 64, 32);
        let (mut best, mut at) = (f32::MIN, (0, 0));
        for v in 0..32 {
            for u in 0..64 {
                if *img.get(u, v) > best {
                    (best, at) = (*img.get(u, v), (u, v));
                }
            }
        }
        let d = equirect_direction(at.0, at.1, 64, 32);
        assert!(d.dot(toward) > 0.99, "peak at {d}");
        assert!(
            equirect_direction(0, 0, 64, 32).z > 0.99,
            "top row looks up"
        );
    }

    #[test]
    fn arcore_layout_interleaves_rgb() {
        let r: ShCoeffs = std::array::from_fn(|i| i as f32);
        let g = r.map(|v| v + 100.0);
        let b = r.map(|v| v + 200.0);
        let a = to_arcore_rgb(&r, &g, &b);
        // Coefficient 1 (Y₁,₋₁) changes sign into ARCore's basis.
        assert_eq!(&a[..6], &[0.0, 100.0, 200.0, -1.0, -101.0, -201.0]);
        assert_eq!(a[26], 208.0);
    }

    /// ARCore's own shading of our ambient coefficients gives what ours gives: E(n)/π of the
    /// light's bands 0–2, for lights from several sides (a mirrored x or y shows here).
    #[test]
    fn arcore_shading_of_our_coefficients_is_our_irradiance_over_pi() {
        for (i, toward) in [Vec3::X, Vec3::Y, Vec3::new(0.3, -0.5, 0.8).normalize()]
            .into_iter()
            .enumerate()
        {
            let mut l = basis(toward).map(|c| 2.0 * c);
            l[0] += 0.4;
            let (r, g, b) = (l, l.map(|c| 0.5 * c), l.map(|c| 0.25 * c));
            let a = to_arcore_rgb(&r, &g, &b);
            let mut bands_0_2 = irradiance_from_radiance(&l);
            bands_0_2[9..].fill(0.0);
            for n in fibonacci_sphere(50) {
                let ours = evaluate(&bands_0_2, n) / std::f32::consts::PI;
                let theirs = arcore_diffuse(&a, n);
                for (c, scale) in [1.0, 0.5, 0.25].into_iter().enumerate() {
                    assert!(
                        (theirs[c] - scale * ours).abs() < 1e-4,
                        "light {i}, n {n}: {theirs:?} vs {ours}"
                    );
                }
            }
        }
    }
}
