//! Storage and uniform buffers, upload and readback: the few buffer operations a compute twin
//! needs. Buffers are created once per image size and reused from frame to frame.
use crate::context::GpuContext;
use crate::error::GpuError;
use wgpu::util::DeviceExt;

/// A storage buffer of `len` f32 (or any 4-byte element) named `label`, usable as a kernel's
/// input and output and as the source and target of copies. Errors when it exceeds the device's
/// storage binding limit (lavapipe: 128 MiB).
pub fn storage_buffer(gpu: &GpuContext, label: &str, len: usize) -> Result<wgpu::Buffer, GpuError> {
    let bytes = (len.max(1) * 4) as u64;
    gpu.check_binding(label, bytes)?;
    Ok(gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    }))
}

/// A uniform buffer holding `params` (a `#[repr(C)]` struct matching its WGSL struct), writable
/// later with [`upload`].
pub fn uniform_buffer<T: bytemuck::Pod>(gpu: &GpuContext, label: &str, params: &T) -> wgpu::Buffer {
    gpu.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::bytes_of(params),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        })
}

/// Queues a write of `data` to the start of `buffer` (executed before the next submission).
pub fn upload<T: bytemuck::Pod>(gpu: &GpuContext, buffer: &wgpu::Buffer, data: &[T]) {
    gpu.queue
        .write_buffer(buffer, 0, bytemuck::cast_slice(data));
}

/// Copies the first `out.len()` f32 of the storage buffer `source` (named `what` in errors)
/// into `out`, through a staging buffer, waiting for the GPU: submits the copy after `encoder`'s
/// commands, so the kernels recorded there run first.
pub fn read_f32(
    gpu: &GpuContext,
    encoder: wgpu::CommandEncoder,
    source: &wgpu::Buffer,
    what: &str,
    out: &mut [f32],
) -> Result<(), GpuError> {
    read_into(gpu, encoder, source, what, out)
}

/// [`read_f32`] for any 4-byte-aligned plain element type (u32 flags, counters, f32).
pub fn read_into<T: bytemuck::Pod>(
    gpu: &GpuContext,
    mut encoder: wgpu::CommandEncoder,
    source: &wgpu::Buffer,
    what: &str,
    out: &mut [T],
) -> Result<(), GpuError> {
    let bytes = std::mem::size_of_val(out) as u64;
    if bytes == 0 {
        gpu.queue.submit([encoder.finish()]);
        return Ok(());
    }
    let failed = |reason: String| GpuError::Readback {
        what: what.into(),
        reason,
    };
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    encoder.copy_buffer_to_buffer(source, 0, &staging, 0, bytes);
    gpu.queue.submit([encoder.finish()]);
    let (done, mapped) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |result| {
        // The receiver waits below; a send can only fail once it is gone.
        let _ = done.send(result);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| failed(e.to_string()))?;
    mapped
        .recv()
        .map_err(|e| failed(e.to_string()))?
        .map_err(|e| failed(e.to_string()))?;
    {
        let view = staging
            .get_mapped_range(..)
            .map_err(|e| failed(e.to_string()))?;
        out.copy_from_slice(bytemuck::cast_slice(&view));
    }
    staging.unmap();
    Ok(())
}
