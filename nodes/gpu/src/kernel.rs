//! A compute kernel: one WGSL entry point as a pipeline, its bind group layout taken from the
//! shader (bindings 0, 1, 2 … of group 0), and a dispatch over a 2-D grid.
use crate::context::GpuContext;
use crate::error::GpuError;

/// A compiled compute pipeline of one WGSL entry point.
#[derive(Debug)]
pub struct Kernel {
    name: String,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    workgroup: [u32; 3],
}

impl Kernel {
    /// Compiles `entry` of the WGSL `source` (named `name` in errors, usually the file, e.g.
    /// `shaders/depth_filter/merge.wgsl`); the dispatch grid follows the entry point's
    /// `@workgroup_size`. WGSL errors come back as [`GpuError::Shader`] with naga's message
    /// (file line and column) instead of wgpu's panic.
    pub fn new(gpu: &GpuContext, name: &str, source: &str, entry: &str) -> Result<Self, GpuError> {
        let shader_error = |message: String| GpuError::Shader {
            kernel: name.into(),
            message,
        };
        // Validate with naga first, so the error shows the WGSL line.
        let module = naga::front::wgsl::parse_str(source)
            .map_err(|e| shader_error(e.emit_to_string(source)))?;
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .map_err(|e| shader_error(e.emit_to_string(source)))?;
        let size = module
            .entry_points
            .iter()
            .find(|e| e.name == entry)
            .map(|e| e.workgroup_size)
            .ok_or_else(|| shader_error(format!("has no entry point `{entry}`")))?;
        let workgroup = size;

        let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        let pipeline = gpu
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(name),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            });
        if let Some(error) = pollster::block_on(scope.pop()) {
            return Err(shader_error(error.to_string()));
        }
        let layout = pipeline.get_bind_group_layout(0);
        Ok(Self {
            name: name.into(),
            pipeline,
            layout,
            workgroup,
        })
    }

    /// A bind group of `buffers`, bound to bindings 0, 1, 2 … of group 0 in order.
    pub fn bind(&self, gpu: &GpuContext, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, buffer)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&self.name),
            layout: &self.layout,
            entries: &entries,
        })
    }

    /// A bind group of `(binding, buffer)` pairs of group 0, for an entry point that uses only
    /// some of its module's bindings (its layout, taken from the shader, has only those).
    pub fn bind_at(&self, gpu: &GpuContext, buffers: &[(u32, &wgpu::Buffer)]) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .map(|&(binding, buffer)| wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&self.name),
            layout: &self.layout,
            entries: &entries,
        })
    }

    /// Records a dispatch covering `width × height` invocations (one per pixel) into `encoder`.
    pub fn dispatch(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        width: u32,
        height: u32,
    ) {
        self.dispatch_grid(encoder, bind_group, [width, height, 1]);
    }

    /// Records a dispatch covering `grid` invocations (x, y, z; one per voxel, say).
    pub fn dispatch_grid(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        grid: [u32; 3],
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(&self.name),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.dispatch_workgroups(
            grid[0].div_ceil(self.workgroup[0]),
            grid[1].div_ceil(self.workgroup[1]),
            grid[2].div_ceil(self.workgroup[2]),
        );
    }
}
