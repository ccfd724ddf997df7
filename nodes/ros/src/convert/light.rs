//! arlight_msgs/LightEstimate ↔ core LightEstimate, and the Vector3Stamped dominant direction.
use super::{header, stamp_from_time, ConvertError};
use arlight_core::sh::{BANDS, COEFFS};
use arlight_core::{LightEstimate, LightValidity};
use glam::Vec3;
use r2r::arlight_msgs::msg::LightEstimate as LightMsg;
use r2r::geometry_msgs::msg::{Vector3, Vector3Stamped};

const TYPE: &str = "arlight_msgs/LightEstimate";

fn vec3(v: Vec3) -> Vector3 {
    Vector3 {
        x: v.x as f64,
        y: v.y as f64,
        z: v.z as f64,
    }
}

fn unit(field: &'static str, v: &Vector3) -> Result<Vec3, ConvertError> {
    let d = Vec3::new(v.x as f32, v.y as f32, v.z as f32);
    match d.try_normalize() {
        Some(u) if d.is_finite() => Ok(u),
        _ => Err(ConvertError::Value {
            topic_type: TYPE,
            field,
            value: format!("({}, {}, {})", v.x, v.y, v.z),
            fix: "a direction must be finite and non-zero",
        }),
    }
}

/// The message of an estimate; `world_frame` and `camera_frame` name the frames of the two directions.
pub fn light_msg(l: &LightEstimate, world_frame: &str, camera_frame: &str) -> LightMsg {
    LightMsg {
        header: header(l.stamp, world_frame),
        sh_bands: BANDS as u8,
        sh_coefficients: l.sh_world.to_vec(),
        ambient_sh_rgb: l.ambient_sh_rgb.to_vec(),
        dominant_direction: vec3(l.dominant_direction_world),
        camera_frame_id: camera_frame.to_owned(),
        dominant_direction_camera: vec3(l.dominant_direction_camera),
        intensity: l.intensity,
        intensity_rgb: l.intensity_rgb.to_vec(),
        ambient_sh_coefficients: l.ambient_sh_world.to_vec(),
        residual: l.residual,
        confidence: l.confidence,
        validity: validity_code(l.validity),
        sample_count: l.sample_count,
    }
}

/// The estimate of a message; refuses band counts we do not use and NaN anywhere.
pub fn light_from_msg(m: &LightMsg) -> Result<LightEstimate, ConvertError> {
    if m.sh_bands as usize != BANDS
        || m.sh_coefficients.len() != COEFFS
        || m.ambient_sh_coefficients.len() != COEFFS
    {
        return Err(ConvertError::Value {
            topic_type: TYPE,
            field: "sh_coefficients",
            value: format!(
                "{} bands, {} coefficients, {} ambient coefficients",
                m.sh_bands,
                m.sh_coefficients.len(),
                m.ambient_sh_coefficients.len()
            ),
            fix: "arlight uses 4 bands = 16 coefficients",
        });
    }
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    if !finite(&m.sh_coefficients)
        || !finite(&m.ambient_sh_coefficients)
        || !finite(&m.intensity_rgb)
        || m.intensity_rgb.len() != 3
        || !finite(&m.ambient_sh_rgb)
        || m.ambient_sh_rgb.len() != 27
    {
        return Err(ConvertError::Value {
            topic_type: TYPE,
            field: "sh_coefficients",
            value: "non-finite values, ambient_sh_rgb not 27 long or intensity_rgb not 3".into(),
            fix: "publish finite SH coefficients",
        });
    }
    if !(0.0..=1.0).contains(&m.confidence) {
        return Err(ConvertError::Value {
            topic_type: TYPE,
            field: "confidence",
            value: m.confidence.to_string(),
            fix: "confidence is in [0, 1]",
        });
    }
    Ok(LightEstimate {
        stamp: stamp_from_time(&m.header.stamp),
        sh_world: std::array::from_fn(|i| m.sh_coefficients[i]),
        ambient_sh_rgb: std::array::from_fn(|i| m.ambient_sh_rgb[i]),
        dominant_direction_world: unit("dominant_direction", &m.dominant_direction)?,
        dominant_direction_camera: unit("dominant_direction_camera", &m.dominant_direction_camera)?,
        intensity: m.intensity,
        intensity_rgb: std::array::from_fn(|i| m.intensity_rgb[i]),
        ambient_sh_world: std::array::from_fn(|i| m.ambient_sh_coefficients[i]),
        residual: m.residual,
        confidence: m.confidence,
        validity: validity_of(m.validity)?,
        sample_count: m.sample_count,
    })
}

