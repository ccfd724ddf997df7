//! QoS per topic class. Camera streams use ROS's sensor-data profile (best effort, keep last 5),
//! as openni2_camera and every driver do: a late frame is worth less than the next one. Stage
//! outputs that a consumer must not miss (G-buffers, light estimates) are reliable with a short
//! history, so a slow stage drops old frames instead of blocking the producer. Calibration and
//! ground truth that a late joiner needs are transient-local.
use r2r::QosProfile;

/// Camera images and camera_info from the sensor driver.
pub const fn sensor_data() -> QosProfile {
    QosProfile::sensor_data()
}

/// Per-frame stage outputs (G-buffers, light estimates, poses, the AR frame).
pub const fn stage_output() -> QosProfile {
    QosProfile::default().keep_last(5).reliable().volatile()
}

/// Latched data: the last value is delivered to subscribers that join later.
pub const fn latched() -> QosProfile {
    QosProfile::default().keep_last(1).reliable().transient_local()
}
