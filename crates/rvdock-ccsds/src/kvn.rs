//! The Keyword = Value Notation shared by the OEM (502.0-B-3 §7) and the AEM (504.0-B-2 §6):
//! writing values, and splitting a message into lines for the readers.
//!
//! Writing:
//!
//! * numbers in fixed-point notation with at most 16 digits (ODM 7.5.5, ADM 6.8.4.1), never
//!   `-0` (ADM 6.8.5): a value that rounds to zero is written unsigned;
//! * epochs as `YYYY-MM-DDThh:mm:ss.fffffffff` in UTC (ODM 7.5.10, ADM 6.8.9), nanosecond
//!   resolution, `ss` = 60 during an inserted leap second;
//! * text values in one case only (ADM 6.8.6): [`check_text`].

use std::fmt::Write as _;

use rvdock::time::{UtcCalendar, UtcEpoch};

/// Why a message could not be read: the line (1-based) and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {reason}")]
pub struct ReadError {
    /// 1-based line number (0: the message as a whole).
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

impl ReadError {
    pub(crate) fn new(line: usize, reason: impl Into<String>) -> Self {
        Self {
            line,
            reason: reason.into(),
        }
    }
}

/// `v` with `decimals` digits after the point, without a sign on zero.
pub fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// A CCSDS epoch in UTC, `YYYY-MM-DDThh:mm:ss.fffffffff`.
pub fn epoch(e: &UtcEpoch) -> String {
    let c = e.utc_calendar();
    format!(
        "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:09}",
        c.year, c.month, c.day, c.hour, c.minute, c.second, c.nanosecond
    )
}

/// Read a CCSDS epoch in UTC: `YYYY-MM-DDThh:mm:ss[.d…][Z]` or `YYYY-DDDThh:mm:ss[.d…][Z]`
/// (day of year). Fraction digits beyond the ninth are rounded to the nanosecond.
pub fn parse_epoch(s: &str) -> Result<UtcEpoch, String> {
    let bad = |why: &str| format!("`{s}` is not a CCSDS epoch: {why}");
    let body = s.strip_suffix('Z').unwrap_or(s);
    let (date, time) = body
        .split_once('T')
        .ok_or_else(|| bad("no `T` between date and time"))?;
    let num = |t: &str, n: usize, what: &str| -> Result<u32, String> {
        if t.len() == n && t.bytes().all(|b| b.is_ascii_digit()) {
            t.parse().map_err(|_| bad(what))
        } else {
            Err(bad(what))
        }
    };
    let parts: Vec<&str> = date.split('-').collect();
    let (year, month, day) = match parts.as_slice() {
        [y, m, d] => (num(y, 4, "year")?, num(m, 2, "month")?, num(d, 2, "day")?),
        [y, doy] => {
            let y = num(y, 4, "year")?;
            let doy = num(doy, 3, "day of year")?;
            let (m, d) = month_day(y as i32, doy).ok_or_else(|| bad("day of year"))?;
            (y, m, d)
        }
        _ => return Err(bad("date")),
    };
    let hms: Vec<&str> = time.split(':').collect();
    let [h, mi, sec] = hms.as_slice() else {
        return Err(bad("time is not hh:mm:ss"));
    };
    let (whole, frac) = match sec.split_once('.') {
        Some((w, f)) => (w, f),
        None => (*sec, ""),
    };
    if !frac.bytes().all(|b| b.is_ascii_digit()) || (sec.contains('.') && frac.is_empty()) {
        return Err(bad("fraction of a second"));
    }
    let mut ns: u64 = 0;
    for (k, b) in frac.bytes().take(9).enumerate() {
        ns += u64::from(b - b'0') * 10u64.pow(8 - k as u32);
    }
    let round_up = frac.as_bytes().get(9).is_some_and(|b| *b >= b'5');
    let c = UtcCalendar {
        year: year as i32,
        month: month as u8,
        day: day as u8,
        hour: num(h, 2, "hour")? as u8,
        minute: num(mi, 2, "minute")? as u8,
        second: num(whole, 2, "second")? as u8,
        nanosecond: ns as u32,
    };
    let e = UtcEpoch::from_utc_calendar(&c).map_err(|e| e.to_string())?;
    if round_up {
        e.plus_seconds(1e-9).map_err(|e| e.to_string())
    } else {
        Ok(e)
    }
}

/// Month and day of a day of year (1-based).
fn month_day(year: i32, doy: u32) -> Option<(u32, u32)> {
    let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
    let lengths = [
        31,
        if leap { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    let mut d = doy;
    if d == 0 {
        return None;
    }
    for (m, len) in lengths.iter().enumerate() {
        if d <= *len {
            return Some((m as u32 + 1, d));
        }
        d -= len;
    }
    None
}

/// Check a text value: printable ASCII, not empty, and all upper or all lower case (ADM
/// 6.8.6; ODM 7.5). Returns the reason it is refused.
pub fn check_text(v: &str) -> Result<(), String> {
    if v.trim().is_empty() {
        return Err("is empty".into());
    }
    if !v.bytes().all(|b| (0x20..0x7f).contains(&b)) {
        return Err(format!("`{v}` has a character that is not printable ASCII"));
    }
    let upper = v.bytes().any(|b| b.is_ascii_uppercase());
    let lower = v.bytes().any(|b| b.is_ascii_lowercase());
    if upper && lower {
        return Err(format!("`{v}` mixes upper and lower case"));
    }
    Ok(())
}

/// A KVN text being written.
#[derive(Debug, Default)]
pub(crate) struct Writer {
    pub(crate) text: String,
}

impl Writer {
    pub(crate) fn pair(&mut self, key: &str, value: &str) {
        let _ = writeln!(self.text, "{key:<20} = {value}");
    }

    pub(crate) fn comment(&mut self, c: &str) {
        let _ = writeln!(self.text, "COMMENT {c}");
    }

    pub(crate) fn line(&mut self, l: &str) {
        self.text.push_str(l);
        self.text.push('\n');
    }
}

/// One non-blank line of a KVN message.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Line<'a> {
    /// `KEY = value` (value trimmed, units in brackets not allowed here).
    Pair(&'a str, &'a str),
    /// `COMMENT text`.
    Comment(&'a str),
    /// A line without `=`: a block marker (`META_START`, …) or a data line.
    Bare(&'a str),
}

/// The non-blank lines of `text` with their 1-based numbers.
pub(crate) fn lines(text: &str) -> Result<Vec<(usize, Line<'_>)>, ReadError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let l = raw.trim();
        if l.is_empty() {
            continue;
        }
        if raw.len() > 254 {
            return Err(ReadError::new(n, "longer than 254 characters"));
        }
        if let Some(c) = l.strip_prefix("COMMENT") {
            if c.is_empty() || c.starts_with(' ') || c.starts_with('\t') {
                out.push((n, Line::Comment(c.trim_start())));
                continue;
            }
        }
        match l.split_once('=') {
            Some((k, v)) => {
                let k = k.trim();
                if k.is_empty() || !k.bytes().all(|b| b.is_ascii_uppercase() || b == b'_') {
                    return Err(ReadError::new(n, format!("`{k}` is not a keyword")));
                }
                let v = v.trim();
                if v.is_empty() {
                    return Err(ReadError::new(n, format!("{k} has no value")));
                }
                out.push((n, Line::Pair(k, v)));
            }
            None => out.push((n, Line::Bare(l))),
        }
    }
    Ok(out)
}

/// The `KEY = value` pairs of one block, in the order the standard fixes.
#[derive(Debug, Default)]
pub(crate) struct Fields<'a> {
    items: Vec<(&'a str, &'a str, usize)>,
    /// The line the block starts on (for "missing keyword" errors).
    pub(crate) start_line: usize,
}

impl<'a> Fields<'a> {
    pub(crate) fn get(&self, key: &str) -> Option<(&'a str, usize)> {
        self.items
            .iter()
            .find(|(k, _, _)| *k == key)
            .map(|(_, v, n)| (*v, *n))
    }

    pub(crate) fn require(&self, key: &str, block: &str) -> Result<(&'a str, usize), ReadError> {
        self.get(key)
            .ok_or_else(|| ReadError::new(self.start_line, format!("{block} has no {key}")))
    }

    pub(crate) fn epoch(&self, key: &str, block: &str) -> Result<UtcEpoch, ReadError> {
        let (v, n) = self.require(key, block)?;
        parse_epoch(v).map_err(|e| ReadError::new(n, format!("{key}: {e}")))
    }

    pub(crate) fn text(&self, key: &str, block: &str) -> Result<String, ReadError> {
        let (v, n) = self.require(key, block)?;
        check_text(v).map_err(|e| ReadError::new(n, format!("{key} {e}")))?;
        Ok(v.to_string())
    }
}

/// Read the comments and then the `KEY = value` pairs of a block starting at `lines[*pos]`,
/// up to the first line that is not a pair. Keys must come from `order`, in that order, once
/// each; comments only before the first pair.
pub(crate) fn read_fields<'a>(
    lines: &[(usize, Line<'a>)],
    pos: &mut usize,
    order: &[&str],
    block: &str,
) -> Result<(Vec<String>, Fields<'a>), ReadError> {
    let mut comments = Vec::new();
    let mut fields = Fields {
        items: Vec::new(),
        start_line: lines.get(*pos).map_or(0, |(n, _)| *n),
    };
    let mut last_rank: Option<usize> = None;
    while let Some((n, line)) = lines.get(*pos) {
        match line {
            Line::Comment(c) => {
                if !fields.items.is_empty() {
                    return Err(ReadError::new(
                        *n,
                        format!("COMMENT is allowed only at the start of the {block}"),
                    ));
                }
                comments.push((*c).to_string());
            }
            Line::Pair(k, v) => {
                let Some(rank) = order.iter().position(|o| o == k) else {
                    return Err(ReadError::new(
                        *n,
                        format!("{k} is not a keyword of the {block}"),
                    ));
                };
                if last_rank.is_some_and(|r| rank <= r) {
                    return Err(ReadError::new(
                        *n,
                        format!("{k} is repeated or out of the order the standard fixes"),
                    ));
                }
                last_rank = Some(rank);
                fields.items.push((k, v, *n));
            }
            Line::Bare(_) => break,
        }
        *pos += 1;
    }
    Ok((comments, fields))
}

/// Expect the marker `m` at `lines[*pos]` and step past it.
pub(crate) fn expect_marker(
    lines: &[(usize, Line<'_>)],
    pos: &mut usize,
    m: &str,
) -> Result<(), ReadError> {
    match lines.get(*pos) {
        Some((_, Line::Bare(b))) if *b == m => {
            *pos += 1;
            Ok(())
        }
        Some((n, l)) => Err(ReadError::new(
            *n,
            format!("expected {m}, found {}", show(l)),
        )),
        None => Err(ReadError::new(0, format!("expected {m}, the message ends"))),
    }
}

pub(crate) fn show(l: &Line<'_>) -> String {
    match l {
        Line::Pair(k, v) => format!("`{k} = {v}`"),
        Line::Comment(c) => format!("`COMMENT {c}`"),
        Line::Bare(b) => format!("`{b}`"),
    }
}

/// The message header shared by the OEM and the AEM (ODM table 5-2, ADM table 4-2).
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// `COMMENT` lines after the version line.
    pub comments: Vec<String>,
    /// `CREATION_DATE` (UTC).
    pub creation_date: UtcEpoch,
    /// `ORIGINATOR`.
    pub originator: String,
    /// `MESSAGE_ID`, optional.
    pub message_id: Option<String>,
}

const HEADER_ORDER: [&str; 4] = [
    "CLASSIFICATION",
    "CREATION_DATE",
    "ORIGINATOR",
    "MESSAGE_ID",
];

impl Header {
    pub(crate) fn check(&self) -> Result<(), String> {
        check_text(&self.originator).map_err(|e| format!("ORIGINATOR {e}"))?;
        if let Some(id) = &self.message_id {
            check_text(id).map_err(|e| format!("MESSAGE_ID {e}"))?;
        }
        for c in &self.comments {
            check_comment(c)?;
        }
        Ok(())
    }

    pub(crate) fn write(&self, w: &mut Writer, version_key: &str, version: &str) {
        w.pair(version_key, version);
        for c in &self.comments {
            w.comment(c);
        }
        w.pair("CREATION_DATE", &epoch(&self.creation_date));
        w.pair("ORIGINATOR", &self.originator);
        if let Some(id) = &self.message_id {
            w.pair("MESSAGE_ID", id);
        }
    }

    /// Read the version line (returns its value) and the header.
    pub(crate) fn read<'a>(
        lines: &[(usize, Line<'a>)],
        pos: &mut usize,
        version_key: &str,
    ) -> Result<(&'a str, Header), ReadError> {
        let version = match lines.first() {
            Some((_, Line::Pair(k, v))) if *k == version_key => *v,
            Some((n, l)) => {
                return Err(ReadError::new(
                    *n,
                    format!("the first line must be {version_key}, found {}", show(l)),
                ))
            }
            None => return Err(ReadError::new(0, "the message is empty")),
        };
        *pos = 1;
        let (comments, f) = read_fields(lines, pos, &HEADER_ORDER, "header")?;
        Ok((
            version,
            Header {
                comments,
                creation_date: f.epoch("CREATION_DATE", "the header")?,
                originator: f.text("ORIGINATOR", "the header")?,
                message_id: f.get("MESSAGE_ID").map(|(v, _)| v.to_string()),
            },
        ))
    }
}

/// A comment must be printable ASCII and fit on a line.
pub(crate) fn check_comment(c: &str) -> Result<(), String> {
    if !c.bytes().all(|b| (0x20..0x7f).contains(&b)) || c.len() > 240 {
        return Err(format!(
            "comment `{c}` is not one line of at most 240 printable ASCII characters"
        ));
    }
    Ok(())
}

/// Parse a finite number of a data line.
pub(crate) fn number(n: usize, s: &str, what: &str) -> Result<f64, ReadError> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ReadError::new(
            n,
            format!("{what}: `{s}` is not a finite number"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_never_writes_negative_zero() {
        assert_eq!(fixed(-1e-13, 9), "0.000000000");
        assert_eq!(fixed(-0.0, 3), "0.000");
        assert_eq!(fixed(-1e-3, 3), "-0.001");
        assert_eq!(fixed(7178.1601234567, 9), "7178.160123457");
    }

    /// Calendar and day-of-year forms, `Z`, long fractions, and the leap second.
    #[test]
    fn epochs_read_in_both_forms() {
        let a = parse_epoch("2016-366T23:59:60.25").unwrap();
        let b = parse_epoch("2016-12-31T23:59:60.250000000Z").unwrap();
        assert_eq!(a, b);
        assert_eq!(epoch(&a), "2016-12-31T23:59:60.250000000");
        let c = parse_epoch("2026-01-01T00:00:00.0000000015").unwrap();
        assert_eq!(epoch(&c), "2026-01-01T00:00:00.000000002");
        assert!(parse_epoch("2026-02-30T00:00:00").is_err());
        assert!(parse_epoch("2026-01-01 00:00:00").is_err());
        assert!(parse_epoch("2026-01-01T00:00:00.").is_err());
        assert!(parse_epoch("2026-366T00:00:00").is_err());
        assert_eq!(month_day(2024, 60), Some((2, 29)));
        assert_eq!(month_day(2023, 60), Some((3, 1)));
    }

    #[test]
    fn text_values_are_single_case() {
        assert!(check_text("SERVICER 1").is_ok());
        assert!(check_text("rvdock-target").is_ok());
        assert!(check_text("Target").is_err());
        assert!(check_text(" ").is_err());
        assert!(check_text("TÄRGET").is_err());
    }
}