/// The message's code of `v` (the constants of LightEstimate.msg).
fn validity_code(v: LightValidity) -> u8 {
    match v {
        LightValidity::NotYet => LightMsg::NOT_YET as u8,
        LightValidity::Valid => LightMsg::VALID as u8,
        LightValidity::LostTracking => LightMsg::LOST_TRACKING as u8,
    }
}

/// The validity of a message's code; an unknown code is refused.
fn validity_of(code: u8) -> Result<LightValidity, ConvertError> {
    [
        LightValidity::NotYet,
        LightValidity::Valid,
        LightValidity::LostTracking,
    ]
    .into_iter()
    .find(|&v| validity_code(v) == code)
    .ok_or(ConvertError::Value {
        topic_type: TYPE,
        field: "validity",
        value: code.to_string(),
        fix: "validity is NOT_YET (0), VALID (1) or LOST_TRACKING (2)",
    })
}

/// The `illumination/dominant_direction` message: toward the light, in the world frame.
pub fn dominant_direction_msg(l: &LightEstimate, world_frame: &str) -> Vector3Stamped {
    Vector3Stamped {
        header: header(l.stamp, world_frame),
        vector: vec3(l.dominant_direction_world),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::Stamp;

    pub(crate) fn sample() -> LightEstimate {
        LightEstimate {
            stamp: Stamp::from_secs_f64(1700000000.5),
            sh_world: std::array::from_fn(|i| i as f32 * 0.1),
            ambient_sh_rgb: std::array::from_fn(|i| i as f32),
            dominant_direction_world: Vec3::new(0.0, 0.6, 0.8),
            dominant_direction_camera: Vec3::new(0.0, -1.0, 0.0),
            intensity: 40.0,
            intensity_rgb: [44.0, 40.0, 30.0],
            ambient_sh_world: std::array::from_fn(|i| 0.5 - i as f32 * 0.01),
            residual: 0.02,
            confidence: 0.9,
            validity: LightValidity::Valid,
            sample_count: 1234,
        }
    }

    #[test]
    fn round_trip_and_validation() {
        let l = sample();
        let m = light_msg(&l, "world", "cam");
        assert_eq!(m.ambient_sh_rgb.len(), 27);
        let back = light_from_msg(&m).unwrap();
        assert_eq!(back.sh_world, l.sh_world);
        assert_eq!(back.ambient_sh_world, l.ambient_sh_world);
        assert_eq!(back.intensity_rgb, l.intensity_rgb);
        for v in [
            LightValidity::NotYet,
            LightValidity::Valid,
            LightValidity::LostTracking,
        ] {
            let m = light_msg(
                &LightEstimate {
                    validity: v,
                    ..l.clone()
                },
                "world",
                "cam",
            );
            assert_eq!(light_from_msg(&m).unwrap().validity, v);
        }
        assert_eq!(m.validity, 1, "VALID is 1 in LightEstimate.msg");
        let mut bad = m.clone();
        bad.validity = 3;
        assert!(light_from_msg(&bad)
            .unwrap_err()
            .to_string()
            .contains("LOST_TRACKING (2)"));
        assert_eq!(back.stamp, l.stamp);
        assert!(
            back.dominant_direction_world
                .distance(l.dominant_direction_world)
                < 1e-6
        );
        let mut bad = m.clone();
        bad.sh_coefficients.pop();
        assert!(light_from_msg(&bad)
            .unwrap_err()
            .to_string()
            .contains("16 coefficients"));
        let mut bad = m.clone();
        bad.confidence = f32::NAN;
        assert!(light_from_msg(&bad).is_err());
        let mut bad = m;
        bad.dominant_direction = Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        };
        assert!(light_from_msg(&bad).is_err());
    }
}
