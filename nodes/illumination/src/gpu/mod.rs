//! The wgpu backend of the radiance transfer (`backend: wgpu`): `shaders/illumination/transfer.wgsl`,
//! the twin of the CPU reference, function for function:
//!
//! | CPU (reference)                                   | WGSL (`transfer.wgsl`)        |
//! |---------------------------------------------------|-------------------------------|
//! | `sh::basis`, `sh::irradiance_from_radiance`       | `basis`, `irradiance_from_radiance` |
//! | `visibility::k_eq8` (eq 8)                        | `k_eq8`                       |
//! | `OcclusionView::occluder` (perspective, ortho)    | `occluder`                    |
//! | `Occluders::k` (min over Gr and the aux buffers)  | `occluders_k`                 |
//! | `transfer::surface`                               | `surface`                     |
//! | `RadianceTransfer::transfer_t` (eqs 6–7)          | `transfer_t`                  |
//! | `TransferMode::grid_pixel`                        | `grid_pixel`                  |
//! | `RadianceTransfer::transfer_image`, `transfer_at` | entry points of the same names |
//!
//! The sampling pattern (ωj, their SH weights, the per-block displacement fractions) is uploaded
//! once, when the twin is made; a frame uploads Gr's depth and normals, every aux buffer's depth,
//! and the views' projections and poses, dispatches one invocation per grid cell (or per listed
//! cell) and reads back the 16 coefficients of each. Buffers grow to the largest frame seen and
//! are reused. The views (at most [`MAX_VIEWS`]: Gr and 7 aux buffers), ωj and the fractions
//! (at most [`MAX_DIRECTIONS`]) are uniforms, read alike by every invocation: on lavapipe that
//! took Full with 4 aux buffers from 2.6 s to 1.1 s.
//!
//! Not bit-identical to the CPU: the shader compiler may fuse the multiply-adds of a projection
//! or of the SH sum (and WGSL's division may be off by an ulp), so a sample point projecting
//! within rounding of a pixel border can read the neighbouring pixel, and a depth test within
//! rounding of `bias` can flip: that sample's (1 − K)·cos·Y·4π/N then appears in one T and not the
//! other. `tests/gpu_matches_cpu.rs` states and measures the tolerance: on lavapipe (LLVM 15) no
//! sample flips on the Mitsuba desk with 4 aux buffers: 7–18 % of the surface cells are
//! bit-identical, and the largest difference of any coefficient is 2.4e-7 (Full and Fast,
//! continuous and binary K) — the rounding of the sums, not a changed sample.
use crate::config::InvalidParameter;
use crate::directions::SamplingPattern;
use crate::error::IlluminationError;
use crate::transfer::{TransferImage, TransferMode};
use crate::transfer_config::SECTION;
use crate::visibility::VisibilityMode;
use arlight_core::sh::{ShCoeffs, COEFFS};
use arlight_core::{GBuffer, Image, Projection};
use arlight_gpu::wgpu;
use arlight_gpu::{
    read_into, storage_buffer, upload, with_constants, GpuContext, GpuError, Kernel,
};
use bytemuck::{Pod, Zeroable};
use glam::Affine3A;
use std::sync::Mutex;
use tracing::info_span;

/// `shaders/illumination/transfer.wgsl`.
pub const TRANSFER_WGSL: &str = include_str!("../../../../shaders/illumination/transfer.wgsl");
/// Its name in errors, whose line numbers count the constants' lines first.
const NAME: &str = "4 constants + shaders/illumination/transfer.wgsl";

/// `TransferParams` of transfer.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct TransferParams {
    pub width: u32,
    pub height: u32,
    pub grid_width: u32,
    pub grid_height: u32,
    pub stride: u32,
    pub directions: u32,
    pub views: u32,
    pub visibility: u32,
    pub sample_radius: f32,
    pub bias: f32,
    pub chi: f32,
    pub listed: u32,
    pub missing: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// `View` of transfer.wgsl: one G-buffer of [`crate::Occluders`].
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct View {
    pub view_from_world: [[f32; 4]; 4],
    pub world_from_view: [[f32; 4]; 4],
    pub projection: u32,
    pub width: u32,
    pub height: u32,
    pub offset: u32,
    pub scale: [f32; 2],
    pub centre: [f32; 2],
}

