// Radiance transfer T(x) (paper Section 5.1, eqs 6–8): the twin of
// nodes/illumination/src/transfer.rs (`RadianceTransfer::transfer_t`, `surface`, and
// `TransferMode::grid_pixel`), nodes/illumination/src/visibility.rs (`k_eq8`,
// `OcclusionView::occluder`, `Occluders::k`) and nodes/core/src/sh.rs (`basis`,
// `irradiance_from_radiance`). Same function names, same argument order, same operation order.
//
// One invocation per transfer grid cell: the cell's Gr pixel gives the surface x, n (world frame);
// T(x) = ∫ max(0, ω·n) Y dω − Σj (1 − K(x, ωj))·max(0, ωj·n)·Y(ωj)·4π/N, the first term exact
// (Â_b·Y(n)), the sum over the N directions ωj with sample points yj = x + r·fj·ωj (fj the
// per-2×2-block displacement fraction) tested against every view (Gr, then the auxiliary
// buffers): K = min over views of eq 8 (or 0 in binary mode), 1 where no view sees an occluder.
//
// `transfer_image` covers the whole grid (missing surfaces get `params.missing`, NaN);
// `transfer_at` the `params.listed` cells of `cells` (missing: 0), for the light fit's samples.

// Declared in front of this text from their Rust definitions (illumination/src/gpu/mod.rs):
// PERSPECTIVE, View.projection of a perspective buffer; MAX_VIEWS, the views one dispatch can
// test (Gr and up to 7 auxiliary buffers): a uniform array, read alike by every invocation (as
// ωj and the fractions, below); MAX_DIRECTIONS, the largest N (transfer.n_directions ≤
// 4096): omega and offsets fill 64 KiB uniforms; BINARY, TransferParams.visibility of
// VisibilityMode::Binary (Continuous, eq 8, is 0).

