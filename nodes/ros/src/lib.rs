//! arlight-ros: everything that touches r2r. Stage libraries know nothing of ROS; this crate
//! converts between their types and ROS messages, picks QoS, reads parameters, and runs a stage as
//! a node (nvblox_ros's role for nvblox).
pub mod aux_gate;
pub mod bag;
pub mod camera_input;
pub mod compositor_node;
pub mod convert;
pub mod depth_filter_node;
pub mod diagnostics;
pub mod driver;
pub mod fusion_node;
pub mod fusion_outputs;
pub mod illumination_node;
pub mod intake;
pub mod lifecycle;
pub mod light_outputs;
pub mod local;
pub mod params;
pub mod qos;
pub mod runner;
pub mod sensor_gates;
pub mod sensor_node;
pub mod sync;

/// The r2r this crate was built against, so node code uses exactly the same bindings.
pub use r2r;