/// Views one dispatch tests (`MAX_VIEWS` of transfer.wgsl): Gr and up to 7 auxiliary buffers.
pub const MAX_VIEWS: usize = 8;
/// Directions the uniforms hold (`MAX_DIRECTIONS` of transfer.wgsl): `n_directions` ≤ 4096.
pub const MAX_DIRECTIONS: usize = 4096;

/// `TransferParams.visibility` of [`VisibilityMode::Continuous`] (eq 8) and of
/// [`VisibilityMode::Binary`].
const CONTINUOUS: u32 = 0;
const BINARY: u32 = 1;

/// The constants transfer.wgsl shares with this module, declared in front of it.
const SHARED: [(&str, u32); 4] = [
    ("PERSPECTIVE", PERSPECTIVE),
    ("MAX_VIEWS", MAX_VIEWS as u32),
    ("MAX_DIRECTIONS", MAX_DIRECTIONS as u32),
    ("BINARY", BINARY),
];

/// transfer.wgsl as compiled: [`SHARED`] declared in front of it.
fn transfer_wgsl() -> String {
    with_constants(&SHARED, TRANSFER_WGSL)
}

/// `View.projection` of a perspective buffer (0) and an orthographic one (1).
const PERSPECTIVE: u32 = 0;
const ORTHOGRAPHIC: u32 = 1;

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

impl View {
    /// `buffer` as [`crate::OcclusionView::new`] prepares it, its depth at `offset`.
    fn new(buffer: &GBuffer, offset: u32) -> Self {
        let world_from_view = buffer.t_world_view.to_affine();
        let (projection, scale, centre) = match buffer.projection {
            Projection::Perspective(k) => (PERSPECTIVE, [k.fx, k.fy], [k.cx, k.cy]),
            Projection::Orthographic {
                pixels_per_metre: s,
                cx,
                cy,
                ..
            } => (ORTHOGRAPHIC, [s.x, s.y], [cx, cy]),
        };
        Self {
            view_from_world: columns(&world_from_view.inverse()),
            world_from_view: columns(&world_from_view),
            projection,
            width: buffer.depth.width(),
            height: buffer.depth.height(),
            offset,
            scale,
            centre,
        }
    }
}

/// The transfer kernels, the uploaded sampling pattern and the frame buffers.
#[derive(Debug)]
pub struct GpuTransfer {
    gpu: &'static GpuContext,
    image: Kernel,
    at: Kernel,
    /// Everything of [`TransferParams`] that does not change from frame to frame.
    base: TransferParams,
    params: wgpu::Buffer,
    omega: wgpu::Buffer,
    weights: wgpu::Buffer,
    offsets: wgpu::Buffer,
    frame: Mutex<Option<FrameBuffers>>,
}

/// Capacities (in elements) of the frame buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Capacity {
    depth: usize,
    normals: usize,
    cells: usize,
    out: usize,
}

impl Capacity {
    fn holds(&self, need: &Capacity) -> bool {
        self.depth >= need.depth
            && self.normals >= need.normals
            && self.cells >= need.cells
            && self.out >= need.out
    }

    fn max(&self, other: &Capacity) -> Capacity {
        Capacity {
            depth: self.depth.max(other.depth),
            normals: self.normals.max(other.normals),
            cells: self.cells.max(other.cells),
            out: self.out.max(other.out),
        }
    }
}

#[derive(Debug)]
struct FrameBuffers {
    capacity: Capacity,
    views: wgpu::Buffer,
    depth: wgpu::Buffer,
    normals: wgpu::Buffer,
    cells: wgpu::Buffer,
    out: wgpu::Buffer,
    image: wgpu::BindGroup,
    at: wgpu::BindGroup,
}

/// What a frame uploads.
struct FrameData {
    views: Vec<View>,
    depth: Vec<f32>,
    normals: Vec<f32>,
}

