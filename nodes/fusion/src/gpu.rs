//! The wgpu backend of the integration (`backend: wgpu`): `shaders/fusion/integrate.wgsl`, the
//! twin of [`crate::integrate`] (`mark_band_blocks` and the per-voxel update with
//! `projective_sdf` and `fuse_voxel`, KinectFusion eqs 6–12), behind [`crate::Fusion`].
//!
//! V stays the CPU's [`TsdfVolume`] (tracking and raycasting read it there, and a reset clears
//! it there). A frame takes two submissions: upload the depth and mark the band's blocks, read
//! the marks back; then upload F and W of the marked blocks only (a few MiB, not V's 128 MiB at
//! 256³), integrate them, and read them back into V. A plane of V must fit one storage binding
//! (lavapipe: 128 MiB, so up to 320³ × f32), the most a frame could mark.
//!
//! Not guaranteed bit-identical to the CPU: a voxel's camera point is three multiply-adds whose
//! rounding a shader compiler may change (fused multiply-adds), so a voxel projecting within
//! rounding of a pixel border could read the neighbouring pixel, and WGSL's division may be
//! off by an ulp. `src/gpu_tests.rs` holds both within a stated tolerance; on lavapipe they
//! are identical (0 differing voxels at 128³ and 320³).
use crate::config::{DepthRange, BLOCK};
use crate::integrate::{IntegrationStats, FRAME_WEIGHT};
use crate::volume::TsdfVolume;
use arlight_core::{DepthImage, Intrinsics, Se3};
use arlight_gpu::wgpu;
use arlight_gpu::{
    read_into, storage_buffer, upload, with_constants, GpuContext, GpuError, Kernel,
};
use bytemuck::{Pod, Zeroable};
use glam::Affine3A;

/// Voxels per 8³ block.
const BLOCK_VOXELS: usize = (BLOCK * BLOCK * BLOCK) as usize;

/// `shaders/fusion/integrate.wgsl`.
pub const INTEGRATE_WGSL: &str = include_str!("../../../shaders/fusion/integrate.wgsl");

/// `IntegrateParams` of integrate.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct IntegrateParams {
    pub camera_from_world: [[f32; 4]; 4],
    pub world_from_camera: [[f32; 4]; 4],
    pub origin: [f32; 4],
    pub width: u32,
    pub height: u32,
    pub fx: f32,
    pub fy: f32,
    pub cx: f32,
    pub cy: f32,
    pub depth_min: f32,
    pub depth_max: f32,
    pub resolution: u32,
    pub voxel_size: f32,
    pub truncation: f32,
    pub max_weight: f32,
    pub frame_weight: f32,
    pub listed: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// glam's Affine3A as the shader's four columns.
fn columns(m: &Affine3A) -> [[f32; 4]; 4] {
    let c = |v: glam::Vec3A| [v.x, v.y, v.z, 0.0];
    [
        c(m.matrix3.x_axis),
        c(m.matrix3.y_axis),
        c(m.matrix3.z_axis),
        c(m.translation),
    ]
}

/// The integration kernels and the buffers of one (volume, image) size.
#[derive(Debug)]
pub struct GpuIntegrator {
    gpu: &'static GpuContext,
    mark: Kernel,
    integrate: Kernel,
    depth_range: DepthRange,
    buffers: Option<Buffers>,
}

#[derive(Debug)]
struct Buffers {
    key: (u32, u32, u32),
    params: wgpu::Buffer,
    depth: wgpu::Buffer,
    tsdf: wgpu::Buffer,
    weight: wgpu::Buffer,
    marked: wgpu::Buffer,
    updated: wgpu::Buffer,
    blocks: wgpu::Buffer,
    mark: wgpu::BindGroup,
    integrate: wgpu::BindGroup,
}

/// integrate.wgsl as compiled: [`BLOCK`] declared in front of it.
fn integrate_wgsl() -> String {
    with_constants(&[("BLOCK", BLOCK)], INTEGRATE_WGSL)
}

impl GpuIntegrator {
    /// The kernels on the process's shared device; errors without a Vulkan adapter.
    pub fn new(depth_range: DepthRange) -> Result<Self, GpuError> {
        let gpu = GpuContext::shared()?;
        // Error lines count the constant's line first.
        let name = "1 constant + shaders/fusion/integrate.wgsl";
        let source = integrate_wgsl();
        Ok(Self {
            gpu,
            mark: Kernel::new(gpu, name, &source, "mark_band_blocks")?,
            integrate: Kernel::new(gpu, name, &source, "integrate")?,
            depth_range,
            buffers: None,
        })
    }

    /// Errors unless one plane of a `resolution`³ volume fits a storage binding.
    pub fn check_volume(&self, resolution: u32) -> Result<(), GpuError> {
        let bytes = u64::from(resolution).pow(3) * 4;
        self.gpu
            .check_binding("V (fusion.volume.resolution³ × f32)", bytes)
    }

