//! Absolute time: the scenario epoch in UTC, with leap seconds.
//!
//! A run's times `t` are SI seconds from the scenario epoch `t₀` (the truth model integrates
//! in SI seconds, so `t` is a TAI interval). An instant is held as a TAI epoch
//! ([`hifitime::Epoch`], nanosecond resolution); UTC is only a labelling of it:
//!
//! ```text
//! TAI = UTC_label + ΔAT(UTC_label),      ΔAT ∈ {10, 11, …, 37} s since 1972-01-01
//! ```
//!
//! where `UTC_label` is the calendar label counted without leap seconds and `ΔAT` steps by
//! +1 s at the end of the UTC days IERS chose. During an inserted second the label reads
//! `23:59:60.x`. `ΔAT` comes from hifitime's leap-second table; the labelling itself is done
//! here because hifitime 4.3 switches `ΔAT` when the *TAI* calendar reaches the new UTC day,
//! `ΔAT_{k−1}` (10 to 36) seconds before the real leap second, and never writes `:60` (a
//! known upstream defect). Epochs before 1972-01-01 (no integer `ΔAT`) are refused.
//!
//! Text form ([`UtcEpoch::parse`], [`std::fmt::Display`]): ISO 8601 in UTC,
//! `YYYY-MM-DDThh:mm:ss[.f…]Z` with 1 to 9 fraction digits.

use std::fmt;
use std::str::FromStr;

use hifitime::leap_seconds::LatestLeapSeconds;
use hifitime::{Duration, Epoch, TimeScale};

/// The default scenario epoch, `2000-01-01T12:00:00Z`: noon UTC on 1 January 2000, 64.184 s
/// after J2000.0 (TT). The truth model has no Earth rotation, Sun, Moon or drag and its J2 is
/// symmetric about ECI z, so the epoch only labels times and never changes the dynamics.
pub const DEFAULT_EPOCH_UTC: &str = "2000-01-01T12:00:00Z";

/// Why a UTC epoch string or offset was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EpochError {
    /// Not of the form `YYYY-MM-DDThh:mm:ss[.f…]Z`.
    #[error("`{input}` is not a UTC epoch `YYYY-MM-DDThh:mm:ss[.fffffffff]Z`: {reason}")]
    Syntax {
        /// The text given.
        input: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A calendar field outside its range.
    #[error("`{input}`: {field} {value} is out of range ({range})")]
    Range {
        /// The text given (or the calendar fields).
        input: String,
        /// `month`, `day`, `hour`, `minute`, `second` or `nanosecond`.
        field: &'static str,
        /// The value found.
        value: u32,
        /// The allowed range.
        range: &'static str,
    },
    /// `…:60` at a time that is not an inserted leap second.
    #[error("`{input}`: second 60 exists only during an inserted leap second (23:59:60 at the end of a UTC day that had one)")]
    NotALeapSecond {
        /// The text given.
        input: String,
    },
    /// Before 1972-01-01T00:00:00Z, where UTC−TAI is not an integer number of seconds.
    #[error("`{input}`: before 1972-01-01T00:00:00Z UTC had no integer leap-second offset; use a later epoch")]
    BeforeLeapSeconds {
        /// The text given.
        input: String,
    },
    /// After year 9999 (the four-digit year of the text form).
    #[error("`{input}`: after year 9999")]
    AfterYear9999 {
        /// The text given.
        input: String,
    },
    /// An offset that is NaN, infinite or beyond ±10¹⁰ s.
    #[error("{t_s} s from the epoch is not a usable time (finite, |t| ≤ 1e10 s)")]
    Offset {
        /// The offset (s).
        t_s: f64,
    },
}

/// The UTC calendar label of an instant. `second` is 60 during an inserted leap second.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UtcCalendar {
    /// Year (1972 ..= 9999).
    pub year: i32,
    /// Month (1 ..= 12).
    pub month: u8,
    /// Day of the month (1 ..= 31).
    pub day: u8,
    /// Hour (0 ..= 23).
    pub hour: u8,
    /// Minute (0 ..= 59).
    pub minute: u8,
    /// Second (0 ..= 60).
    pub second: u8,
    /// Nanoseconds within the second (0 ..= 999 999 999).
    pub nanosecond: u32,
}

