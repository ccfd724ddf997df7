use super::*;

/// The summed-area counts equal a walk over the clipped window, borders included.
#[test]
fn measured_counts_match_the_window() {
    let (w, h, r) = (23u32, 17u32, 4usize);
    let dc = Image::from_fn(w, h, |u, v| {
        if (u * 7 + v * 13) % 5 < 2 {
            f32::NAN
        } else {
            1.0
        }
    });
    let counts = MeasuredCounts::new(&dc, r);
    let window = crate::window::Window::full(2 * r as u32);
    for v in 0..h {
        for u in 0..w {
            let mut n = 0;
            window.for_each(u, v, w, h, |q| n += u32::from(is_depth(dc.as_slice()[q])));
            assert_eq!(counts.around(u, v), n, "({u}, {v})");
        }
    }
}

const NAN: f32 = f32::NAN;

/// D′ with the trusted fill pixel by pixel, from the module docs' definition: one walk over the
/// clipped window Ωk(p) per hole, each pixel's side taken from its own offset.
fn trusted_reference(m: &DepthMerge, dc: &DepthImage, i: &Image<f32>, dv: &DepthImage) -> Vec<f32> {
    let (w, h) = (dc.width(), dc.height());
    let (dc_s, i_s, dv_s) = (dc.as_slice(), i.as_slice(), dv.as_slice());
    let mut out = Vec::new();
    for v in 0..h {
        for u in 0..w {
            let p = dc.index(u, v);
            let (dc_p, dv_p, i_p) = (dc_s[p], dv_s[p], i_s[p]);
            let dv_valid = is_depth(dv_p);
            if is_depth(dc_p) {
                let agrees = dv_valid && (dc_p - dv_p).abs() < m.lambda_d;
                out.push(if agrees { dv_p } else { dc_p });
                continue;
            }
            let (mut support, mut agreeing) = (Vec::new(), 0u32);
            let (mut all, mut on_dv, mut farther) = (Spread::default(), Spread::default(), false);
            let add = |s: &mut Spread, q: usize| {
                let (du, dv) = (
                    (q as u32 % w) as i32 - u as i32,
                    (q as u32 / w) as i32 - v as i32,
                );
                s.n += 1;
                s.sides[0] += i32::from(du < 0);
                s.sides[1] += i32::from(du > 0);
                s.sides[2] += i32::from(dv < 0);
                s.sides[3] += i32::from(dv > 0);
            };
            m.window.for_each(u, v, w, h, |q| {
                let dc_q = dc_s[q];
                if !is_depth(dc_q) {
                    return;
                }
                farther |= dv_valid && dc_q - dv_p >= m.lambda_d;
                if (i_s[q] - i_p).abs() < m.lambda_i {
                    support.push(dc_q);
                    add(&mut all, q);
                    if dv_valid && (dc_q - dv_p).abs() < m.lambda_d {
                        add(&mut on_dv, q);
                    }
                    agreeing += u32::from(is_depth(dv_s[q]) && (dc_q - dv_s[q]).abs() < m.lambda_d);
                }
            });
            out.push(if (all.n as u32) < MIN_SUPPORT {
                NAN
            } else if 2 * agreeing > all.n as u32 {
                if dv_valid && (balanced(on_dv) || !farther) {
                    dv_p
                } else {
                    NAN
                }
            } else if balanced(all) && one_surface(&support, m.lambda_d) {
                median(&mut support).unwrap()
            } else {
                NAN
            });
        }
    }
    out
}

#[test]
fn trusted_fill_computes_the_per_pixel_definition_bit_for_bit() {
    // 47×31 (k = 20 windows clipped on every side): a nearer box over a wall, a color edge off
    // the depth edge, noise, hole blobs and stripes, and a volume that agrees on the wall, lags
    // on the box (shifted) and is missing on the left.
    let (w, h) = (47, 31);
    let noise = |u: u32, v: u32| ((u * 7919 + v * 104_729) % 97) as f32 * 3e-4;
    let in_box = |u: u32, v: u32| (14..30).contains(&u) && (8..22).contains(&v);
    let dc = Image::from_fn(w, h, |u, v| match (u, v) {
        (u, v) if (u + 2 * v) % 11 == 0 || (20..24).contains(&u) && (12..15).contains(&v) => NAN,
        (3..=6, _) | (40..=41, 5..=25) => NAN,
        (u, v) if in_box(u, v) => 1.2 + noise(u, v),
        _ => 2.0 + 0.01 * u as f32 + noise(u, v),
    });
    let i = Image::from_fn(w, h, |u, v| {
        (if in_box(u + 1, v) { 60.0 } else { 120.0 }) + ((u * v) % 4) as f32
    });
    let dv = Image::from_fn(w, h, |u, v| match (u, v) {
        (0..=12, _) => NAN,
        (u, v) if in_box(u.wrapping_sub(3), v) => 1.2,
        _ => 2.0 + 0.01 * u as f32,
    });
    let m = DepthMerge::new(&MergeConfig::default());
    let mut out = Image::filled(1, 1, 0.0);
    m.merge_d1(&dc, &i, &dv, &mut out, &mut Scratch::new())
        .unwrap();
    let want = trusted_reference(&m, &dc, &i, &dv);
    for (k, (a, b)) in out.as_slice().iter().zip(&want).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "pixel {k}: {a} vs {b}");
    }
    // The scene reaches every outcome of a hole: Dv(p), the support's median, and missing.
    let holes: Vec<f32> = (0..want.len())
        .filter(|&k| !is_depth(dc.as_slice()[k]))
        .map(|k| want[k])
        .collect();
    let took_dv = (0..want.len())
        .filter(|&k| !is_depth(dc.as_slice()[k]) && want[k] == dv.as_slice()[k])
        .count();
    let filled = holes.iter().filter(|z| z.is_finite()).count();
    assert!(
        took_dv > 0 && filled > took_dv && filled < holes.len(),
        "{took_dv} {filled} {}",
        holes.len()
    );
}

