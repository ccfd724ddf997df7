//! Stamps: the pipeline carries seconds as f64 (TUM timestamps); ROS carries sec + nanosec.
use r2r::builtin_interfaces::msg::Time;
use r2r::std_msgs::msg::Header;

/// Seconds → ROS time, rounding to the nearest nanosecond (TUM's 6 decimals survive exactly).
pub fn time_from_stamp(stamp: f64) -> Time {
    let total_ns = (stamp * 1e9).round() as i128;
    let sec = total_ns.div_euclid(1_000_000_000) as i32;
    let nanosec = total_ns.rem_euclid(1_000_000_000) as u32;
    Time { sec, nanosec }
}

/// ROS time → seconds.
pub fn stamp_from_time(t: &Time) -> f64 {
    t.sec as f64 + t.nanosec as f64 * 1e-9
}

/// A header with this stamp and frame id.
pub fn header(stamp: f64, frame_id: &str) -> Header {
    Header {
        stamp: time_from_stamp(stamp),
        frame_id: frame_id.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tum_stamps_survive_the_round_trip() {
        for s in [1700000000.033333, 0.0, 12.5, 1700000000.999999] {
            let t = time_from_stamp(s);
            assert!(t.nanosec < 1_000_000_000);
            assert!((stamp_from_time(&t) - s).abs() < 1e-6, "{s}");
        }
        assert_eq!(
            time_from_stamp(1.25),
            Time {
                sec: 1,
                nanosec: 250_000_000
            }
        );
    }
}