/// An instant, labelled in UTC (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct UtcEpoch {
    /// The instant, in TAI.
    tai: Epoch,
}

impl Default for UtcEpoch {
    /// [`DEFAULT_EPOCH_UTC`].
    fn default() -> Self {
        Self::parse(DEFAULT_EPOCH_UTC).expect("the default epoch is valid")
    }
}

/// The IERS leap seconds: `(T_k, ΔAT_k)` with `T_k` the UTC label (counted without leap
/// seconds from 1900-01-01, as hifitime's table does) at which `ΔAT_k` starts.
fn iers_steps() -> impl DoubleEndedIterator<Item = (Duration, Duration)> {
    LatestLeapSeconds::default()
        .filter(|l| l.announced_by_iers)
        .map(|l| {
            (
                Duration::from_total_nanoseconds(l.timestamp_tai_s as i128 * 1_000_000_000),
                Duration::from_total_nanoseconds(l.delta_at as i128 * 1_000_000_000),
            )
        })
}

/// The leap-free count of a calendar label (a TAI-scale calendar has no leap seconds).
fn label_count(c: &UtcCalendar, input: &str) -> Result<Duration, EpochError> {
    Epoch::maybe_from_gregorian(
        c.year,
        c.month,
        c.day,
        c.hour,
        c.minute,
        c.second.min(59),
        c.nanosecond,
        TimeScale::TAI,
    )
    .map(|e| e.to_tai_duration())
    .map_err(|_| EpochError::Range {
        input: input.to_string(),
        field: "day",
        value: u32::from(c.day),
        range: "a day of that month",
    })
}

fn one_second() -> Duration {
    Duration::from_total_nanoseconds(1_000_000_000)
}

impl UtcEpoch {
    /// Parse `YYYY-MM-DDThh:mm:ss[.f…]Z` (UTC; 1 to 9 fraction digits; `ss` may be 60 during a
    /// leap second).
    pub fn parse(s: &str) -> Result<Self, EpochError> {
        let c = parse_iso8601_utc(s)?;
        Self::from_utc_calendar_named(&c, s)
    }