/// Eqs 1–3 as the paper has them (`trusted_fill: false`).
fn merge(dc: &[f32], i: &[f32], dv: &[f32], w: u32, k: u32) -> Vec<f32> {
    merge_with(dc, i, dv, w, k, false)
}

fn merge_with(dc: &[f32], i: &[f32], dv: &[f32], w: u32, k: u32, trusted: bool) -> Vec<f32> {
    let h = dc.len() as u32 / w;
    let img = |d: &[f32]| Image::from_vec(w, h, d.to_vec()).unwrap();
    let m = DepthMerge::new(&MergeConfig {
        k,
        trusted_fill: trusted,
        ..MergeConfig::default()
    });
    let mut out = Image::filled(1, 1, 0.0);
    m.merge_d1(&img(dc), &img(i), &img(dv), &mut out, &mut Scratch::new())
        .unwrap();
    out.into_vec()
}

#[test]
fn valid_dc_takes_dv_when_they_agree_and_dc_when_the_scene_changed() {
    let out = merge(&[1.00, 1.00, 1.00], &[0.0; 3], &[1.04, 1.20, NAN], 3, 1);
    assert_eq!(out, vec![1.04, 1.00, 1.00]);
}

#[test]
fn hole_takes_dv_when_the_majority_of_the_support_agrees_with_the_volume() {
    // Row: 3 supports agree (|Dc − Dv| = 1 cm), 1 does not; centre pixel is a hole.
    let dc = [2.01, 2.01, NAN, 2.01, 1.50];
    let dv = [2.00, 2.00, 2.00, 2.00, 2.00];
    let out = merge(&dc, &[50.0; 5], &dv, 5, 4);
    assert_eq!(out[2], 2.00);
}

#[test]
fn hole_takes_the_median_of_the_support_when_the_volume_is_stale() {
    // The volume still has the background at 2 m; the sensor sees a paddle at ~1 m.
    let dc = [1.00, 1.02, NAN, 1.04, 1.06];
    let out = merge(&dc, &[50.0; 5], &[2.0; 5], 5, 4);
    // Even count: mean of the two middle values 1.02 and 1.04.
    assert!((out[2] - 1.03).abs() < 1e-6, "{}", out[2]);
}

#[test]
fn support_does_not_cross_an_intensity_edge() {
    // Left of the hole is dark (box at 1 m), right is bright (wall at 2 m).
    let dc = [1.0, 1.0, NAN, 2.0, 2.0];
    let i = [20.0, 20.0, 200.0, 200.0, 200.0];
    let out = merge(&dc, &i, &[NAN; 5], 5, 4);
    assert_eq!(out[2], 2.0);
    // λI is strict: a difference of exactly 7 is not similar.
    let out = merge(&[1.0, NAN], &[10.0, 17.0], &[NAN; 2], 2, 2);
    assert!(out[1].is_nan());
}

#[test]
fn hole_without_support_takes_dv_or_stays_missing() {
    let out = merge(&[NAN, NAN], &[0.0, 100.0], &[1.5, NAN], 2, 2);
    assert_eq!(out[0], 1.5);
    assert!(out[1].is_nan());
}

/// 15×9, k = 8 (radius 4), uniform intensity: a wall at 2 m in columns 0..=7 and a box at
/// 1 m in columns 8..=14, each sloping 1 mm per column; Dv = Dc, except at the hole `hole`,
/// where Dc is missing and Dv is `dv_at_hole`.
fn shadow_scene(dv_at_hole: f32, hole: (usize, usize)) -> (Vec<f32>, Vec<f32>) {
    let z = |u: usize| if u >= 8 { 1.0 } else { 2.0 } + 0.001 * u as f32;
    let mut dc: Vec<f32> = (0..W * 9).map(|q| z(q % W)).collect();
    let mut dv = dc.clone();
    dc[hole.1 * W + hole.0] = NAN;
    dv[hole.1 * W + hole.0] = dv_at_hole;
    (dc, dv)
}

