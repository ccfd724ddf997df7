//! arlight-ros: everything that touches r2r. Stage libraries know nothing of ROS; this crate
//! converts between their types and ROS messages, picks QoS, reads parameters, and runs a stage as
//! a node (nvblox_ros's role for nvblox).
pub mod convert;
pub mod params;
pub mod qos;

/// The r2r this crate was built against, so node code uses exactly the same bindings.
pub use r2r;
