//! The context, a kernel, upload and readback on the machine's Vulkan adapter (lavapipe here).
use arlight_gpu::{read_f32, storage_buffer, uniform_buffer, upload, GpuContext, GpuError, Kernel};
use bytemuck::{Pod, Zeroable};

const SCALE: &str = "
struct ScaleParams { len: u32, factor: f32, }
@group(0) @binding(0) var<uniform> params: ScaleParams;
@group(0) @binding(1) var<storage, read> input: array<f32>;
@group(0) @binding(2) var<storage, read_write> output: array<f32>;
@compute @workgroup_size(64, 1)
fn scale(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < params.len { output[id.x] = input[id.x] * params.factor; }
}
";

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ScaleParams {
    len: u32,
    factor: f32,
}

fn gpu() -> &'static GpuContext {
    GpuContext::shared().expect("a Vulkan adapter (tools/env.sh sets WGPU_BACKEND=vulkan)")
}

/// `kernel` (SCALE's bindings) over `data` with `factor` in its params, read back.
fn run_scale(kernel: &Kernel, data: &[f32], factor: f32) -> Vec<f32> {
    let gpu = gpu();
    let len = data.len() as u32;
    let params = uniform_buffer(gpu, "params", &ScaleParams { len, factor });
    let input = storage_buffer(gpu, "input", data.len()).unwrap();
    let output = storage_buffer(gpu, "output", data.len()).unwrap();
    upload(gpu, &input, data);
    let bind = kernel.bind(gpu, &[&params, &input, &output]);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    kernel.dispatch(&mut encoder, &bind, len, 1);
    let mut out = vec![0.0; data.len()];
    read_f32(gpu, encoder, &output, "output", &mut out).unwrap();
    out
}

#[test]
fn the_shared_context_is_created_once_on_vulkan() {
    let a = gpu();
    let b = gpu();
    assert!(std::ptr::eq(a, b));
    assert_eq!(a.info.backend, arlight_gpu::wgpu::Backend::Vulkan);
    // 256³ voxels × (tsdf, weight) × f32 must fit one binding (lavapipe: exactly 128 MiB).
    assert!(a.check_binding("volume", 256 * 256 * 256 * 2 * 4).is_ok());
}

#[test]
fn a_kernel_runs_over_uploaded_data_and_reads_back_exactly() {
    let gpu = gpu();
    assert_eq!(
        arlight_gpu::check_wgsl_layout!(SCALE, ScaleParams { len, factor }),
        Ok(())
    );
    let kernel = Kernel::new(gpu, "scale.wgsl", SCALE, "scale").expect("valid WGSL");
    let data: Vec<f32> = (0..1000).map(|i| i as f32 * 0.25 - 7.0).collect();
    let out = run_scale(&kernel, &data, 3.0);
    let want: Vec<f32> = data.iter().map(|x| x * 3.0).collect();
    assert_eq!(out, want);
}

#[test]
fn constants_declared_from_rust_are_the_ones_the_kernel_uses() {
    let gpu = gpu();
    // SCALE with its factor taken from a constant the shader does not declare itself.
    let shared = SCALE.replace("params.factor", "f32(FACTOR)");
    let missing = Kernel::new(gpu, "scale.wgsl", &shared, "scale").unwrap_err();
    assert!(missing.to_string().contains("FACTOR"), "{missing}");
    let source = arlight_gpu::with_constants(&[("LEN", 4), ("FACTOR", 5)], &shared);
    assert!(source.starts_with("const LEN: u32 = 4u;\nconst FACTOR: u32 = 5u;\n"));
    let kernel = Kernel::new(gpu, "scale.wgsl", &source, "scale").expect("valid WGSL");
    let out = run_scale(&kernel, &[1.0, -2.0, 0.5, 8.0], 0.0);
    assert_eq!(out, [5.0, -10.0, 2.5, 40.0]);
}

#[test]
fn wgsl_errors_name_the_kernel_and_the_line() {
    let broken = SCALE.replace("params.factor", "params.facter");
    let err = Kernel::new(gpu(), "scale.wgsl", &broken, "scale").unwrap_err();
    let text = err.to_string();
    assert!(text.starts_with("WGSL kernel `scale.wgsl`:"), "{text}");
    assert!(text.contains("facter"), "{text}");
    let err = Kernel::new(gpu(), "scale.wgsl", SCALE, "main").unwrap_err();
    assert!(err.to_string().contains("no entry point `main`"), "{err}");
}

#[test]
fn too_large_buffers_and_missing_drivers_say_what_to_do() {
    let gpu = gpu();
    let max = gpu.limits.max_storage_buffer_binding_size;
    let err = storage_buffer(gpu, "volume", (max / 4 + 1) as usize).unwrap_err();
    assert!(matches!(err, GpuError::TooLarge { .. }));
    assert!(err.to_string().contains("`backend: cpu`"), "{err}");
    let err = GpuError::NoAdapter {
        backends: "VULKAN".into(),
        reason: "no suitable adapter".into(),
    };
    assert!(err.to_string().contains("mesa-vulkan-drivers"), "{err}");
}
