//! Fusion's tracking result → arlight_msgs/TrackingStatus (fusion/status, one per depth frame):
//! the status as the message's constants, the final ICP alignment behind it (zeros when the
//! frame was bootstrapped), whether the frame went into V, and whether an auxiliary set of its
//! stamp follows on fusion/aux_gbuffers (what the illumination node and the compositor wait on).
use arlight_fusion::{IcpResult, TrackingStatus};
use r2r::arlight_msgs::msg;
use r2r::builtin_interfaces::msg::Time;
use r2r::std_msgs::msg::Header;

/// The message's constant for `status`.
fn status_code(status: TrackingStatus) -> u8 {
    // r2r gives each constant a type of its own: cast each.
    match status {
        TrackingStatus::Bootstrapped => msg::TrackingStatus::BOOTSTRAPPED as u8,
        TrackingStatus::Tracking => msg::TrackingStatus::TRACKING as u8,
        TrackingStatus::Degenerate => msg::TrackingStatus::DEGENERATE as u8,
        TrackingStatus::Lost => msg::TrackingStatus::LOST as u8,
        TrackingStatus::Relocalised => msg::TrackingStatus::RELOCALISED as u8,
    }
}

/// The status of the depth frame stamped `stamp`, in the world frame `frame_id`.
pub fn tracking_status_msg(
    status: TrackingStatus,
    icp: Option<&IcpResult>,
    aux_updated: bool,
    stamp: Time,
    frame_id: &str,
) -> msg::TrackingStatus {
    msg::TrackingStatus {
        header: Header {
            stamp,
            frame_id: frame_id.to_owned(),
        },
        status: status_code(status),
        rmse: icp.map_or(0.0, |r| r.rmse),
        inlier_ratio: icp.map_or(0.0, |r| r.inlier_ratio),
        condition: icp.map_or(0.0, |r| r.condition),
        integrated: status.integrates(),
        aux_updated,
    }
}
