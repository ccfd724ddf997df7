//! arlight-gpu: what every WGSL compute twin shares (no ROS). A heavy kernel of a stage has a CPU
//! implementation in Rust (the reference) and a WGSL one in the top-level `shaders/` folder; this
//! crate holds the plumbing the WGSL side needs, so a stage's GPU module is only its buffers and
//! dispatches.
//!
//! - [`backend`]: [`Backend`], the `backend: cpu | wgpu` key a stage config carries.
//! - [`context`]: [`GpuContext`], the one adapter/device/queue of the process, from the
//!   environment (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`), created once.
//! - [`buffer`]: storage buffers, upload and readback.
//! - [`kernel`]: [`Kernel`], a compute pipeline built from WGSL source, and its dispatch.
//! - [`constants`]: [`with_constants`], the constants a kernel shares with its CPU twin, declared
//!   in front of its source from their Rust definitions.
//! - [`layout`]: [`wgsl_struct_layout`], a WGSL struct's size and member offsets, so a test can
//!   hold a `#[repr(C)]` bytemuck struct to the struct the shader declares.
//! - [`error`]: [`GpuError`], what can go wrong, each naming the fix.
//!
//! On machines without a GPU, wgpu runs on Mesa's lavapipe (software Vulkan): see
//! `/work/shared/wgpu-on-cpu.md` and docs/gpu.md.
pub mod backend;
pub mod buffer;
pub mod constants;
pub mod context;
pub mod error;
pub mod kernel;
pub mod layout;

pub use backend::Backend;
pub use buffer::{read_f32, read_into, storage_buffer, uniform_buffer, upload};
/// bytemuck, for the `#[repr(C)]` param structs uploaded as uniforms.
pub use bytemuck;
pub use constants::with_constants;
pub use context::GpuContext;
pub use error::GpuError;
pub use kernel::Kernel;
pub use layout::{wgsl_struct_layout, WgslStruct};
/// The wgpu this crate is built on (30.0.2), so stage crates name the same types.
pub use wgpu;
