//! What can go wrong between a stage and the GPU, each naming the thing and the fix.

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum GpuError {
    #[error("no wgpu adapter for backends `{backends}` ({reason}): the wgpu backend needs Vulkan — install a driver (`apt-get install mesa-vulkan-drivers libvulkan1` gives software Vulkan, lavapipe), check `WGPU_BACKEND` (tools/env.sh sets `vulkan`), or set `backend: cpu`")]
    NoAdapter { backends: String, reason: String },
    #[error("adapter `{adapter}` refused a device: {reason}")]
    Device { adapter: String, reason: String },
    #[error("WGSL kernel `{kernel}`: {message}")]
    Shader { kernel: String, message: String },
    #[error("buffer `{what}` needs {bytes} bytes but adapter `{adapter}` binds at most {max} bytes per storage buffer: use a smaller image/volume or `backend: cpu`")]
    TooLarge {
        what: String,
        bytes: u64,
        max: u64,
        adapter: String,
    },
    #[error("reading back `{what}` from the GPU failed: {reason}")]
    Readback { what: String, reason: String },
    #[error("WGSL struct `{name}`: {reason}")]
    Layout { name: String, reason: String },
}