    /// [`crate::ProjectiveIntegrator::integrate`] on the GPU: `depth` seen by `intrinsics` at
    /// `t_world_camera` into `volume`, the same statistics.
    pub fn integrate(
        &mut self,
        volume: &mut TsdfVolume,
        depth: &DepthImage,
        intrinsics: &Intrinsics,
        t_world_camera: &Se3,
    ) -> Result<IntegrationStats, GpuError> {
        let gpu = self.gpu;
        let g = *volume.geometry();
        let key = (g.resolution, depth.width(), depth.height());
        if self.buffers.as_ref().is_none_or(|b| b.key != key) {
            self.buffers = Some(self.buffers(key)?);
        }
        let b = self.buffers.as_ref().expect("buffers were created above");
        let mut params = IntegrateParams {
            camera_from_world: columns(&t_world_camera.inverse().to_affine()),
            world_from_camera: columns(&t_world_camera.to_affine()),
            origin: [g.origin.x, g.origin.y, g.origin.z, 0.0],
            width: depth.width(),
            height: depth.height(),
            fx: intrinsics.fx,
            fy: intrinsics.fy,
            cx: intrinsics.cx,
            cy: intrinsics.cy,
            depth_min: self.depth_range.min,
            depth_max: self.depth_range.max,
            resolution: g.resolution,
            voxel_size: g.voxel_size,
            truncation: g.truncation,
            max_weight: g.max_weight,
            frame_weight: FRAME_WEIGHT,
            listed: 0,
            _pad0: 0,
            _pad1: 0,
        };
        let encoder = || gpu.device.create_command_encoder(&Default::default());
        // 1: mark the band's blocks.
        upload(gpu, &b.params, &[params]);
        upload(gpu, &b.depth, depth.as_slice());
        let mut e = encoder();
        e.clear_buffer(&b.marked, 0, None);
        self.mark
            .dispatch(&mut e, &b.mark, depth.width(), depth.height());
        let (tsdf, weight, observed) = volume.planes_mut();
        let mut marked = vec![0u32; observed.len()];
        read_into(gpu, e, &b.marked, "marked blocks", &mut marked)?;
        let listed: Vec<u32> = (0..marked.len() as u32)
            .filter(|&i| marked[i as usize] != 0)
            .collect();
        if listed.is_empty() {
            return Ok(IntegrationStats::default());
        }
        // 2: integrate the marked blocks' voxels, uploaded and read back compactly.
        let voxels = listed.len() * BLOCK_VOXELS;
        let gather = |plane: &[f32]| -> Vec<f32> {
            let block = |&i: &u32| &plane[i as usize * BLOCK_VOXELS..][..BLOCK_VOXELS];
            listed.iter().flat_map(block).copied().collect()
        };
        let (mut f, mut w) = (gather(tsdf), gather(weight));
        params.listed = listed.len() as u32;
        upload(gpu, &b.params, &[params]);
        upload(gpu, &b.blocks, &listed);
        upload(gpu, &b.tsdf, &f);
        upload(gpu, &b.weight, &w);
        let mut e = encoder();
        e.clear_buffer(&b.updated, 0, None);
        let nb = g.blocks_per_axis();
        let layers = (listed.len() as u32).div_ceil(nb);
        self.integrate
            .dispatch_grid(&mut e, &b.integrate, [BLOCK_VOXELS as u32, nb, layers]);
        read_into(gpu, e, &b.tsdf, "F", &mut f[..voxels])?;
        read_into(gpu, encoder(), &b.weight, "W", &mut w[..voxels])?;
        let mut updated = [0u32];
        read_into(gpu, encoder(), &b.updated, "updated voxels", &mut updated)?;
        for (slot, &i) in listed.iter().enumerate() {
            let (at, from) = (i as usize * BLOCK_VOXELS, slot * BLOCK_VOXELS);
            tsdf[at..at + BLOCK_VOXELS].copy_from_slice(&f[from..from + BLOCK_VOXELS]);
            weight[at..at + BLOCK_VOXELS].copy_from_slice(&w[from..from + BLOCK_VOXELS]);
            observed[i as usize] = true;
        }
        Ok(IntegrationStats {
            blocks: listed.len(),
            voxels: updated[0] as usize,
        })
    }

    fn buffers(&self, key: (u32, u32, u32)) -> Result<Buffers, GpuError> {
        let gpu = self.gpu;
        let (resolution, width, height) = key;
        let voxels = (resolution as usize).pow(3);
        let params = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("IntegrateParams"),
            size: std::mem::size_of::<IntegrateParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let depth = storage_buffer(gpu, "depth", width as usize * height as usize)?;
        let tsdf = storage_buffer(gpu, "V: F", voxels)?;
        let weight = storage_buffer(gpu, "V: W", voxels)?;
        let marked = storage_buffer(gpu, "marked blocks", voxels / 512)?;
        let updated = storage_buffer(gpu, "updated voxels", 1)?;
        let blocks = storage_buffer(gpu, "listed blocks", voxels / 512)?;
        Ok(Buffers {
            key,
            // Marking uses bindings 0, 1 and 4 only.
            mark: self
                .mark
                .bind_at(gpu, &[(0, &params), (1, &depth), (4, &marked)]),
            // Integrating uses all but 4 (the marks, listed by the host).
            integrate: self.integrate.bind_at(
                gpu,
                &[
                    (0, &params),
                    (1, &depth),
                    (2, &tsdf),
                    (3, &weight),
                    (5, &updated),
                    (6, &blocks),
                ],
            ),
            params,
            depth,
            tsdf,
            weight,
            marked,
            updated,
            blocks,
        })
    }
}

#[cfg(test)]
#[path = "gpu_tests.rs"]
mod tests;