    /// The instant of a UTC calendar label.
    pub fn from_utc_calendar(c: &UtcCalendar) -> Result<Self, EpochError> {
        let name = format!(
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:09}Z",
            c.year, c.month, c.day, c.hour, c.minute, c.second, c.nanosecond
        );
        Self::from_utc_calendar_named(c, &name)
    }

    fn from_utc_calendar_named(c: &UtcCalendar, input: &str) -> Result<Self, EpochError> {
        let range = |field, value: u32, range| EpochError::Range {
            input: input.to_string(),
            field,
            value,
            range,
        };
        if !(1..=12).contains(&c.month) {
            return Err(range("month", u32::from(c.month), "1 to 12"));
        }
        if c.day == 0 || c.day > 31 {
            return Err(range("day", u32::from(c.day), "1 to 31"));
        }
        if c.hour > 23 {
            return Err(range("hour", u32::from(c.hour), "0 to 23"));
        }
        if c.minute > 59 {
            return Err(range("minute", u32::from(c.minute), "0 to 59"));
        }
        if c.second > 60 {
            return Err(range("second", u32::from(c.second), "0 to 60"));
        }
        if c.nanosecond > 999_999_999 {
            return Err(range("nanosecond", c.nanosecond, "0 to 999999999"));
        }
        if c.year > 9999 {
            return Err(EpochError::AfterYear9999 {
                input: input.to_string(),
            });
        }
        if c.year < 1972 {
            return Err(EpochError::BeforeLeapSeconds {
                input: input.to_string(),
            });
        }
        let u = label_count(c, input)?;
        let tai = if c.second == 60 {
            // 23:59:60.x is valid iff a ΔAT step starts at the label one second after 23:59:59.
            let whole = label_count(
                &UtcCalendar {
                    nanosecond: 0,
                    ..*c
                },
                input,
            )?;
            let step = iers_steps().find(|(t_k, _)| *t_k == whole + one_second());
            match step {
                // TAI(23:59:60.x) = label(23:59:59.x) + ΔAT_{k−1} + 1 s = label + ΔAT_k.
                Some((_, delta_k)) => u + delta_k,
                None => {
                    return Err(EpochError::NotALeapSecond {
                        input: input.to_string(),
                    })
                }
            }
        } else {
            let delta = iers_steps()
                .rev()
                .find(|(t_k, _)| *t_k <= u)
                .map(|(_, d)| d)
                .ok_or_else(|| EpochError::BeforeLeapSeconds {
                    input: input.to_string(),
                })?;
            u + delta
        };
        Ok(Self {
            tai: Epoch::from_tai_duration(tai),
        })
    }

    /// The UTC calendar label (`second` = 60 during an inserted leap second).
    pub fn utc_calendar(&self) -> UtcCalendar {
        let tai = self.tai.to_tai_duration();
        // The last step whose leap second has begun: ΔAT_k starts (in TAI) at T_k + ΔAT_k, and
        // its inserted second occupies [T_k + ΔAT_k − 1 s, T_k + ΔAT_k).
        let first = iers_steps().next().expect("hifitime has IERS leap seconds");
        let (t_k, delta_k) = iers_steps()
            .rev()
            .find(|(t_k, d_k)| tai >= *t_k + *d_k - one_second())
            .unwrap_or(first);
        let in_leap = t_k != first.0 && tai < t_k + delta_k;
        let (year, month, day, hour, minute, second, nanosecond) =
            Epoch::from_tai_duration(tai - delta_k).to_gregorian(TimeScale::TAI);
        UtcCalendar {
            year,
            month,
            day,
            hour,
            minute,
            second: if in_leap { 60 } else { second },
            nanosecond,
        }
    }

    /// This instant plus `t_s` SI seconds, rounded to the nanosecond.
    pub fn plus_seconds(&self, t_s: f64) -> Result<Self, EpochError> {
        if !t_s.is_finite() || t_s.abs() > 1e10 {
            return Err(EpochError::Offset { t_s });
        }
        let ns = (t_s * 1e9).round() as i128;
        let tai = self.tai + Duration::from_total_nanoseconds(ns);
        let e = Self { tai };
        if e.tai < Self::first_utc().tai {
            return Err(EpochError::BeforeLeapSeconds {
                input: format!("{self} {t_s:+} s"),
            });
        }
        Ok(e)
    }

    /// The instant of a Unix time (s since 1970-01-01T00:00:00Z, leap seconds not counted:
    /// the UTC label read as a count). A Unix time inside an inserted leap second names the
    /// second after it.
    pub fn from_unix_seconds(unix_s: f64) -> Result<Self, EpochError> {
        if !unix_s.is_finite() || unix_s.abs() > 1e12 {
            return Err(EpochError::Offset { t_s: unix_s });
        }
        // 1900-01-01 → 1970-01-01: 25 567 days.
        let ns = (unix_s * 1e9).round() as i128 + 25_567 * 86_400 * 1_000_000_000;
        let (year, month, day, hour, minute, second, nanosecond) =
            Epoch::from_tai_duration(Duration::from_total_nanoseconds(ns)).to_gregorian_tai();
        Self::from_utc_calendar(&UtcCalendar {
            year,
            month,
            day,
            hour,
            minute,
            second,
            nanosecond,
        })
    }

    /// Now, from the system clock (a Unix clock, see [`UtcEpoch::from_unix_seconds`]).
    pub fn now() -> Result<Self, EpochError> {
        let unix_s = match std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
            Ok(d) => d.as_secs_f64(),
            Err(e) => -e.duration().as_secs_f64(),
        };
        Self::from_unix_seconds(unix_s)
    }

    /// SI seconds from `earlier` to `self`.
    pub fn seconds_since(&self, earlier: &Self) -> f64 {
        (self.tai - earlier.tai).to_seconds()
    }

    /// The instant as a hifitime TAI epoch.
    pub fn tai(&self) -> Epoch {
        self.tai
    }

    /// From a hifitime epoch in any time scale (converted by hifitime, which is exact between
    /// TAI, TT, GPST and the other uniform scales; a UTC-scale hifitime epoch carries its
    /// leap-second error near a leap second, see the [module docs](self)).
    pub fn from_epoch(epoch: Epoch) -> Self {
        Self {
            tai: epoch.to_time_scale(TimeScale::TAI),
        }
    }

    fn first_utc() -> Self {
        let (t0, d0) = iers_steps().next().expect("hifitime has IERS leap seconds");
        Self {
            tai: Epoch::from_tai_duration(t0 + d0),
        }
    }
}

