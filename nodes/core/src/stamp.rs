//! A frame's time stamp as integer nanoseconds, the resolution of ROS's
//! `builtin_interfaces/Time` (sec + nanosec): from the sensor's message through every stage and
//! back into each output's header, so outputs carry their input's stamp bit for bit and stages
//! pair messages by exact equality. Seconds as f64 hold only ~240 ns at today's epoch (2⁵³ ns is
//! 104 days), so two stamps a few hundred nanoseconds apart would be one; they appear only where
//! the maths needs a duration ([`Stamp::seconds_since`]) and in files written for people and
//! tools (TUM lists, results.json), as seconds.
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

const NANOS_PER_SECOND: i64 = 1_000_000_000;

/// Nanoseconds since the epoch of the clock that stamped the frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Stamp(i64);

/// A stamp that cannot be read.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error(
    "`{0}` is not a time stamp in seconds (digits with at most 9 decimals, e.g. 1305031102.175304)"
)]
pub struct StampParseError(String);

impl Stamp {
    pub const fn from_nanos(nanos: i64) -> Self {
        Self(nanos)
    }

    pub const fn nanos(self) -> i64 {
        self.0
    }

    /// The host's clock now (Unix time), for sources that stamp frames as they take them.
    pub fn now() -> Self {
        let since = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self(since.as_nanos() as i64)
    }

    /// ROS's (sec, nanosec).
    pub const fn from_sec_nanosec(sec: i32, nanosec: u32) -> Self {
        Self(sec as i64 * NANOS_PER_SECOND + nanosec as i64)
    }

    /// ROS's (sec, nanosec): nanosec in [0, 10⁹), sec rounded down (negative stamps too).
    pub const fn sec_nanosec(self) -> (i32, u32) {
        (
            self.0.div_euclid(NANOS_PER_SECOND) as i32,
            self.0.rem_euclid(NANOS_PER_SECOND) as u32,
        )
    }

    /// Seconds rounded to the nearest nanosecond of the f64 (whole seconds and fraction apart,
    /// so the product does not round at 2⁵³); not finite → 0, beyond ±292 years saturated (a
    /// file's number must not overflow).
    pub fn from_secs_f64(seconds: f64) -> Self {
        if !seconds.is_finite() {
            return Self(0);
        }
        let whole = seconds.floor();
        let fraction = ((seconds - whole) * 1e9).round() as i64;
        Self(
            (whole as i64)
                .saturating_mul(NANOS_PER_SECOND)
                .saturating_add(fraction),
        )
    }

    /// Seconds, for people and for the maths of durations: the f64 nearest the stamp below
    /// 2⁵³ ns (104 days, where the decimal a file wrote parses to the same f64), whole seconds
    /// plus the fraction above.
    pub fn secs_f64(self) -> f64 {
        const EXACT: i64 = 1 << 53;
        if self.0.abs() < EXACT {
            return self.0 as f64 / 1e9;
        }
        let (sec, nanosec) = self.sec_nanosec();
        sec as f64 + nanosec as f64 / 1e9
    }

    /// Seconds from `earlier` to this stamp (negative when it is later), exact to the
    /// nanosecond before the conversion.
    pub fn seconds_since(self, earlier: Stamp) -> f64 {
        (self.0 as i128 - earlier.0 as i128) as f64 * 1e-9
    }

    /// This stamp moved by `seconds` (rounded to the nanosecond, saturated).
    pub fn plus_seconds(self, seconds: f64) -> Self {
        Self(self.0.saturating_add((seconds * 1e9).round() as i64))
    }

    /// A decimal number of seconds as TUM lists write it (`1305031102.175304`), read digit by
    /// digit, so no decimal is lost through f64; refused beyond what a ROS header's i32
    /// seconds carry (the year 2038), where the stamp could not come back from the graph.
    pub fn parse_seconds(text: &str) -> Result<Self, StampParseError> {
        let bad = || StampParseError(text.to_owned());
        let (negative, digits) = match text.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, text),
        };
        let (whole, fraction) = digits.split_once('.').unwrap_or((digits, ""));
        let is_digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
        if whole.is_empty() || !is_digits(whole) || !is_digits(fraction) || fraction.len() > 9 {
            return Err(bad());
        }
        let sec: i64 = whole
            .parse()
            .ok()
            .filter(|s| *s <= i32::MAX as i64)
            .ok_or_else(bad)?;
        let nanos: i64 = format!("{fraction:0<9}").parse().map_err(|_| bad())?;
        let total = sec
            .checked_mul(NANOS_PER_SECOND)
            .and_then(|s| s.checked_add(nanos))
            .ok_or_else(bad)?;
        Ok(Self(if negative { -total } else { total }))
    }
}

