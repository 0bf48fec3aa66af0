//! `builtin_interfaces`: Time and Duration.

use serde::{Deserialize, Serialize};

const NANOS_PER_SEC: i64 = 1_000_000_000;

/// Splits nanoseconds into (sec, nanosec) with `0 <= nanosec < 1e9`, saturating `sec` to `i32`.
fn split_nanos(nanos: i64) -> (i32, u32) {
    let sec = nanos.div_euclid(NANOS_PER_SEC);
    let nanosec = nanos.rem_euclid(NANOS_PER_SEC);
    if sec > i64::from(i32::MAX) {
        (i32::MAX, (NANOS_PER_SEC - 1) as u32)
    } else if sec < i64::from(i32::MIN) {
        (i32::MIN, 0)
    } else {
        (sec as i32, nanosec as u32)
    }
}

/// Converts seconds to nanoseconds, rounding to the nearest nanosecond and saturating;
/// NaN gives 0.
fn secs_f64_to_nanos(secs: f64) -> i64 {
    if secs.is_nan() {
        return 0;
    }
    let nanos = (secs * 1e9).round();
    if nanos >= i64::MAX as f64 {
        i64::MAX
    } else if nanos <= i64::MIN as f64 {
        i64::MIN
    } else {
        nanos as i64
    }
}

/// `builtin_interfaces/msg/Time`: a point in time (ROS time, usually since the Unix epoch).
///
/// `nanosec` is always in `[0, 1e9)`; times before the epoch have a negative `sec`.
#[derive(
    Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default,
)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second, `[0, 1e9)`.
    pub nanosec: u32,
}

impl Time {
    /// Builds a time from its two fields.
    pub const fn new(sec: i32, nanosec: u32) -> Self {
        Self { sec, nanosec }
    }

    /// From nanoseconds (e.g. a bag's log time); `sec` saturates at the `i32` range (year 2038).
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// Total nanoseconds.
    pub fn to_nanos(&self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
    }

    /// From seconds (rounded to the nearest nanosecond).
    pub fn from_secs_f64(secs: f64) -> Self {
        Self::from_nanos(secs_f64_to_nanos(secs))
    }

    /// Seconds as `f64`.
    pub fn to_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// The current system (wall-clock) time.
    pub fn now() -> Self {
        let nanos = match std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
            Ok(d) => i64::try_from(d.as_nanos()).unwrap_or(i64::MAX),
            Err(e) => -i64::try_from(e.duration().as_nanos()).unwrap_or(i64::MAX),
        };
        Self::from_nanos(nanos)
    }
}

impl_ros_message!(
    Time,
    "builtin_interfaces",
    "msg",
    "Time",
    "int32 sec\nuint32 nanosec\n",
    []
);

/// `builtin_interfaces/msg/Duration`: a signed time span.
///
/// `nanosec` is always in `[0, 1e9)`; negative durations have a negative `sec`
/// (-0.25 s is `sec = -1, nanosec = 750_000_000`).
#[derive(
    Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default,
)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, `[0, 1e9)`, added to `sec`.
    pub nanosec: u32,
}

impl Duration {
    /// Builds a duration from its two fields.
    pub const fn new(sec: i32, nanosec: u32) -> Self {
        Self { sec, nanosec }
    }

    /// From nanoseconds; `sec` saturates at the `i32` range.
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// Total nanoseconds.
    pub fn to_nanos(&self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
    }

    /// From seconds (rounded to the nearest nanosecond, saturating; NaN gives zero).
    pub fn from_secs_f64(secs: f64) -> Self {
        Self::from_nanos(secs_f64_to_nanos(secs))
    }

    /// Seconds as `f64`.
    pub fn to_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

impl From<std::time::Duration> for Duration {
    fn from(d: std::time::Duration) -> Self {
        Self::from_nanos(i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
    }
}

impl_ros_message!(
    Duration,
    "builtin_interfaces",
    "msg",
    "Duration",
    "int32 sec\nuint32 nanosec\n",
    []
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_nanos_round_trip() {
        for n in [
            0i64,
            1,
            999_999_999,
            1_000_000_000,
            1_700_000_000_123_456_789,
            -1,
            -1_500_000_000,
        ] {
            let t = Time::from_nanos(n);
            assert!(t.nanosec < 1_000_000_000);
            assert_eq!(t.to_nanos(), n, "{n}");
        }
        assert_eq!(Time::from_nanos(-1), Time::new(-1, 999_999_999));
        assert_eq!(Time::from_nanos(i64::MAX).sec, i32::MAX);
        assert_eq!(Time::from_nanos(i64::MIN), Time::new(i32::MIN, 0));
    }

    #[test]
    fn duration_secs() {
        assert_eq!(Duration::from_secs_f64(1.5), Duration::new(1, 500_000_000));
        assert_eq!(
            Duration::from_secs_f64(-0.25),
            Duration::new(-1, 750_000_000)
        );
        assert_eq!(Duration::from_secs_f64(f64::NAN), Duration::default());
        assert_eq!(Duration::from_secs_f64(1e30).sec, i32::MAX);
        assert_eq!(
            Duration::from_secs_f64(0.999_999_999_9),
            Duration::new(1, 0)
        );
        assert!((Duration::new(2, 250_000_000).to_secs_f64() - 2.25).abs() < 1e-12);
        assert_eq!(
            Duration::from(std::time::Duration::from_millis(1500)),
            Duration::new(1, 500_000_000)
        );
        assert!((Time::from_secs_f64(1.25).to_secs_f64() - 1.25).abs() < 1e-12);
        assert!(Time::now().sec > 1_600_000_000);
    }
}