impl fmt::Display for UtcEpoch {
    /// `YYYY-MM-DDThh:mm:ss[.f…]Z`, with the shortest fraction that is exact (none if whole);
    /// [`UtcEpoch::parse`] reads it back to the same instant.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.utc_calendar();
        write!(
            f,
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}",
            c.year, c.month, c.day, c.hour, c.minute, c.second
        )?;
        if c.nanosecond != 0 {
            let frac = format!("{:09}", c.nanosecond);
            write!(f, ".{}", frac.trim_end_matches('0'))?;
        }
        f.write_str("Z")
    }
}

impl FromStr for UtcEpoch {
    type Err = EpochError;
    fn from_str(s: &str) -> Result<Self, EpochError> {
        Self::parse(s)
    }
}

impl serde::Serialize for UtcEpoch {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for UtcEpoch {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = UtcEpoch;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a UTC epoch string such as \"2026-01-01T00:00:00Z\"")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<UtcEpoch, E> {
                UtcEpoch::parse(s).map_err(E::custom)
            }
        }
        d.deserialize_str(V)
    }
}

/// Strict `YYYY-MM-DDThh:mm:ss[.f{1,9}]Z`.
fn parse_iso8601_utc(s: &str) -> Result<UtcCalendar, EpochError> {
    let syntax = |reason| EpochError::Syntax {
        input: s.to_string(),
        reason,
    };
    let b = s.as_bytes();
    if !s.is_ascii() {
        return Err(syntax("non-ASCII character"));
    }
    if b.len() < 19 {
        return Err(syntax("too short"));
    }
    let digits = |from: usize, n: usize, what| -> Result<u32, EpochError> {
        let part = &b[from..from + n];
        if part.iter().all(u8::is_ascii_digit) {
            Ok(part
                .iter()
                .fold(0u32, |acc, d| acc * 10 + u32::from(d - b'0')))
        } else {
            Err(syntax(what))
        }
    };
    let sep = |at: usize, ch: u8, what| {
        if b[at] == ch {
            Ok(())
        } else {
            Err(syntax(what))
        }
    };
    let year = digits(0, 4, "the year must be four digits")?;
    sep(4, b'-', "expected `-` after the year")?;
    let month = digits(5, 2, "the month must be two digits")?;
    sep(7, b'-', "expected `-` after the month")?;
    let day = digits(8, 2, "the day must be two digits")?;
    sep(10, b'T', "expected `T` between date and time")?;
    let hour = digits(11, 2, "the hour must be two digits")?;
    sep(13, b':', "expected `:` after the hour")?;
    let minute = digits(14, 2, "the minute must be two digits")?;
    sep(16, b':', "expected `:` after the minute")?;
    let second = digits(17, 2, "the second must be two digits")?;
    let rest = &s[19..];
    let Some(body) = rest.strip_suffix('Z') else {
        return Err(syntax("must end in `Z` (UTC)"));
    };
    let nanosecond = if body.is_empty() {
        0
    } else {
        let Some(frac) = body.strip_prefix('.') else {
            return Err(syntax(
                "expected `.` and a fraction, or `Z`, after the seconds",
            ));
        };
        if frac.is_empty() || frac.len() > 9 {
            return Err(syntax("the fraction of a second has 1 to 9 digits"));
        }
        let v = digits(20, frac.len(), "the fraction of a second must be digits")?;
        v * 10u32.pow(9 - frac.len() as u32)
    };
    Ok(UtcCalendar {
        year: year as i32,
        month: month as u8,
        day: day as u8,
        hour: hour as u8,
        minute: minute as u8,
        second: second as u8,
        nanosecond,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(s: &str) -> UtcEpoch {
        UtcEpoch::parse(s).unwrap()
    }

    /// The 2016-12-31 leap second (IERS Bulletin C 52): 23:59:59 → 23:59:60 → 00:00:00, two
    /// SI seconds from 23:59:59 to 00:00:00, and ΔAT = 36 s before, 37 s after (TAI−UTC).
    #[test]
    fn leap_second_2016() {
        let a = e("2016-12-31T23:59:59Z");
        let l = e("2016-12-31T23:59:60.5Z");
        let b = e("2017-01-01T00:00:00Z");
        assert_eq!(b.seconds_since(&a), 2.0);
        assert_eq!(l.seconds_since(&a), 1.5);
        // TAI − UTC label: 36 s at 23:59:30 (hifitime 4.3 says 37 there), 37 s after.
        let tai_label = |x: &UtcEpoch| {
            let (y, mo, d, h, mi, s, ns) = x.tai().to_gregorian(TimeScale::TAI);
            (y, mo, d, h, mi, s, ns)
        };
        assert_eq!(
            tai_label(&e("2016-12-31T23:59:30Z")),
            (2017, 1, 1, 0, 0, 6, 0)
        );
        assert_eq!(tai_label(&b), (2017, 1, 1, 0, 0, 37, 0));
        // Labels over the leap second, every 0.25 s.
        let want = [
            "2016-12-31T23:59:59Z",
            "2016-12-31T23:59:59.25Z",
            "2016-12-31T23:59:59.5Z",
            "2016-12-31T23:59:59.75Z",
            "2016-12-31T23:59:60Z",
            "2016-12-31T23:59:60.25Z",
            "2016-12-31T23:59:60.5Z",
            "2016-12-31T23:59:60.75Z",
            "2017-01-01T00:00:00Z",
            "2017-01-01T00:00:00.25Z",
        ];
        for (k, w) in want.iter().enumerate() {
            let x = a.plus_seconds(0.25 * k as f64).unwrap();
            assert_eq!(x.to_string(), *w);
            assert_eq!(e(w), x);
        }
    }

    /// Every IERS step is +1 s (the labelling assumes inserted seconds only), and around each
    /// one the label and the SI count agree: 23:59:59 + 2 s = next day 00:00:00.
    #[test]
    fn every_leap_second_is_inserted_and_labelled() {
        let steps: Vec<_> = iers_steps().collect();
        assert!(steps.len() >= 28, "{}", steps.len());
        for w in steps.windows(2) {
            assert_eq!((w[1].1 - w[0].1).to_seconds(), 1.0);
        }
        for (t_k, _) in &steps[1..] {
            let (y, mo, d, ..) = Epoch::from_tai_duration(*t_k - one_second()).to_gregorian_tai();
            let before = UtcEpoch::from_utc_calendar(&UtcCalendar {
                year: y,
                month: mo,
                day: d,
                hour: 23,
                minute: 59,
                second: 59,
                nanosecond: 0,
            })
            .unwrap();
            let leap = before.plus_seconds(1.0).unwrap().utc_calendar();
            assert_eq!((leap.hour, leap.minute, leap.second), (23, 59, 60));
            let after = before.plus_seconds(2.0).unwrap().utc_calendar();
            assert_eq!((after.hour, after.minute, after.second), (0, 0, 0));
        }
    }

    /// Display → parse is the identity over random instants (nanosecond resolution).
    #[test]
    fn display_parse_round_trip() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let base = e("1972-01-01T00:00:00Z");
        for _ in 0..2000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Up to ~60 years, whole nanoseconds.
            let t_s = (x % 1_900_000_000_000_000_000) as f64 * 1e-9;
            let t = base.plus_seconds(t_s.floor()).unwrap();
            let t = t.plus_seconds((x % 1_000_000_000) as f64 * 1e-9).unwrap();
            assert_eq!(e(&t.to_string()), t, "{t}");
        }
    }

    /// Unix times of known instants (`date -u -d @…`).
    #[test]
    fn unix_seconds() {
        let u = |s: f64| UtcEpoch::from_unix_seconds(s).unwrap().to_string();
        assert_eq!(u(1e9), "2001-09-09T01:46:40Z");
        assert_eq!(u(1_483_228_800.0), "2017-01-01T00:00:00Z");
        assert_eq!(u(1_483_228_799.5), "2016-12-31T23:59:59.5Z");
        assert!(UtcEpoch::from_unix_seconds(0.0).is_err());
        let (a, b) = (UtcEpoch::now().unwrap(), UtcEpoch::now().unwrap());
        assert!(b >= a && b.seconds_since(&a) < 60.0, "{a} {b}");
    }

    #[test]
    fn default_is_noon_2000() {
        let d = UtcEpoch::default();
        assert_eq!(d.to_string(), DEFAULT_EPOCH_UTC);
        // J2000.0 is 2000-01-01T12:00:00 TT = 11:58:55.816 UTC.
        let j2000 = UtcEpoch::from_epoch(Epoch::from_gregorian(
            2000,
            1,
            1,
            12,
            0,
            0,
            0,
            TimeScale::TT,
        ));
        assert_eq!(j2000.to_string(), "2000-01-01T11:58:55.816Z");
        assert!((d.seconds_since(&j2000) - 64.184).abs() < 1e-9);
    }

    #[test]
    fn errors_name_the_problem() {
        let msg = |s: &str| UtcEpoch::parse(s).unwrap_err().to_string();
        assert!(msg("2026-01-01 00:00:00Z").contains("expected `T`"));
        assert!(msg("2026-01-01T00:00:00").contains("must end in `Z`"));
        assert!(msg("2026-01-01T00:00:00+01:00").contains("must end in `Z`"));
        assert!(msg("2026-13-01T00:00:00Z").contains("month 13"));
        assert!(msg("2026-02-29T00:00:00Z").contains("day 29"));
        assert!(msg("2026-01-01T24:00:00Z").contains("hour 24"));
        assert!(msg("2026-01-01T00:00:00.1234567891Z").contains("1 to 9 digits"));
        assert!(msg("2026-06-30T23:59:60Z").contains("leap second"));
        assert!(msg("1971-12-31T23:59:59Z").contains("1972"));
        assert!(msg("26-01-01T00:00:00Z").contains("too short"));
        assert!(UtcEpoch::parse("2024-02-29T12:00:00.5Z").is_ok());
        assert!(matches!(
            e("2026-01-01T00:00:00Z").plus_seconds(f64::NAN),
            Err(EpochError::Offset { .. })
        ));
    }

    /// The serde form is the text form; a bad string is an error naming the reason.
    #[test]
    fn serde_round_trip() {
        #[derive(serde::Serialize, serde::Deserialize)]
        struct S {
            epoch: UtcEpoch,
        }
        let s: S = toml::from_str("epoch = \"2026-01-01T00:00:00.125Z\"").unwrap();
        assert_eq!(s.epoch, e("2026-01-01T00:00:00.125Z"));
        assert_eq!(
            toml::to_string(&s).unwrap().trim(),
            "epoch = \"2026-01-01T00:00:00.125Z\""
        );
        let err = toml::from_str::<S>("epoch = \"2026-01-01\"")
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("too short"), "{err}");
        // In a table, toml points at the line and column of the value.
        #[derive(serde::Deserialize)]
        #[allow(dead_code)]
        struct F {
            orbit: S,
        }
        let err = toml::from_str::<F>("[orbit]\nepoch = \"2026-13-01T00:00:00Z\"")
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("month 13") && err.contains("line 2"), "{err}");
    }
}
