//! Conversion between arlight-core types and ROS messages. Incoming messages are untrusted: every
//! `*_from_msg` validates sizes, encodings and values and returns a [`ConvertError`] that names the
//! field and the fix, so a node logs it and keeps serving instead of panicking.
mod camera_info;
mod compressed;
mod gbuffer;
mod image;
mod light;
mod light_view;
mod pose;
mod status;
mod time;

pub use camera_info::{camera_info_from_msg, camera_info_msg};
pub use compressed::{compressed_from_color, image_from_compressed, JPEG_QUALITY};
pub use gbuffer::{gbuffer_array_from_msg, gbuffer_array_msg, gbuffer_from_msg, gbuffer_msg};
pub use image::{color_from_msg, color_msg, depth_from_msg, depth_m_msg, depth_mm_msg, mono_msg};
pub use light::{dominant_direction_msg, light_from_msg, light_msg};
pub use light_view::{illuminance_msg, light_frame_tf, marker_msg, MARKER_ID, MARKER_NS};
pub use pose::{
    pose_from_msg, pose_msg, pose_stamped_msg, se3_from_transform, tf_message, transform_msg,
};
pub use status::tracking_status_msg;
pub use time::{header, stamp_from_time, time_from_stamp};

/// Why a message could not be turned into a stage input.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConvertError {
    #[error("{topic_type}: encoding `{got}` is not supported; publish one of {supported}")]
    Encoding {
        topic_type: &'static str,
        got: String,
        supported: &'static str,
    },
    #[error("{topic_type}: `{field}` holds {got} elements but {width}x{height} needs {expected}")]
    Size {
        topic_type: &'static str,
        field: &'static str,
        width: u32,
        height: u32,
        expected: usize,
        got: usize,
    },
    #[error("{topic_type}: format `{format}`: {reason}")]
    Decode {
        topic_type: &'static str,
        format: String,
        reason: String,
    },
    #[error("{topic_type}: `{field}` = {value} is impossible: {fix}")]
    Value {
        topic_type: &'static str,
        field: &'static str,
        value: String,
        fix: &'static str,
    },
}

/// Checks an array length against `per_pixel` entries per pixel of a width×height image.
pub(crate) fn check_len(
    topic_type: &'static str,
    field: &'static str,
    width: u32,
    height: u32,
    per_pixel: usize,
    got: usize,
) -> Result<(), ConvertError> {
    let expected = width as usize * height as usize * per_pixel;
    if got == expected {
        Ok(())
    } else {
        Err(ConvertError::Size {
            topic_type,
            field,
            width,
            height,
            expected,
            got,
        })
    }
}
