//! The `backend` key of a stage's config section: which implementation of the stage's heavy
//! kernels runs. The CPU one (Rust + rayon) is the reference; the WGSL one runs through wgpu and
//! is held to it by tests.
use serde::{Deserialize, Serialize};

/// `backend: cpu | wgpu` in a parameter file (and the ROS parameter `backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Rust + rayon on the CPU: the reference implementation, the default.
    #[default]
    Cpu,
    /// The WGSL compute twins in `shaders/`, through wgpu (Vulkan; lavapipe without a GPU).
    Wgpu,
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Backend::Cpu => "cpu",
            Backend::Wgpu => "wgpu",
        })
    }
}
