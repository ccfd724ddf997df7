// D′, the merging pass (Section 4, eqs 1–3): the twin of nodes/depth_filter/src/merge.rs
// (DepthMerge::merge_d1 and merge_pixel, same rule, same order of arguments: Dc, Ic, Dv → D′).
// Runs after window.wgsl's helpers, in two dispatches: `merge_d1` decides every measured pixel
// at once (a few operations) and lists the holes; `merge_d1_holes` runs the window search of
// eqs 1–3 for the listed holes only. A hole costs up to 441 window reads (k = 20) against a few
// for a measured pixel, and holes are scattered (dropouts), so one dispatch over all pixels would
// keep nearly every SIMD group busy for its slowest lane.

// Declared in front of this text from their Rust definitions (depth_filter/src/gpu/mod.rs):
// MAX_SAMPLES, up to 31×31 window samples (merge.k ≤ 30 on this backend; the paper's k = 20 is
// 21×21), and merge.rs's MIN_SUPPORT and SIDE_SHARE.

struct MergeParams {
    width: u32,
    height: u32,
    // Samples per axis of Ωk(p): 2⌊k/2⌋ + 1.
    taps: u32,
    lambda_i: f32,
    lambda_d: f32,
    // 1: merge.trusted_fill (trusted_hole below); 0: eqs 1–3 as the paper has them.
    trusted_fill: u32,
}

@group(0) @binding(0) var<uniform> params: MergeParams;
@group(0) @binding(1) var<storage, read> offsets: array<i32>;
@group(0) @binding(2) var<storage, read> dc: array<f32>;
@group(0) @binding(3) var<storage, read> intensity: array<f32>;
@group(0) @binding(4) var<storage, read> dv: array<f32>;
@group(0) @binding(5) var<storage, read_write> out: array<u32>;
@group(0) @binding(6) var<storage, read_write> holes: HoleList;

// The pixels without a valid Dc(p), in no particular order (each is decided on its own, so the
// order does not change D′). `count` is zeroed before `merge_d1`.
struct HoleList {
    count: atomic<u32>,
    pixels: array<u32>,
}

// D′ of every pixel with a valid Dc(p); the others are listed for `merge_d1_holes`.
@compute @workgroup_size(8, 8)
fn merge_d1(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let p = id.y * params.width + id.x;
    if is_depth(dc[p]) {
        out[p] = merge_pixel(id.x, id.y);
    } else {
        holes.pixels[atomicAdd(&holes.count, 1u)] = p;
    }
}

// D′ of the listed holes: invocation i (row-major over the image's grid) takes hole i.
@compute @workgroup_size(8, 8)
fn merge_d1_holes(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.y * params.width + id.x;
    if id.x >= params.width || i >= atomicLoad(&holes.count) {
        return;
    }
    let p = holes.pixels[i];
    out[p] = merge_pixel(p % params.width, p / params.width);
}

// D′(p) for p = (u, v), as bits (merge.rs, merge_pixel):
// - Dc(p) valid and |Dc(p) − Dv(p)| < λD: Dv(p); valid but disagreeing, or Dv(p) missing: Dc(p).
// - Dc(p) missing: ΩI(p) (eq 1) = q of Ωk(p) with a valid Dc(q) and |Ic(p) − Ic(q)| < λI;
//   ΩD(p) ⊆ ΩI(p) (eq 2) those with a valid Dv(q) and |Dc(q) − Dv(q)| < λD. Dv(p) if valid and
//   ΩI is empty or 2|ΩD| > |ΩI|; else the median of Dc(q) over ΩI(p) (eq 3); missing if ΩI is
//   empty and Dv(p) missing.
fn merge_pixel(u: u32, v: u32) -> u32 {
    let p = v * params.width + u;
    let dc_p = dc[p];
    let dv_p = dv[p];
    let dv_valid = is_depth(dv_p);
    if is_depth(dc_p) {
        if dv_valid && abs(dc_p - dv_p) < params.lambda_d {
            return bitcast<u32>(dv_p);
        }
        return bitcast<u32>(dc_p);
    }
    if params.trusted_fill != 0u {
        return trusted_hole(u, v);
    }
    let i_p = intensity[p];
    var n = 0u;
    var agreeing = 0u;
    for (var a = 0u; a < params.taps; a++) {
        for (var b = 0u; b < params.taps; b++) {
            let s = window_sample(u, v, a, b);
            if s < 0 {
                continue;
            }
            let q = u32(s);
            let dc_q = dc[q];
            if is_depth(dc_q) && abs(intensity[q] - i_p) < params.lambda_i {
                samples[n] = dc_q;
                n++;
                let dv_q = dv[q];
                if is_depth(dv_q) && abs(dc_q - dv_q) < params.lambda_d {
                    agreeing++;
                }
            }
        }
    }
    if dv_valid && (n == 0u || 2u * agreeing > n) {
        return bitcast<u32>(dv_p);
    }
    if n == 0u {
        return MISSING;
    }
    return bitcast<u32>(median(n));
}

