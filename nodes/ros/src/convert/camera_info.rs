//! sensor_msgs/CameraInfo for the registered pinhole camera (no distortion: depth is registered
//! to color and the sources we support deliver rectified images).
use super::{header, ConvertError};
use arlight_core::Intrinsics;
use arlight_core::Stamp;
use r2r::sensor_msgs::msg::CameraInfo;

const TYPE: &str = "sensor_msgs/CameraInfo";

/// CameraInfo with K, R = I, P = [K | 0], plumb_bob with zero D (REP 104's monocular case).
pub fn camera_info_msg(k: &Intrinsics, stamp: Stamp, frame_id: &str) -> CameraInfo {
    let km = k.k_matrix();
    CameraInfo {
        header: header(stamp, frame_id),
        height: k.height,
        width: k.width,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: km.to_vec(),
        r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: vec![
            km[0], 0.0, km[2], 0.0, 0.0, km[4], km[5], 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        ..Default::default()
    }
}

/// Intrinsics of a CameraInfo; refuses distortion we would silently ignore and impossible K.
pub fn camera_info_from_msg(m: &CameraInfo) -> Result<Intrinsics, ConvertError> {
    if m.k.len() != 9 {
        return Err(ConvertError::Value {
            topic_type: TYPE,
            field: "k",
            value: format!("{} elements", m.k.len()),
            fix: "K must be a row-major 3x3 matrix (9 elements)",
        });
    }
    if m.d.iter().any(|&d| d != 0.0) {
        return Err(ConvertError::Value {
            topic_type: TYPE,
            field: "d",
            value: format!("{:?}", m.d),
            fix: "arlight expects rectified images: rectify first (image_proc) or publish D = 0",
        });
    }
    let k: [f64; 9] = std::array::from_fn(|i| m.k[i]);
    Intrinsics::from_k_matrix(m.width, m.height, &k).map_err(|e| ConvertError::Value {
        topic_type: TYPE,
        field: "k",
        value: e.to_string(),
        fix: "publish a calibrated camera (fx, fy > 0, width and height set)",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_rejects_distortion() {
        let k = Intrinsics::kinect_vga();
        let m = camera_info_msg(&k, Stamp::from_secs_f64(3.5), "cam");
        assert_eq!(m.p[0], 525.0);
        assert_eq!(m.p[6], 239.5);
        assert_eq!(camera_info_from_msg(&m).unwrap(), k);
        let mut bad = m.clone();
        bad.d[0] = 0.1;
        assert!(camera_info_from_msg(&bad)
            .unwrap_err()
            .to_string()
            .contains("rectif"));
        let mut bad = m;
        bad.k[0] = 0.0;
        assert!(matches!(
            camera_info_from_msg(&bad),
            Err(ConvertError::Value { field: "k", .. })
        ));
    }
}
