// D″, the denoising pass (Section 4, eq 4): the twin of nodes/depth_filter/src/denoise.rs
// (JointBilateralMedian::denoise_d2: D′, Dc, Ic → D″), the joint bilateral median over the
// subsampled window with the depth guard. Runs after window.wgsl's helpers.

// MAX_SAMPLES (declared in front of this text from depth_filter/src/gpu/mod.rs): up to 9×9
// window samples (the paper's 5×5 subsampling uses 25).

struct DenoiseParams {
    width: u32,
    height: u32,
    // Samples per axis of the (subsampled) window.
    taps: u32,
    lambda_i: f32,
    // The depth guard's λD; used when depth_guard is 1.
    lambda_d: f32,
    depth_guard: u32,
    // 1: pixels missing in D′ stay missing (D′ ran with merge.trusted_fill; keeping_holes in
    // denoise.rs); 0: eq 4 votes them.
    keep_holes: u32,
}

@group(0) @binding(0) var<uniform> params: DenoiseParams;
@group(0) @binding(1) var<storage, read> offsets: array<i32>;
@group(0) @binding(2) var<storage, read> d1: array<f32>;
@group(0) @binding(3) var<storage, read> dc: array<f32>;
@group(0) @binding(4) var<storage, read> intensity: array<f32>;
@group(0) @binding(5) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(8, 8)
fn denoise_d2(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    out[id.y * params.width + id.x] = denoise_pixel(id.x, id.y);
}

// The guard's census of p's window (SurfaceCounts in denoise.rs): valid D′(q) on p's surface
// (within λD of Dc(p)) and on others, each counted in all and with p's intensity.
struct SurfaceCounts {
    own: u32,
    own_similar: u32,
    other: u32,
    other_similar: u32,
}

// Whether the guard keeps p on the surface of its measured depth: fC ≥ fO / 2 cross-multiplied,
// or no other surface (SurfaceCounts::keeps_own_surface).
fn keeps_own_surface(c: SurfaceCounts) -> bool {
    return c.other == 0u || 2u * c.own_similar * c.other >= c.other_similar * c.own;
}

// D″(p) = median{D′(q) : q ∈ ΩI(p)} (eq 4), as bits; with the guard, ΩD(p) = {q ∈ ΩI(p) :
// |D′(q) − Dc(p)| < λD} replaces ΩI(p) where keeps_own_surface. Missing where the support is empty.
fn denoise_pixel(u: u32, v: u32) -> u32 {
    let p = v * params.width + u;
    if params.keep_holes != 0u && !is_depth(d1[p]) {
        return MISSING;
    }
    let z_p = dc[p];
    let guard = params.depth_guard != 0u && is_depth(z_p);
    let i_p = intensity[p];
    var counts = SurfaceCounts(0u, 0u, 0u, 0u);
    var n = 0u;
    for (var a = 0u; a < params.taps; a++) {
        for (var b = 0u; b < params.taps; b++) {
            let s = window_sample(u, v, a, b);
            if s < 0 {
                continue;
            }
            let q = u32(s);
            let z_q = d1[q];
            if !is_depth(z_q) {
                continue;
            }
            let similar = abs(intensity[q] - i_p) < params.lambda_i;
            if similar {
                samples[n] = z_q;
                n++;
            }
            if guard {
                let similar_count = select(0u, 1u, similar);
                if abs(z_q - z_p) < params.lambda_d {
                    counts.own++;
                    counts.own_similar += similar_count;
                } else {
                    counts.other++;
                    counts.other_similar += similar_count;
                }
            }
        }
    }
    if guard && keeps_own_surface(counts) {
        var kept = 0u;
        for (var i = 0u; i < n; i++) {
            let z_q = samples[i];
            if abs(z_q - z_p) < params.lambda_d {
                samples[kept] = z_q;
                kept++;
            }
        }
        n = kept;
    }
    if n == 0u {
        return MISSING;
    }
    return bitcast<u32>(median(n));
}