// A pixel set's size and how many of it lie left of, right of, above and below p (Spread in
// merge.rs).
struct Spread {
    n: u32,
    left: u32,
    right: u32,
    up: u32,
    down: u32,
}

fn spread_add(s: Spread, du: i32, dv: i32) -> Spread {
    return Spread(
        s.n + 1u,
        s.left + select(0u, 1u, du < 0),
        s.right + select(0u, 1u, du > 0),
        s.up + select(0u, 1u, dv < 0),
        s.down + select(0u, 1u, dv > 0),
    );
}

// Non-empty and at least 1/SIDE_SHARE of it on each of p's four sides (balanced in merge.rs).
fn balanced(s: Spread) -> bool {
    return s.n > 0u && s.left * SIDE_SHARE >= s.n && s.right * SIDE_SHARE >= s.n
        && s.up * SIDE_SHARE >= s.n && s.down * SIDE_SHARE >= s.n;
}

// samples[0, n) have no gap of λD or more between consecutive sorted values (one_surface in
// merge.rs): the reach from the nearest, extended by every depth less than λD beyond it. n > 0.
fn one_surface(n: u32) -> bool {
    var reach = samples[0];
    var far = samples[0];
    for (var i = 1u; i < n; i++) {
        reach = min(reach, samples[i]);
        far = max(far, samples[i]);
    }
    loop {
        var next = reach;
        for (var i = 0u; i < n; i++) {
            let z = samples[i];
            if z > next && z - reach < params.lambda_d {
                next = z;
            }
        }
        if next == reach {
            return reach == far;
        }
        reach = next;
    }
    return false;
}

// D′(p) of a hole p = (u, v) under merge.trusted_fill (DepthMerge::trusted_hole in merge.rs):
// missing with fewer than MIN_SUPPORT pixels in ΩI(p); where 2|ΩD| > |ΩI|, Dv(p) if valid and
// (the pixels of ΩI within λD of Dv(p) surround p, or no measured pixel of Ωk(p) is λD or more
// farther than Dv(p)), else missing; otherwise the median of ΩI if ΩI surrounds p and is one
// surface, else missing.
fn trusted_hole(u: u32, v: u32) -> u32 {
    let p = v * params.width + u;
    let dv_p = dv[p];
    let dv_valid = is_depth(dv_p);
    let i_p = intensity[p];
    var all = Spread(0u, 0u, 0u, 0u, 0u);
    var on_dv = Spread(0u, 0u, 0u, 0u, 0u);
    var agreeing = 0u;
    var farther = false;
    for (var a = 0u; a < params.taps; a++) {
        for (var b = 0u; b < params.taps; b++) {
            let s = window_sample(u, v, a, b);
            if s < 0 {
                continue;
            }
            let q = u32(s);
            let dc_q = dc[q];
            if !is_depth(dc_q) {
                continue;
            }
            if dv_valid && dc_q - dv_p >= params.lambda_d {
                farther = true;
            }
            if abs(intensity[q] - i_p) < params.lambda_i {
                let du = offsets[b];
                let dv_off = offsets[a];
                samples[all.n] = dc_q;
                all = spread_add(all, du, dv_off);
                if dv_valid && abs(dc_q - dv_p) < params.lambda_d {
                    on_dv = spread_add(on_dv, du, dv_off);
                }
                let dv_q = dv[q];
                if is_depth(dv_q) && abs(dc_q - dv_q) < params.lambda_d {
                    agreeing++;
                }
            }
        }
    }
    let n = all.n;
    if n < MIN_SUPPORT {
        return MISSING;
    }
    if 2u * agreeing > n {
        if dv_valid && (balanced(on_dv) || !farther) {
            return bitcast<u32>(dv_p);
        }
        return MISSING;
    }
    if !balanced(all) || !one_surface(n) {
        return MISSING;
    }
    return bitcast<u32>(median(n));
}
