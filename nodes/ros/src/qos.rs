//! QoS per topic class. Camera streams are reliable keep-last-10 by default, as openni2_camera
//! offers them (rclcpp's default profile, which every default subscriber matches), with ROS's
//! sensor-data profile (best effort) and a lossless keep-all profile by parameter. Stage
//! outputs that a consumer must not miss (G-buffers, light estimates) are reliable with a short
//! history, so a slow stage drops old frames instead of blocking the producer. Calibration and
//! ground truth that a late joiner needs are transient-local.
use r2r::QosProfile;

/// Camera images and camera_info from the sensor driver, per `sensor.qos`.
pub fn camera(q: arlight_sensor::CameraQos) -> QosProfile {
    use arlight_sensor::CameraQos;
    match q {
        CameraQos::Reliable => reliable(),
        CameraQos::SensorData => sensor_data(),
        CameraQos::Lossless => lossless(),
    }
}

/// rclcpp's default profile (reliable, keep last 10, volatile): what openni2_camera and
/// image_transport publish with, and what a subscriber with default QoS asks for.
pub fn reliable() -> QosProfile {
    QosProfile::default().keep_last(10).reliable().volatile()
}

/// ROS's sensor-data profile (best effort, keep last 5): a late frame is worth less than the next.
pub const fn sensor_data() -> QosProfile {
    QosProfile::sensor_data()
}

/// Per-frame stage outputs (G-buffers, light estimates, poses, the AR frame): reliable, and
/// transient-local with the last 5 kept, so a subscriber that matches a moment after the first
/// frame (a recorder, a late user node asking for transient-local) still receives it.
pub const fn stage_output() -> QosProfile {
    QosProfile::default()
        .keep_last(5)
        .reliable()
        .transient_local()
}

/// Camera topics of a recording played for processing (`sensor.qos: lossless`): reliable and
/// keep-all, so a slow subscriber delays the publisher instead of losing frames (DDS's own back
/// pressure). Not for live sensors, where the next frame is worth more than a late one.
pub fn lossless() -> QosProfile {
    QosProfile::default().keep_all().reliable().volatile()
}

/// Latched data: the last value is delivered to subscribers that join later.
pub const fn latched() -> QosProfile {
    QosProfile::default()
        .keep_last(1)
        .reliable()
        .transient_local()
}

/// The QoS a generic subscriber (echo, recorder, a stage's camera inputs) should request so that
/// it matches every current publisher and loses nothing it can avoid losing: reliable and
/// keep-all when all publishers are reliable, best effort keep-last otherwise; transient-local
/// when all publishers keep history for late joiners.
/// ros2cli's echo and rosbag2's recorder adapt to the publishers the same way.
/// `publishers` are the offered profiles (`Node::get_publishers_info_by_topic(..).qos_profile`).
pub fn matching(publishers: &[&QosProfile]) -> QosProfile {
    use r2r::qos::{DurabilityPolicy, ReliabilityPolicy};
    let all =
        |f: &dyn Fn(&QosProfile) -> bool| !publishers.is_empty() && publishers.iter().all(|p| f(p));
    let mut q = if all(&|p| p.reliability == ReliabilityPolicy::Reliable) {
        QosProfile::default().keep_all().reliable()
    } else {
        QosProfile::default().keep_last(5).best_effort()
    };
    if all(&|p| p.durability == DurabilityPolicy::TransientLocal) {
        q = q.transient_local();
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use r2r::qos::{DurabilityPolicy, ReliabilityPolicy};

    #[test]
    fn matching_follows_the_weakest_publisher() {
        let (sensor, stage, latch) = (sensor_data(), stage_output(), latched());
        assert_eq!(matching(&[&stage]).reliability, ReliabilityPolicy::Reliable);
        assert_eq!(
            matching(&[&lossless()]).history,
            r2r::qos::HistoryPolicy::KeepAll
        );
        assert_eq!(
            matching(&[&stage, &sensor]).reliability,
            ReliabilityPolicy::BestEffort
        );
        assert_eq!(
            matching(&[&latch]).durability,
            DurabilityPolicy::TransientLocal
        );
        assert_eq!(
            matching(&[&latch, &sensor]).durability,
            DurabilityPolicy::Volatile
        );
        assert_eq!(matching(&[]).reliability, ReliabilityPolicy::BestEffort);
    }
}