const W: usize = 15;

/// D′ at (u, 4) of a `shadow_scene`-sized image.
fn at(dc: &[f32], dv: &[f32], u: usize, trusted: bool) -> f32 {
    merge_with(dc, &[50.0; W * 9], dv, W as u32, 8, trusted)[4 * W + u]
}

#[test]
fn trusted_fill_takes_dv_inside_a_surface_and_for_a_shadow_on_the_farther_one() {
    // Inside the wall, surrounded by it: Dv.
    let (dc, dv) = shadow_scene(2.003, (3, 4));
    assert_eq!(at(&dc, &dv, 3, true), 2.003);
    // Beside the box on the wall side (its projector shadow): Dv(p) is the wall, the
    // farther surface, so p cannot be in the shadow of what Dv(p) extends: Dv.
    let (dc, dv) = shadow_scene(2.007, (7, 4));
    assert_eq!(at(&dc, &dv, 7, true), 2.007);
}

#[test]
fn trusted_fill_refuses_a_volume_surface_bleeding_over_a_farther_one() {
    // p at the wall's edge, but Dv(p) has the box (1 m): the box's pixels lie on one side of
    // p and the wall beside p is farther than Dv(p): a silhouette bled over the shadow.
    let (dc, dv) = shadow_scene(1.007, (7, 4));
    assert!(at(&dc, &dv, 7, true).is_nan());
    // The paper takes Dv(p) (the majority of the support agrees with the volume).
    assert_eq!(at(&dc, &dv, 7, false), 1.007);
    // Dv(p) missing while the support agrees with the volume: the ray at p met none of the
    // surfaces the volume has around it. The paper takes the support's median.
    let (dc, dv) = shadow_scene(NAN, (7, 4));
    assert!(at(&dc, &dv, 7, true).is_nan());
    assert!(at(&dc, &dv, 7, false).is_finite());
}

#[test]
fn trusted_fill_takes_the_median_only_of_a_surrounding_single_surface() {
    let none = [NAN; W * 9];
    // No volume (stale or absent): the wall surrounds (3, 4): its median.
    let (dc, _) = shadow_scene(NAN, (3, 4));
    let z = at(&dc, &none, 3, true);
    assert!((z - 2.003).abs() < 0.002, "{z}");
    // At (7, 4) the support holds the wall and the box: a gap of 1 m, two surfaces.
    let (dc, _) = shadow_scene(NAN, (7, 4));
    assert!(at(&dc, &none, 7, true).is_nan());
    // One surface, but all on one side (a hole past the end of a measured strip): missing.
    let mut dc = vec![NAN; W * 9];
    for q in (0..W * 9).filter(|q| q % W < 3) {
        dc[q] = 2.0;
    }
    assert!(at(&dc, &none, 5, true).is_nan());
    assert_eq!(at(&dc, &none, 5, false), 2.0);
    // Too little support (fewer than MIN_SUPPORT similar pixels around p): missing.
    let mut dc = vec![NAN; W * 9];
    for q in [3 * W + 6, 3 * W + 8, 5 * W + 6, 5 * W + 8] {
        dc[q] = 2.0;
    }
    assert!(at(&dc, &none, 7, true).is_nan());
    assert_eq!(at(&dc, &none, 7, false), 2.0);
}

#[test]
fn one_surface_is_gap_free_not_narrow() {
    // A slope over 40 cm in 2 cm steps is one surface; a 6 cm gap (> λD) splits it.
    let slope: Vec<f32> = (0..20).rev().map(|i| 2.0 + 0.02 * i as f32).collect();
    assert!(one_surface(&slope, 0.05));
    assert!(!one_surface(&[1.0, 1.01, 1.07, 1.08], 0.05));
    assert!(one_surface(&[3.0], 0.05));
    assert!(!one_surface(&[], 0.05));
}

#[test]
fn garbage_depths_are_missing_not_propagated() {
    let dc = [f32::INFINITY, -1.0, 0.0];
    let out = merge(&dc, &[0.0; 3], &[NAN, f32::NEG_INFINITY, NAN], 3, 2);
    assert!(out.iter().all(|z| z.is_nan()), "{out:?}");
}

#[test]
fn mismatched_sizes_are_an_error_naming_both() {
    let m = DepthMerge::new(&MergeConfig::default());
    let err = m
        .merge_d1(
            &Image::filled(4, 3, 1.0),
            &Image::filled(4, 3, 0.0),
            &Image::filled(2, 3, 1.0),
            &mut Image::filled(4, 3, 0.0),
            &mut Scratch::new(),
        )
        .unwrap_err();
    assert_eq!(
        err.to_string().split(':').next(),
        Some("Dv is 2x3 but Dc is 4x3")
    );
}
