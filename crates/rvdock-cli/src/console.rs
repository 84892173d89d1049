//! What the `rvdock` command prints, and how: the output mode (`--json`, `--quiet`), aligned
//! tables and number formats for people.
//!
//! - stdout carries the report of a command: a table for people, or with `--json` one JSON
//!   document on one line and nothing else.
//! - stderr carries notes (what a campaign is about to do, its progress), warnings and errors.
//! - `--quiet` silences the report and the notes; warnings, errors and a `--json` document are
//!   still printed.

use std::sync::atomic::{AtomicU8, Ordering};

const QUIET: u8 = 1;
const JSON: u8 = 2;

static MODE: AtomicU8 = AtomicU8::new(0);

/// Set the output mode for the rest of the process.
pub fn set_mode(quiet: bool, json: bool) {
    let m = if quiet { QUIET } else { 0 } | if json { JSON } else { 0 };
    MODE.store(m, Ordering::Relaxed);
}

/// Whether the human report goes to stdout (neither `--quiet` nor `--json`).
pub fn human() -> bool {
    MODE.load(Ordering::Relaxed) == 0
}

/// Whether notes go to stderr (no `--quiet`).
pub fn notes() -> bool {
    MODE.load(Ordering::Relaxed) & QUIET == 0
}

/// `println!` of the human report: nothing with `--quiet` or `--json`, and a closed stdout
/// (`rvdock run | head`) ends the output quietly.
macro_rules! say {
    ($($t:tt)*) => {{
        if $crate::console::human() {
            use std::io::Write as _;
            let _ = writeln!(std::io::stdout(), $($t)*);
        }
    }};
}

/// `eprintln!` of a note: nothing with `--quiet`.
macro_rules! note {
    ($($t:tt)*) => {{
        if $crate::console::notes() {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), $($t)*);
        }
    }};
}

/// Print `value` as the JSON document of `--json`, on one line, whatever `--quiet` says.
pub fn print_json(value: &impl serde::Serialize) -> Result<(), String> {
    use std::io::Write as _;
    let text =
        serde_json::to_string(value).map_err(|e| format!("cannot encode the JSON output: {e}"))?;
    let _ = writeln!(std::io::stdout(), "{text}");
    Ok(())
}

/// How a column is aligned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Text.
    Left,
    /// Numbers.
    Right,
}

/// A table for a terminal: a header line, a unit line (when any column has a unit), rows;
/// columns separated by two spaces and as wide as their widest cell.
#[derive(Debug, Clone, Default)]
pub struct Table {
    columns: Vec<(String, String, Align)>,
    rows: Vec<Vec<String>>,
    headless: bool,
}

impl Table {
    /// A table with no columns yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a column: its name, its unit (`""` for none) and its alignment.
    #[must_use]
    pub fn column(mut self, name: &str, unit: &str, align: Align) -> Self {
        self.columns.push((name.to_owned(), unit.to_owned(), align));
        self
    }

    /// No header and no unit line: a list of aligned `name  value` pairs.
    #[must_use]
    pub fn headless(mut self) -> Self {
        self.headless = true;
        self
    }

    /// Add a row (missing cells are blank, extra ones dropped).
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// The table, each line prefixed by `indent` and ended by a newline.
    pub fn render(&self, indent: &str) -> String {
        let width = |s: &str| s.chars().count();
        let cell = |r: &Vec<String>, i: usize| r.get(i).map_or("", String::as_str).to_owned();
        let widths: Vec<usize> = self
            .columns
            .iter()
            .enumerate()
            .map(|(i, (name, unit, _))| {
                self.rows
                    .iter()
                    .map(|r| width(&cell(r, i)))
                    .chain(if self.headless {
                        [0, 0]
                    } else {
                        [width(name), width(unit)]
                    })
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let line = |cells: Vec<String>| {
            let parts: Vec<String> = cells
                .iter()
                .zip(&self.columns)
                .zip(&widths)
                .map(|((c, (_, _, align)), &w)| {
                    let pad = " ".repeat(w.saturating_sub(width(c)));
                    match align {
                        Align::Left => format!("{c}{pad}"),
                        Align::Right => format!("{pad}{c}"),
                    }
                })
                .collect();
            format!("{indent}{}\n", parts.join("  ").trim_end())
        };
        let mut out = String::new();
        if !self.headless {
            out.push_str(&line(self.columns.iter().map(|c| c.0.clone()).collect()));
            if self.columns.iter().any(|c| !c.1.is_empty()) {
                out.push_str(&line(self.columns.iter().map(|c| c.1.clone()).collect()));
            }
        }
        for r in &self.rows {
            out.push_str(&line((0..self.columns.len()).map(|i| cell(r, i)).collect()));
        }
        out
    }
}

/// The placeholder of a figure that does not exist (never converged, no pair, no run).
pub const NONE: &str = "–";

/// `x` with `digits` decimals; [`NONE`] when not finite.
pub fn fixed(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        NONE.to_owned()
    }
}

/// An optional figure with `digits` decimals.
pub fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or(NONE.to_owned(), |x| fixed(x, digits))
}

