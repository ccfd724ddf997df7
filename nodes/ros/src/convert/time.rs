//! Stamps: [`Stamp`] (integer nanoseconds) from message to stage and back, so every output
//! carries its input's header stamp bit for bit.
use arlight_core::Stamp;
use r2r::builtin_interfaces::msg::Time;
use r2r::std_msgs::msg::Header;

/// The ROS time of a stamp, exactly.
pub fn time_from_stamp(stamp: Stamp) -> Time {
    let (sec, nanosec) = stamp.sec_nanosec();
    Time { sec, nanosec }
}

/// The stamp of a ROS time, exactly (the inverse of [`time_from_stamp`]).
pub fn stamp_from_time(t: &Time) -> Stamp {
    Stamp::from_sec_nanosec(t.sec, t.nanosec)
}

/// A header with this stamp and frame id.
pub fn header(stamp: Stamp, frame_id: &str) -> Header {
    Header {
        stamp: time_from_stamp(stamp),
        frame_id: frame_id.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_time_round_trips_exactly() {
        for (sec, nanosec) in [(1_700_000_000, 33_333_333), (0, 0), (12, 500_000_001)] {
            let t = Time { sec, nanosec };
            assert_eq!(time_from_stamp(stamp_from_time(&t)), t);
        }
        let s = Stamp::parse_seconds("1.25").unwrap();
        assert_eq!(
            time_from_stamp(s),
            Time {
                sec: 1,
                nanosec: 250_000_000
            }
        );
    }
}