impl GpuTransfer {
    /// The twin of `RadianceTransfer::new(pattern, sample_radius, bias, visibility)` on the
    /// process's shared device: compiles the kernels and uploads the pattern. Errors without a
    /// Vulkan adapter, and for more than [`MAX_DIRECTIONS`] directions.
    pub fn new(
        pattern: &SamplingPattern,
        sample_radius: f32,
        bias: f32,
        visibility: VisibilityMode,
    ) -> Result<Self, IlluminationError> {
        let n = pattern.len();
        InvalidParameter::check(
            SECTION,
            n <= MAX_DIRECTIONS,
            "n_directions",
            n,
            "the wgpu backend holds at most 4096 directions",
        )?;
        let gpu = GpuContext::shared()?;
        let omega: Vec<[f32; 4]> = pattern
            .omega()
            .iter()
            .map(|w| [w.x, w.y, w.z, 0.0])
            .collect();
        let weights: Vec<f32> = pattern.weights().iter().flatten().copied().collect();
        let rows = [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(u, v)| pattern.offsets(u, v));
        let offsets: Vec<[f32; 4]> = (0..n).map(|j| rows.map(|row| row[j])).collect();
        let uniform = |label: &str, data: &[[f32; 4]]| -> wgpu::Buffer {
            let b = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (MAX_DIRECTIONS * 16) as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            upload(gpu, &b, data);
            b
        };
        let base = TransferParams {
            width: 0,
            height: 0,
            grid_width: 0,
            grid_height: 0,
            stride: 1,
            directions: n as u32,
            views: 0,
            visibility: match visibility {
                VisibilityMode::Continuous => CONTINUOUS,
                VisibilityMode::Binary => BINARY,
            },
            sample_radius,
            bias,
            chi: pattern.chi(),
            listed: 0,
            missing: 0,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        };
        let source = transfer_wgsl();
        Ok(Self {
            gpu,
            image: Kernel::new(gpu, NAME, &source, "transfer_image")?,
            at: Kernel::new(gpu, NAME, &source, "transfer_at")?,
            base,
            params: arlight_gpu::uniform_buffer(gpu, "TransferParams", &base),
            omega: uniform("omega", &omega),
            weights: {
                let b = storage_buffer(gpu, "SH weights", weights.len())?;
                upload(gpu, &b, &weights);
                b
            },
            offsets: uniform("displacement fractions", &offsets),
            frame: Mutex::new(None),
        })
    }

    /// `RadianceTransfer::transfer_image` on the GPU: T on `mode`'s grid over the whole of Gr,
    /// NaN where the sampled pixel has no surface.
    pub fn transfer_image(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
        mode: TransferMode,
    ) -> Result<TransferImage, IlluminationError> {
        let _span = info_span!("radiance_transfer_wgpu", ?mode).entered();
        let (w, h) = (gr.depth.width(), gr.depth.height());
        let (gw, gh) = mode.grid_size(w, h);
        let mut out = Image::filled(gw, gh, [f32::NAN; COEFFS]);
        if out.as_slice().is_empty() {
            return Ok(out);
        }
        self.run(gr, aux, mode, None, out.as_mut_slice())?;
        Ok(out)
    }

    /// `RadianceTransfer::transfer_at` on the GPU: T at chosen cells of `mode`'s grid, zeros for
    /// a cell without a surface.
    pub fn transfer_at(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
        mode: TransferMode,
        cells: &[(u32, u32)],
    ) -> Result<Vec<ShCoeffs>, IlluminationError> {
        let _span = info_span!("radiance_transfer_samples_wgpu", n = cells.len()).entered();
        let mut out = vec![[0.0; COEFFS]; cells.len()];
        if cells.is_empty() || gr.depth.as_slice().is_empty() {
            return Ok(out);
        }
        let listed: Vec<[u32; 2]> = cells.iter().map(|&(i, j)| [i, j]).collect();
        self.run(gr, aux, mode, Some(&listed), &mut out)?;
        Ok(out)
    }

