//! Frame ids (REP 103/105). The world frame is z up, metres; camera frames are optical frames
//! (x right, y down, z forward), as REP 103 asks for `*_optical_frame`.

/// The fixed world frame the volume V and all poses live in (REP 105 calls it `map`/`odom`; we
/// publish one tracked frame, so one name).
pub const WORLD: &str = "world";
/// The color camera's optical frame. Depth is registered to color, so it is also the depth frame.
pub const CAMERA_OPTICAL: &str = "camera_color_optical_frame";
/// The frame that faces the estimated light: a child of the camera optical frame at its origin,
/// +x toward the light (REP 103's x forward for a frame without the `_optical` suffix, and
/// sensor_msgs/Illuminance's rule that +x points toward the source). See [`crate::light_view`].
pub const LIGHT_DOMINANT: &str = "light_dominant";
