// The window Ωk(p) and the median shared by D′, D″ and D‴ (Section 4, eqs 1–5): the twin of
// nodes/depth_filter/src/window.rs and median.rs. Prepended to each pass's source, which declares
// MAX_SAMPLES (its private sample array's size) and `params` with width, height and taps.

// The window's support samples of one invocation; [0, n) are in use.
var<private> samples: array<f32, MAX_SAMPLES>;

// A depth the passes treat as a measurement: finite and in front of the camera (is_depth in
// window.rs). Decided on the bits, so NaN, ±∞, ±0 and negative depths are "missing" whatever the
// shader compiler assumes about NaN: positive finite floats are exactly the bit patterns
// 0x00000001 ..= 0x7f7fffff.
fn is_depth(z: f32) -> bool {
    return bitcast<u32>(z) - 1u < 0x7f7fffffu;
}

// What the passes write for "no depth": the bits of Rust's f32::NAN (outputs are u32 views).
const MISSING: u32 = 0x7fc00000u;

// The row-major index of the window sample (a, b) around (u, v) — offsets[a] rows, offsets[b]
// columns away — or -1 outside the image (the window is clipped at the borders; Window::for_each).
fn window_sample(u: u32, v: u32, a: u32, b: u32) -> i32 {
    let y = i32(v) + offsets[a];
    let x = i32(u) + offsets[b];
    if y < 0 || y >= i32(params.height) || x < 0 || x >= i32(params.width) {
        return -1;
    }
    return y * i32(params.width) + x;
}

// The median of samples[0, n) (median.rs): the middle value for an odd count, the mean of the
// two middle values for an even one; reorders the samples. n ≤ SMALL: insertion sort; larger:
// a three-way quickselect of the upper middle, the lower middle the largest value left of it.
// Both select the same two values as the CPU, so the result is bit-identical. n > 0.
const SMALL: u32 = 32u;

fn median(n: u32) -> f32 {
    let half = n / 2u;
    var lower: f32;
    var upper: f32;
    if n <= SMALL {
        insertion_sort(n);
        lower = samples[(n - 1u) / 2u];
        upper = samples[half];
    } else {
        upper = select_nth(n, half);
        lower = upper;
        if n % 2u == 0u {
            lower = samples[0];
            for (var i = 1u; i < half; i++) {
                lower = max(lower, samples[i]);
            }
        }
    }
    return 0.5 * (lower + upper);
}

fn insertion_sort(n: u32) {
    for (var i = 1u; i < n; i++) {
        let x = samples[i];
        var j = i;
        while j > 0u && samples[j - 1u] > x {
            samples[j] = samples[j - 1u];
            j--;
        }
        samples[j] = x;
    }
}

fn swap_samples(i: i32, j: i32) {
    let t = samples[i];
    samples[i] = samples[j];
    samples[j] = t;
}

// The k-th smallest of samples[0, n), leaving every sample left of position k no larger than it
// (Dijkstra's three-way partition around the middle sample, repeated on the side holding k).
fn select_nth(n: u32, k: u32) -> f32 {
    let kth = i32(k);
    var lo = 0;
    var hi = i32(n) - 1;
    while lo < hi {
        let pivot = samples[(lo + hi) / 2];
        var lt = lo;
        var i = lo;
        var gt = hi;
        // [lo, lt) < pivot, [lt, i) = pivot, (gt, hi] > pivot.
        while i <= gt {
            let x = samples[i];
            if x < pivot {
                swap_samples(lt, i);
                lt++;
                i++;
            } else if x > pivot {
                swap_samples(i, gt);
                gt--;
            } else {
                i++;
            }
        }
        if kth < lt {
            hi = lt - 1;
        } else if kth > gt {
            lo = gt + 1;
        } else {
            return pivot;
        }
    }
    return samples[kth];
}
