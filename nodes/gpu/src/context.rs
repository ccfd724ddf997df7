//! The process's one wgpu device. Creating an adapter and a device costs 80–200 ms on lavapipe,
//! so every stage and test shares one, created on first use through a `OnceLock`.
use crate::error::GpuError;
use std::sync::OnceLock;

/// The adapter, device and queue every kernel of the process runs on.
#[derive(Debug)]
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// The adapter's name, driver and backend (for logs and errors).
    pub info: wgpu::AdapterInfo,
    /// The device's limits (the adapter's own, so lavapipe's 128 MiB storage bindings are usable).
    pub limits: wgpu::Limits,
}

static SHARED: OnceLock<Result<GpuContext, GpuError>> = OnceLock::new();

impl GpuContext {
    /// The shared context, created on the first call from the environment: `WGPU_BACKEND`
    /// (tools/env.sh sets `vulkan`, so a missing driver fails here instead of falling back to
    /// GL) and `WGPU_ADAPTER_NAME`. A failure is remembered and returned to every caller.
    pub fn shared() -> Result<&'static GpuContext, GpuError> {
        SHARED
            .get_or_init(|| pollster::block_on(Self::create()))
            .as_ref()
            .map_err(Clone::clone)
    }

    /// A new context (most callers want [`GpuContext::shared`]).
    pub async fn create() -> Result<Self, GpuError> {
        let descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = format!("{:?}", descriptor.backends);
        let instance = wgpu::Instance::new(descriptor);
        let adapter = wgpu::util::initialize_adapter_from_env_or_default(&instance, None)
            .await
            .map_err(|e| GpuError::NoAdapter {
                backends,
                reason: e.to_string(),
            })?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("arlight"),
                required_features: wgpu::Features::empty(),
                required_limits: limits.clone(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| GpuError::Device {
                adapter: info.name.clone(),
                reason: e.to_string(),
            })?;
        tracing::info!(adapter = %info.name, driver = %info.driver, backend = ?info.backend, "wgpu device");
        Ok(Self {
            device,
            queue,
            info,
            limits,
        })
    }

    /// Errors when a storage buffer `what` of `bytes` bytes exceeds the device's binding limit.
    pub fn check_binding(&self, what: &str, bytes: u64) -> Result<(), GpuError> {
        let max = self.limits.max_storage_buffer_binding_size;
        if bytes <= max {
            return Ok(());
        }
        Err(GpuError::TooLarge {
            what: what.into(),
            bytes,
            max,
            adapter: self.info.name.clone(),
        })
    }
}