/// A length given in metres, printed in millimetres with one decimal.
pub fn mm(x_m: f64) -> String {
    fixed(1e3 * x_m, 1)
}

/// `x` with `sig` significant digits: plain notation from 1e-4 to 1e6, else scientific
/// (`1.1e-7`); `0` for zero.
pub fn sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return NONE.to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let mag = x.abs().log10().floor() as i32;
    if (-4..6).contains(&mag) {
        let digits = (sig as i32 - 1 - mag).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        let digits = sig.saturating_sub(1);
        format!("{x:.digits$e}")
    }
}

/// `x` to `sig` significant digits without trailing zeros, for prose (`5 cm`, `0.01 rad/s`,
/// `1.13`).
pub fn num(x: f64, digits: usize) -> String {
    let s = sig(x, digits);
    match s.split_once('e') {
        None if s.contains('.') => s.trim_end_matches('0').trim_end_matches('.').to_owned(),
        None => s,
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        Some(_) => s,
    }
}

/// `n` followed by `one` or `many` (`1 run`, `3 runs`).
pub fn count(n: impl Into<u64>, one: &str, many: &str) -> String {
    let n = n.into();
    format!("{n} {}", if n == 1 { one } else { many })
}

/// A duration for people: `0.35 s`, `12.4 s`, `3 min 05 s`.
pub fn duration(s: f64) -> String {
    if !s.is_finite() {
        NONE.to_owned()
    } else if s < 10.0 {
        format!("{s:.2} s")
    } else if s < 120.0 {
        format!("{s:.1} s")
    } else {
        let m = (s / 60.0).floor();
        format!("{m:.0} min {:02.0} s", (s - 60.0 * m).floor())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_columns_line_up() {
        let mut t =
            Table::new()
                .column("servicer", "", Align::Left)
                .column("Δv", "m/s", Align::Right);
        t.row(vec!["1".into(), "10.461".into()]);
        t.row(vec!["12".into(), "3.0".into()]);
        let text = t.render("  ");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4, "{text}");
        // Every right-aligned cell ends in the same column (counted in characters: Δ is one).
        let ends: Vec<usize> = lines.iter().map(|l| l.chars().count()).collect();
        assert!(ends.iter().all(|&e| e == ends[0]), "{text}");
        assert!(lines[2].starts_with("  1 "), "{text}");
    }

    #[test]
    fn numbers_read_as_people_write_them() {
        assert_eq!(sig(1.13, 3), "1.13");
        assert_eq!(sig(118.04, 3), "118");
        assert_eq!(sig(0.000_123_4, 2), "0.00012");
        assert_eq!(sig(1.4e-13, 2), "1.4e-13");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(f64::NAN, 3), NONE);
        assert_eq!(num(5.0, 3), "5");
        assert_eq!(num(0.0100, 3), "0.01");
        assert_eq!(num(1.130, 3), "1.13");
        assert_eq!(num(1.0e-7, 3), "1e-7");
        assert_eq!(num(120.0, 3), "120");
        assert_eq!(mm(0.004_839_656), "4.8");
        assert_eq!(opt(None, 1), NONE);
        assert_eq!(opt(Some(20.84), 1), "20.8");
        assert_eq!(count(1u64, "run", "runs"), "1 run");
        assert_eq!(count(0u64, "run", "runs"), "0 runs");
        assert_eq!(duration(0.174), "0.17 s");
        assert_eq!(duration(29.6), "29.6 s");
        assert_eq!(duration(153.0), "2 min 33 s");
    }
}