/// Seconds with six decimals, the TUM format (microseconds), or all nine where the stamp is
/// finer; `{:.N}` rounds to N decimals (at most 9).
impl fmt::Display for Stamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sign = if self.0 < 0 { "-" } else { "" };
        let abs = self.0.unsigned_abs();
        let decimals = match f.precision() {
            Some(p) => p.min(9),
            None if abs.is_multiple_of(1000) => 6,
            None => 9,
        };
        let unit = 10u64.pow(9 - decimals as u32);
        let units = (abs + unit / 2) / unit;
        let per_second = NANOS_PER_SECOND as u64 / unit;
        let (sec, fraction) = (units / per_second, units % per_second);
        match decimals {
            0 => write!(f, "{sign}{sec}"),
            d => write!(f, "{sign}{sec}.{fraction:0d$}"),
        }
    }
}

/// Seconds as a JSON number (results.json, the lights file): what a reader of the file expects.
impl Serialize for Stamp {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.secs_f64())
    }
}

impl<'de> Deserialize<'de> for Stamp {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        f64::deserialize(d).map(Self::from_secs_f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_time_survives_bit_for_bit() {
        for (sec, nanosec) in [(1_700_000_000, 123_456_789), (0, 0), (-1, 999_999_999)] {
            assert_eq!(
                Stamp::from_sec_nanosec(sec, nanosec).sec_nanosec(),
                (sec, nanosec)
            );
        }
        // Two stamps 10 ns apart stay two; as f64 seconds they are one.
        let (a, b) = (
            Stamp::from_sec_nanosec(1_700_000_000, 10),
            Stamp::from_sec_nanosec(1_700_000_000, 20),
        );
        assert_ne!(a, b);
        assert_eq!(a.secs_f64(), b.secs_f64());
        assert_eq!(b.seconds_since(a), 1e-8);
    }

    #[test]
    fn tum_seconds_parse_exactly_and_print_back() {
        let s = Stamp::parse_seconds("1305031102.175304").unwrap();
        assert_eq!(s.nanos(), 1_305_031_102_175_304_000);
        assert_eq!(s.to_string(), "1305031102.175304");
        assert_eq!(Stamp::parse_seconds("12").unwrap().to_string(), "12.000000");
        assert_eq!(
            Stamp::parse_seconds("1.000000001").unwrap().to_string(),
            "1.000000001"
        );
        assert_eq!(Stamp::parse_seconds("-0.5").unwrap().nanos(), -500_000_000);
        let fine = Stamp::from_nanos(1_999_999_999);
        assert_eq!(format!("{fine:.6}"), "2.000000");
        assert_eq!(format!("{fine:.3} {fine:.0}"), "2.000 2");
        for bad in [
            "",
            "x",
            "1.2.3",
            "1e9",
            "1.0000000001",
            ".5",
            "1,5",
            "2147483648",
        ] {
            assert!(Stamp::parse_seconds(bad).is_err(), "{bad}");
        }
        // An f64 near 1.7e9 s is within 120 ns of the decimal it was read from.
        let f = Stamp::from_secs_f64(1700000000.033333);
        assert!((f.nanos() - 1_700_000_000_033_333_000).abs() < 120, "{f}");
        assert_eq!(Stamp::from_secs_f64(-0.25).nanos(), -250_000_000);
        assert_eq!(Stamp::from_secs_f64(f64::NAN), Stamp::default());
        // Numbers no clock gives saturate instead of overflowing.
        assert_eq!(Stamp::from_secs_f64(1e300).nanos(), i64::MAX);
        let (lo, hi) = (Stamp::from_nanos(i64::MIN), Stamp::from_nanos(i64::MAX));
        assert!(hi.seconds_since(lo) > 1.8e10 && hi.plus_seconds(1.0) == hi);
    }

    #[test]
    fn json_carries_seconds() {
        let s = Stamp::parse_seconds("1700000000.5").unwrap();
        assert_eq!(serde_json::to_string(&s).unwrap(), "1700000000.5");
        assert_eq!(serde_json::from_str::<Stamp>("1700000000.5").unwrap(), s);
    }
}
