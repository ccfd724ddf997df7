// D‴, the clean-up pass (Section 4, eq 5): the twin of nodes/depth_filter/src/cleanup.rs
// (MedianCleanup::cleanup_d3: D″ → D‴), a plain median over the unsubsampled window. Runs after
// window.wgsl's helpers.

// MAX_SAMPLES (declared in front of this text from depth_filter/src/gpu/mod.rs): up to 9×9
// window samples (cleanup.k ≤ 8 on this backend; the paper's k = 2 is 3×3).

struct CleanupParams {
    width: u32,
    height: u32,
    // Samples per axis of Ωk(p): 2⌊k/2⌋ + 1.
    taps: u32,
    // 1: also fill the pixels D″ left missing (the paper's eq 5 everywhere).
    fill_missing: u32,
}

@group(0) @binding(0) var<uniform> params: CleanupParams;
@group(0) @binding(1) var<storage, read> offsets: array<i32>;
@group(0) @binding(2) var<storage, read> d2: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(8, 8)
fn cleanup_d3(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    out[id.y * params.width + id.x] = cleanup_pixel(id.x, id.y);
}

// D‴(p) = median{D″(q) : q ∈ Ωk(p), D″(q) valid} (eq 5), as bits; missing where D″(p) is
// missing (unless fill_missing) or the window has no valid sample.
fn cleanup_pixel(u: u32, v: u32) -> u32 {
    if params.fill_missing == 0u && !is_depth(d2[v * params.width + u]) {
        return MISSING;
    }
    var n = 0u;
    for (var a = 0u; a < params.taps; a++) {
        for (var b = 0u; b < params.taps; b++) {
            let s = window_sample(u, v, a, b);
            if s >= 0 && is_depth(d2[u32(s)]) {
                samples[n] = d2[u32(s)];
                n++;
            }
        }
    }
    if n == 0u {
        return MISSING;
    }
    return bitcast<u32>(median(n));
}
