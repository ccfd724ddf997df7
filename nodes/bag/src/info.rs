//! `arlight bag info`: the summary `ros2 bag info` prints (rosbag2_py's `format_bag_meta_data`),
//! from metadata.yaml and the files' sizes. Times are printed in UTC, so the output does not
//! depend on the machine's time zone.
use crate::metadata::BagMetadata;
use std::fmt::Write as _;
use std::path::Path;

/// The ros2 bag info text of `metadata` for the bag in `dir`.
pub fn format_info(metadata: &BagMetadata, dir: &Path) -> String {
    const INDENT: &str = "                   ";
    let mut out = String::new();
    let size: u64 = metadata
        .relative_file_paths
        .iter()
        .filter_map(|f| std::fs::metadata(dir.join(f)).ok())
        .map(|m| m.len())
        .sum();
    let files = metadata.relative_file_paths.join(&format!("\n{INDENT}"));
    let (start, end) = (
        metadata.starting_time.nanoseconds_since_epoch,
        metadata.end_time(),
    );
    let _ = writeln!(out, "\nFiles:             {files}");
    let _ = writeln!(out, "Bag size:          {}", format_size(size));
    let _ = writeln!(out, "Storage id:        {}", metadata.storage_identifier);
    let _ = writeln!(out, "ROS Distro:        {}", metadata.ros_distro);
    let _ = writeln!(
        out,
        "Duration:          {}s",
        seconds(metadata.duration.nanoseconds)
    );
    let _ = writeln!(
        out,
        "Start:             {} ({})",
        utc(start),
        seconds(start)
    );
    let _ = writeln!(out, "End:               {} ({})", utc(end), seconds(end));
    let _ = writeln!(out, "Messages:          {}", metadata.message_count);
    let topics: Vec<String> = metadata
        .topics_with_message_count
        .iter()
        .map(|t| {
            format!(
                "Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
                t.topic_metadata.name,
                t.topic_metadata.type_name,
                t.message_count,
                t.topic_metadata.serialization_format
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "Topic information: {}",
        topics.join(&format!("\n{INDENT}"))
    );
    let _ = writeln!(out, "Service:           0");
    let _ = writeln!(out, "Service information: ");
    out
}

/// rosbag2's `format_file_size`: B, KiB, MiB, GiB, TiB with one decimal.
pub fn format_size(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// `s.nnnnnnnnn`.
pub(crate) fn seconds(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

/// `Mon DD YYYY HH:MM:SS.nnnnnnnnn` in UTC (ros2 bag info's layout).
fn utc(ns: u64) -> String {
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let secs = ns / 1_000_000_000;
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{} {:2} {y} {:02}:{:02}:{:02}.{:09}",
        MONTHS[(m - 1) as usize],
        d,
        rem / 3600,
        rem % 3600 / 60,
        rem % 60,
        ns % 1_000_000_000
    )
}

/// rosbag2's default bag folder name for a recording started at `ns` (in UTC here):
/// `rosbag2_YYYY_MM_DD-HH_MM_SS`.
pub fn default_bag_name(ns: u64) -> String {
    let secs = ns / 1_000_000_000;
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "rosbag2_{y}_{m:02}_{d:02}-{:02}_{:02}_{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Days since 1970-01-01 → (year, month 1-12, day 1-31), Howard Hinnant's algorithm.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_sizes_and_seconds_as_ros2_bag_info_prints_them() {
        assert_eq!(utc(0), "Jan  1 1970 00:00:00.000000000");
        // 2024-06-10T08:13:20.123456789Z
        assert_eq!(
            utc(1_718_007_200_123_456_789),
            "Jun 10 2024 08:13:20.123456789"
        );
        // A leap day.
        assert_eq!(
            utc(951_782_400 * 1_000_000_000),
            "Feb 29 2000 00:00:00.000000000"
        );
        assert_eq!(format_size(512), "512.0 B");
        assert_eq!(format_size(15 * 1024 + 512), "15.5 KiB");
        assert_eq!(format_size(3 * 1024 * 1024 * 1024), "3.0 GiB");
        assert_eq!(seconds(2_999_823_150), "2.999823150");
        assert_eq!(
            default_bag_name(1_718_007_200_123_456_789),
            "rosbag2_2024_06_10-08_13_20"
        );
    }
}