    /// Uploads the frame, dispatches the whole grid (`cells` None) or the listed cells, and reads
    /// `out.len()` cells back.
    fn run(
        &self,
        gr: &GBuffer,
        aux: &[GBuffer],
        mode: TransferMode,
        cells: Option<&[[u32; 2]]>,
        out: &mut [ShCoeffs],
    ) -> Result<(), IlluminationError> {
        let gpu = self.gpu;
        let data = frame_data(gr, aux);
        if data.views.len() > MAX_VIEWS {
            return Err(IlluminationError::TooManyViews {
                views: data.views.len(),
                max: MAX_VIEWS,
            });
        }
        let need = Capacity {
            depth: data.depth.len(),
            normals: data.normals.len(),
            cells: cells.map_or(1, <[_]>::len),
            out: out.len(),
        };
        let mut frame = self.frame.lock().unwrap_or_else(|e| e.into_inner());
        if frame.as_ref().is_none_or(|f| !f.capacity.holds(&need)) {
            let capacity = frame.as_ref().map_or(need, |f| f.capacity.max(&need));
            *frame = Some(self.frame_buffers(capacity)?);
        }
        let f = frame.as_ref().expect("frame buffers were created above");
        let (w, h) = (gr.depth.width(), gr.depth.height());
        let (gw, gh) = mode.grid_size(w, h);
        let params = TransferParams {
            width: w,
            height: h,
            grid_width: gw,
            grid_height: gh,
            stride: mode.stride(),
            views: data.views.len() as u32,
            listed: cells.map_or(0, |c| c.len() as u32),
            missing: if cells.is_some() { 0.0f32 } else { f32::NAN }.to_bits(),
            ..self.base
        };
        upload(gpu, &self.params, &[params]);
        upload(gpu, &f.views, &data.views);
        upload(gpu, &f.depth, &data.depth);
        upload(gpu, &f.normals, &data.normals);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        match cells {
            None => self.image.dispatch(&mut encoder, &f.image, gw, gh),
            Some(cells) => {
                upload(gpu, &f.cells, cells);
                self.at
                    .dispatch_grid(&mut encoder, &f.at, [cells.len() as u32, 1, 1]);
            }
        }
        Ok(read_into(gpu, encoder, &f.out, "transfer vectors T", out)?)
    }

    fn frame_buffers(&self, c: Capacity) -> Result<FrameBuffers, GpuError> {
        // The views uniform holds MAX_VIEWS; `run` rejects more.
        let gpu = self.gpu;
        let views = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("views"),
            size: (MAX_VIEWS * std::mem::size_of::<View>()) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let depth = storage_buffer(gpu, "depth of Gr and the aux buffers", c.depth)?;
        let normals = storage_buffer(gpu, "normals of Gr", c.normals)?;
        let cells = storage_buffer(gpu, "listed cells", 2 * c.cells)?;
        let out = storage_buffer(gpu, "transfer vectors T", COEFFS * c.out)?;
        let common = [
            (0, &self.params),
            (1, &views),
            (2, &depth),
            (3, &normals),
            (4, &self.omega),
            (5, &self.weights),
            (6, &self.offsets),
            (8, &out),
        ];
        let image = self.image.bind_at(gpu, &common);
        let mut listed = common.to_vec();
        listed.push((7, &cells));
        let at = self.at.bind_at(gpu, &listed);
        Ok(FrameBuffers {
            capacity: c,
            views,
            depth,
            normals,
            cells,
            out,
            image,
            at,
        })
    }
}

/// Gr and `aux` as the shader reads them: the views (Gr first, as `RadianceTransfer::occluders`
/// orders them), every depth image one after another, Gr's normals as x y z triples.
fn frame_data(gr: &GBuffer, aux: &[GBuffer]) -> FrameData {
    let mut views = Vec::with_capacity(1 + aux.len());
    let mut depth = Vec::new();
    for buffer in std::iter::once(gr).chain(aux) {
        views.push(View::new(buffer, depth.len() as u32));
        depth.extend_from_slice(buffer.depth.as_slice());
    }
    let normals = gr
        .normals
        .as_slice()
        .iter()
        .flat_map(|n| [n.x, n.y, n.z])
        .collect();
    FrameData {
        views,
        depth,
        normals,
    }
}

#[cfg(test)]
mod tests;