struct TransferParams {
    // Gr's depth image (view 0).
    width: u32,
    height: u32,
    // TransferMode::grid_size and stride.
    grid_width: u32,
    grid_height: u32,
    stride: u32,
    // N of the sampling pattern.
    directions: u32,
    // Views in `views` (Gr first).
    views: u32,
    visibility: u32,
    sample_radius: f32,
    bias: f32,
    // χ of eq 9.
    chi: f32,
    // Cells listed in `cells` (transfer_at).
    listed: u32,
    // Bits of the value a cell without a surface gets (NaN for the image, 0 for listed cells).
    missing: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// One G-buffer of `Occluders`: its poses as glam's Affine3A (three axis columns and the
// translation, each in .xyz), its projection and where its depth image lies in `depth`.
struct View {
    view_from_world: array<vec4<f32>, 4>,
    world_from_view: array<vec4<f32>, 4>,
    // PERSPECTIVE (0) or orthographic (1).
    projection: u32,
    // Size of the view's depth image.
    width: u32,
    height: u32,
    // Index of its pixel (0, 0) in `depth`.
    offset: u32,
    // Perspective: (fx, fy); orthographic: pixels_per_metre.
    scale: vec2<f32>,
    // (cx, cy).
    centre: vec2<f32>,
}

@group(0) @binding(0) var<uniform> params: TransferParams;
@group(0) @binding(1) var<uniform> views: array<View, MAX_VIEWS>;
// Every view's depth along its axis (metres, NaN = no surface), row-major, one after another.
@group(0) @binding(2) var<storage, read> depth: array<f32>;
// Gr's normals in its view frame, x y z per pixel.
@group(0) @binding(3) var<storage, read> normals: array<f32>;
// SamplingPattern::omega in .xyz (uniform: every invocation reads direction j at step j).
@group(0) @binding(4) var<uniform> omega: array<vec4<f32>, MAX_DIRECTIONS>;
// SamplingPattern::weights, 16 per direction (four vec4; 256 KiB at N = 4096, too much for a
// uniform).
@group(0) @binding(5) var<storage, read> weights: array<vec4<f32>>;
// SamplingPattern::offsets of direction j in lane (u mod 2) + 2·(v mod 2) of offsets[j].
@group(0) @binding(6) var<uniform> offsets: array<vec4<f32>, MAX_DIRECTIONS>;
// transfer_at: (i, j) of each listed cell.
@group(0) @binding(7) var<storage, read> cells: array<vec2<u32>>;
// 16 coefficients per cell (four vec4).
@group(0) @binding(8) var<storage, read_write> out: array<vec4<f32>>;

// Finiteness on the bits, whatever the compiler assumes about NaN and ∞.
fn is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn is_nan(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u;
}

// Vec3::dot: x·x' + y·y' + z·z', in that order.
fn dot3(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// Affine3A::transform_point3: x·p.x + y·p.y + z·p.z + t, in that order.
fn transform_point3(m: array<vec4<f32>, 4>, p: vec3<f32>) -> vec3<f32> {
    return m[0].xyz * p.x + m[1].xyz * p.y + m[2].xyz * p.z + m[3].xyz;
}

// Affine3A::transform_vector3.
fn transform_vector3(m: array<vec4<f32>, 4>, v: vec3<f32>) -> vec3<f32> {
    return m[0].xyz * v.x + m[1].xyz * v.y + m[2].xyz * v.z;
}

// Vec3::try_normalize, None as the zero vector (a unit vector never is): v·(1/|v|) when 1/|v|
// is finite and positive.
fn try_normalize(v: vec3<f32>) -> vec3<f32> {
    let rcp = 1.0 / sqrt(dot3(v, v));
    if is_finite(rcp) && rcp > 0.0 {
        return v * rcp;
    }
    return vec3<f32>(0.0);
}

// Rust's f32::round: half away from zero (WGSL's round() goes to even).
fn round_half_away(x: f32) -> f32 {
    let t = trunc(x);
    if abs(x - t) >= 0.5 {
        return t + sign(x);
    }
    return t;
}

// Projection::unproject: the view-frame point of pixel (u, v) at depth d along the view axis.
fn unproject(view: View, u: f32, v: f32, d: f32) -> vec3<f32> {
    if view.projection == PERSPECTIVE {
        // Intrinsics::unproject.
        return vec3<f32>((u - view.centre.x) / view.scale.x * d, (v - view.centre.y) / view.scale.y * d, d);
    }
    return vec3<f32>((u - view.centre.x) / view.scale.x, (v - view.centre.y) / view.scale.y, d);
}

// Projection::project: (u, v, depth, 1), or w = 0 behind a perspective camera.
fn project(view: View, p: vec3<f32>) -> vec4<f32> {
    if view.projection == PERSPECTIVE {
        // Intrinsics::project.
        if !(p.z > 0.0) {
            return vec4<f32>(0.0);
        }
        let u = view.scale.x * p.x / p.z + view.centre.x;
        let v = view.scale.y * p.y / p.z + view.centre.y;
        return vec4<f32>(u, v, p.z, 1.0);
    }
    return vec4<f32>(p.x * view.scale.x + view.centre.x, p.y * view.scale.y + view.centre.y, p.z, 1.0);
}

// 16 SH coefficients as four vec4 (0–3, 4–7, 8–11, 12–15): constant lanes, no dynamically
// indexed private array (which lavapipe and many GPUs spill to memory).
struct Sh {
    c0: vec4<f32>,
    c1: vec4<f32>,
    c2: vec4<f32>,
    c3: vec4<f32>,
}

// sh.rs `basis`: the 16 real SH basis functions at unit d (orthonormal, no Condon–Shortley).
fn basis(d: vec3<f32>) -> Sh {
    let x = d.x;
    let y = d.y;
    let z = d.z;
    let x2 = x * x;
    let y2 = y * y;
    let z2 = z * z;
    return Sh(
        vec4<f32>(
            0.2820948,
            0.4886025 * y,
            0.4886025 * z,
            0.4886025 * x,
        ),
        vec4<f32>(
            1.0925484 * x * y,
            1.0925484 * y * z,
            0.31539157 * (3.0 * z2 - 1.0),
            1.0925484 * x * z,
        ),
        vec4<f32>(
            0.5462742 * (x2 - y2),
            0.5900436 * y * (3.0 * x2 - y2),
            2.8906114 * x * y * z,
            0.4570458 * y * (5.0 * z2 - 1.0),
        ),
        vec4<f32>(
            0.37317633 * z * (5.0 * z2 - 3.0),
            0.4570458 * x * (5.0 * z2 - 1.0),
            1.4453057 * z * (x2 - y2),
            0.5900436 * x * (x2 - 3.0 * y2),
        ),
    );
}

// sh.rs `CLAMPED_COSINE_BAND` (Â_b = π, 2π/3, π/4, 0) per coefficient.
const A0: f32 = 3.14159265;
const A1: f32 = 2.09439510;
const A2: f32 = 0.78539816;

// sh.rs `irradiance_from_radiance`: coefficient i times Â of its band (Ramamoorthi & Hanrahan).
fn irradiance_from_radiance(radiance: Sh) -> Sh {
    return Sh(
        radiance.c0 * vec4<f32>(A0, A1, A1, A1),
        radiance.c1 * vec4<f32>(A2),
        radiance.c2 * vec4<f32>(A2, 0.0, 0.0, 0.0),
        radiance.c3 * vec4<f32>(0.0),
    );
}

// Eq 8 (visibility.rs `k_eq8`): K(x, ωj) = min(χ, 1 − tj·ωj)/χ with tj = (sj − x)/|sj − x|;
// s at x carries no direction and does not block.
fn k_eq8(x: vec3<f32>, s: vec3<f32>, omega: vec3<f32>, chi: f32) -> f32 {
    let t = try_normalize(s - x);
    if all(t == vec3<f32>(0.0)) {
        return 1.0;
    }
    return min(chi, 1.0 - dot3(t, omega)) / chi;
}

// OcclusionView::occluder of view `index`: the world point sj (.xyz, w = 1) of the surface at
// y's pixel when it is closer to the view than y by more than `bias`; w = 0 when y is visible,
// off the buffer, behind a perspective view or over a hole.
fn occluder(index: u32, y: vec3<f32>, bias: f32) -> vec4<f32> {
    let view = views[index];
    let projected = project(view, transform_point3(view.view_from_world, y));
    if projected.w == 0.0 {
        return vec4<f32>(0.0);
    }
    let u = round_half_away(projected.x);
    let v = round_half_away(projected.y);
    // Image::get_checked (a NaN pixel coordinate counts as off the buffer).
    if !(u >= 0.0 && v >= 0.0 && u < f32(view.width) && v < f32(view.height)) {
        return vec4<f32>(0.0);
    }
    let depth_s = depth[view.offset + u32(v) * view.width + u32(u)];
    if is_nan(depth_s) || !(depth_s < projected.z - bias) {
        return vec4<f32>(0.0);
    }
    let s = transform_point3(view.world_from_view, unproject(view, u, v, depth_s));
    return vec4<f32>(s, 1.0);
}

// Occluders::k: K(x, ωj) for sample point y = x + r·ωj, the smallest over all views.
fn occluders_k(x: vec3<f32>, y: vec3<f32>, omega: vec3<f32>) -> f32 {
    var k = 1.0;
    for (var index = 0u; index < params.views; index++) {
        let s = occluder(index, y, params.bias);
        if s.w != 0.0 {
            var kv = 0.0;
            if params.visibility != BINARY {
                kv = k_eq8(x, s.xyz, omega, params.chi);
            }
            k = min(k, kv);
            if k == 0.0 {
                break;
            }
        }
    }
    return k;
}

// transfer.rs `Surface`: world point x and unit normal n; ok = false without one.
struct Surface {
    x: vec3<f32>,
    n: vec3<f32>,
    ok: bool,
}

// transfer.rs `surface`: Gr pixel (u, v) in the world frame, none without a finite positive
// depth and a finite normal that normalises.
fn surface(u: u32, v: u32) -> Surface {
    let gr = views[0];
    let i = v * params.width + u;
    let z = depth[i];
    let n = vec3<f32>(normals[3u * i], normals[3u * i + 1u], normals[3u * i + 2u]);
    var none = Surface(vec3<f32>(0.0), vec3<f32>(0.0), false);
    if !(is_finite(z) && z > 0.0 && is_finite(n.x) && is_finite(n.y) && is_finite(n.z)) {
        return none;
    }
    let x = unproject(gr, f32(u), f32(v), z);
    let nw = try_normalize(transform_vector3(gr.world_from_view, n));
    if all(nw == vec3<f32>(0.0)) {
        return none;
    }
    return Surface(transform_point3(gr.world_from_view, x), nw, true);
}

// RadianceTransfer::transfer_t: T(x) of eqs 6–7 for surface s with the displacements of block
// position `block`: the exact clamped cosine minus the blocked part of the N-direction sum.
fn transfer_t(s: Surface, block: vec2<u32>) -> Sh {
    var t = irradiance_from_radiance(basis(s.n));
    let n = params.directions;
    let row = block.x % 2u + 2u * (block.y % 2u);
    for (var j = 0u; j < n; j++) {
        let w = omega[j].xyz;
        let cosine = dot3(w, s.n);
        if cosine <= 0.0 {
            continue;
        }
        let y = s.x + w * (params.sample_radius * offsets[j][row]);
        let blocked = 1.0 - occluders_k(s.x, y, w);
        if blocked > 0.0 {
            // t[z] −= blocked·cos·Y_z(ωj)·4π/N, as (blocked·cos)·weight.
            let f = blocked * cosine;
            t.c0 -= f * weights[4u * j];
            t.c1 -= f * weights[4u * j + 1u];
            t.c2 -= f * weights[4u * j + 2u];
            t.c3 -= f * weights[4u * j + 3u];
        }
    }
    return t;
}

// TransferMode::grid_pixel: the Gr pixel of grid cell (i, j), the cell's centre-most pixel.
fn grid_pixel(i: u32, j: u32) -> vec2<u32> {
    let s = params.stride;
    var centre = s / 2u;
    if s > 1u {
        centre -= 1u;
    }
    return vec2<u32>(min(i * s + centre, params.width - 1u), min(j * s + centre, params.height - 1u));
}

// T of grid cell (i, j) into out[4·slot ..].
fn write_cell(i: u32, j: u32, slot: u32) {
    let p = grid_pixel(i, j);
    let s = surface(p.x, p.y);
    var t = Sh(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    if s.ok {
        t = transfer_t(s, vec2<u32>(i, j));
    } else {
        let missing = vec4<f32>(bitcast<f32>(params.missing));
        t = Sh(missing, missing, missing, missing);
    }
    out[4u * slot] = t.c0;
    out[4u * slot + 1u] = t.c1;
    out[4u * slot + 2u] = t.c2;
    out[4u * slot + 3u] = t.c3;
}

// RadianceTransfer::transfer_image: every cell of the grid.
@compute @workgroup_size(8, 8)
fn transfer_image(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.grid_width || id.y >= params.grid_height {
        return;
    }
    write_cell(id.x, id.y, id.y * params.grid_width + id.x);
}

// RadianceTransfer::transfer_at: the listed cells.
@compute @workgroup_size(64)
fn transfer_at(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.listed {
        return;
    }
    let cell = cells[id.x];
    write_cell(cell.x, cell.y, id.x);
}
