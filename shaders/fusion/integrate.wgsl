// Projective integration of a depth frame into V (KinectFusion eqs 6–11; the paper's
// "Reconstruct" pass): the twin of nodes/fusion/src/integrate.rs. Two dispatches, as on the CPU:
// `mark_band_blocks` (per pixel) marks the 8³ blocks each ray crosses within ±µ of its depth;
// `integrate` (per voxel of the marked blocks) folds F = min(1, η/µ) into the running average,
// skipping η < −µ. Between them the host lists the marked blocks and uploads only their voxels:
// `tsdf` and `weight` hold listed block i's 512 voxels at [512·i, 512·i + 512), in V's in-block
// order. V is block-major (volume.rs): block (bx, by, bz) at (bx·nb + by)·nb + bz, voxel
// (lx, ly, lz) inside it at (lx·8 + ly)·8 + lz. BLOCK, the block edge, is declared in front of
// this text from its Rust definition (fusion's config::BLOCK).

struct IntegrateParams {
    // camera_from_world (for `integrate`) and world_from_camera (for marking), as glam's
    // Affine3A: three axis columns and the translation, each in .xyz.
    camera_from_world: array<vec4<f32>, 4>,
    world_from_camera: array<vec4<f32>, 4>,
    // The volume's origin (its min corner) in .xyz.
    origin: vec4<f32>,
    width: u32,
    height: u32,
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    depth_min: f32,
    depth_max: f32,
    resolution: u32,
    voxel_size: f32,
    truncation: f32,
    max_weight: f32,
    frame_weight: f32,
    // Listed (marked) blocks this frame.
    listed: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: IntegrateParams;
@group(0) @binding(1) var<storage, read> depth: array<f32>;
@group(0) @binding(2) var<storage, read_write> tsdf: array<f32>;
@group(0) @binding(3) var<storage, read_write> weight: array<f32>;
// Per block: 1 when some pixel's band reaches it (zeroed before marking).
@group(0) @binding(4) var<storage, read_write> marked: array<atomic<u32>>;
// [0]: voxels that received a measurement (zeroed before integrating).
@group(0) @binding(5) var<storage, read_write> updated: array<atomic<u32>>;
// The marked blocks' indices in V, as the host listed them.
@group(0) @binding(6) var<storage, read> blocks: array<u32>;

fn blocks_per_axis() -> u32 {
    return params.resolution / BLOCK;
}

// Affine3A::transform_point3: x·p.x + y·p.y + z·p.z + t, in that order.
fn transform(m: array<vec4<f32>, 4>, p: vec3<f32>) -> vec3<f32> {
    return m[0].xyz * p.x + m[1].xyz * p.y + m[2].xyz * p.z + m[3].xyz;
}

// A measured depth this integrator trusts (ProjectiveIntegrator::usable): finite, in range.
// Finiteness on the bits, whatever the compiler assumes about NaN.
fn usable(z: f32) -> bool {
    let finite = (bitcast<u32>(z) & 0x7f800000u) != 0x7f800000u;
    return finite && z >= params.depth_min && z <= params.depth_max;
}

// Rust's f32::round: half away from zero (WGSL's round() goes to even).
fn round_half_away(x: f32) -> f32 {
    let t = trunc(x);
    if abs(x - t) >= 0.5 {
        return t + sign(x);
    }
    return t;
}

// VolumeGeometry::block_of: the block holding world point p, or -1 outside the workspace.
fn block_of(p: vec3<f32>) -> i32 {
    let g = floor((p - params.origin.xyz) / params.voxel_size);
    let n = f32(params.resolution);
    if min(g.x, min(g.y, g.z)) < 0.0 || max(g.x, max(g.y, g.z)) >= n {
        return -1;
    }
    let b = vec3<u32>(g) / BLOCK;
    let nb = blocks_per_axis();
    return i32((b.x * nb + b.y) * nb + b.z);
}

// ProjectiveIntegrator::mark_band_blocks for pixel (u, v): the ray sampled every half block
// between z − µ and z + µ.
@compute @workgroup_size(8, 8)
fn mark_band_blocks(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let z = depth[id.y * params.width + id.x];
    if !usable(z) {
        return;
    }
    let mu = params.truncation;
    // Intrinsics::unproject(u, v, 1).
    let ray = vec3<f32>(
        (f32(id.x) - params.cx) / params.fx * 1.0,
        (f32(id.y) - params.cy) / params.fy * 1.0,
        1.0,
    );
    let half_block = 0.5 * f32(BLOCK) * params.voxel_size;
    let dz = half_block / length(ray);
    let steps = u32(ceil(2.0 * mu / dz));
    for (var s = 0u; s <= steps; s++) {
        let zs = min(z - mu + f32(s) * dz, z + mu);
        let b = block_of(transform(params.world_from_camera, ray * zs));
        if b >= 0 {
            atomicStore(&marked[b], 1u);
        }
    }
}

// fuse_voxel (KinectFusion eqs 11–12): one truncated measurement f with weight w into voxel i.
fn fuse_voxel(i: u32, f: f32, w: f32, max_weight: f32) {
    let total = weight[i] + w;
    tsdf[i] = (tsdf[i] * weight[i] + f * w) / total;
    weight[i] = min(total, max_weight);
}

// The per-voxel update of ProjectiveIntegrator::integrate: invocation (local, y, z) takes voxel
// `local` of listed block z·nb + y.
@compute @workgroup_size(64, 1, 1)
fn integrate(@builtin(global_invocation_id) id: vec3<u32>) {
    let nb = blocks_per_axis();
    let local = id.x;
    let slot = id.z * nb + id.y;
    if local >= BLOCK * BLOCK * BLOCK || id.y >= nb || slot >= params.listed {
        return;
    }
    let block = blocks[slot];
    // VolumeGeometry::block_voxel and voxel_centre.
    let b = vec3<u32>(block / (nb * nb), block / nb % nb, block % nb);
    let voxel = b * BLOCK + vec3<u32>(local / (BLOCK * BLOCK), local / BLOCK % BLOCK, local % BLOCK);
    let centre = params.origin.xyz + (vec3<f32>(voxel) + 0.5) * params.voxel_size;
    let p = transform(params.camera_from_world, centre);
    // Intrinsics::project: None behind the camera.
    if !(p.z > 0.0) {
        return;
    }
    let u = round_half_away(params.fx * p.x / p.z + params.cx);
    let v = round_half_away(params.fy * p.y / p.z + params.cy);
    if u < 0.0 || v < 0.0 || u >= f32(params.width) || v >= f32(params.height) {
        return;
    }
    let z = depth[u32(v) * params.width + u32(u)];
    if !usable(z) {
        return;
    }
    let mu = params.truncation;
    // projective_sdf (KinectFusion eq 6, z-distance).
    let eta = z - p.z;
    if eta < -mu {
        return;
    }
    fuse_voxel(slot * BLOCK * BLOCK * BLOCK + local, min(eta / mu, 1.0), params.frame_weight, params.max_weight);
    atomicAdd(&updated[0], 1u);
}
