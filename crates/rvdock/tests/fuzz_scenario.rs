//! Fuzzing the scenario loader inside `cargo test`: random text and mutations of the paper
//! scenario must never make [`Scenario::from_toml_str`] panic, and every accepted input must
//! write itself back as TOML that loads to the same scenario (so `Scenario::to_toml` cannot
//! fail). A second property runs accepted mutants for two MPC steps: the simulation must not
//! panic either, and a run must end with finite states or report why not.
//!
//! `RVDOCK_FUZZ_CASES` sets the number of cases of the loader properties (default 10 000 each);
//! the coverage-guided fuzz target for longer manual runs is in `fuzz/` at the workspace root.

use proptest::prelude::*;
use proptest::test_runner::Config;
use rvdock::scenario::{Scenario, PAPER_TOML};
use std::cell::Cell;
use std::path::Path;

thread_local! {
    // Each test runs its cases on its own thread.
    static INPUTS: Cell<u64> = const { Cell::new(0) };
    static ACCEPTED: Cell<u64> = const { Cell::new(0) };
}

fn cases(default: u32) -> u32 {
    std::env::var("RVDOCK_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn config(n: u32) -> Config {
    Config {
        cases: n,
        failure_persistence: None,
        ..Config::default()
    }
}

/// Values a number in the file may be replaced with: non-finite, huge, tiny, negative, zero,
/// valid extremes, and other types.
const REPLACEMENTS: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "5e-324",
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-1.0",
    "1e20",
    "1e-20",
    "1e5",
    "1e-3",
    "1e12",
    "3600.0",
    "0.5",
    "0.999999",
    "1.0",
    "2",
    "200",
    "201",
    "18446744073709551615",
    "-9223372036854775808",
    "99999999999999999999999",
    "\"x\"",
    "\"\"",
    "true",
    "[]",
    "[1.0, 2.0]",
    "[1.0, 2.0, 3.0, 4.0]",
    "[[1.0]]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "0x10",
    "1_000",
    "+1.5",
];

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    /// Replace the `nth` number-looking token of a line.
    ReplaceNumber(usize, usize, usize),
    /// Rename the key of a line.
    RenameKey(usize, String),
    /// Insert a line of arbitrary text.
    InsertLine(usize, String),
    /// Cut the text at a fraction of its length.
    Truncate(u16),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (any::<usize>(), 0usize..4, 0..REPLACEMENTS.len())
            .prop_map(|(l, n, r)| Mutation::ReplaceNumber(l, n, r)),
        (any::<usize>(), "[a-z_]{0,12}").prop_map(|(l, k)| Mutation::RenameKey(l, k)),
        (any::<usize>(), "\\PC{0,40}").prop_map(|(l, t)| Mutation::InsertLine(l, t)),
        any::<u16>().prop_map(Mutation::Truncate),
    ]
}

/// Byte ranges of number-looking tokens in `line`.
fn numbers(line: &str) -> Vec<(usize, usize)> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start_ok = b[i].is_ascii_digit()
            || (b[i] == b'-' && b.get(i + 1).is_some_and(|c| c.is_ascii_digit()));
        if start_ok && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_') {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut truncate = None;
    for m in muts {
        let n = lines.len().max(1);
        match m {
            Mutation::DeleteLine(l) => {
                if !lines.is_empty() {
                    lines.remove(l % n);
                }
            }
            Mutation::DuplicateLine(l) => {
                if !lines.is_empty() {
                    let x = lines[l % n].clone();
                    lines.insert(l % n, x);
                }
            }
            Mutation::SwapLines(a, b) => {
                if !lines.is_empty() {
                    lines.swap(a % n, b % n);
                }
            }
            Mutation::ReplaceNumber(l, k, r) => {
                if let Some(line) = lines.get_mut(l % n) {
                    let nums = numbers(line);
                    if !nums.is_empty() {
                        let (s, e) = nums[k % nums.len()];
                        line.replace_range(s..e, REPLACEMENTS[*r]);
                    }
                }
            }
            Mutation::RenameKey(l, key) => {
                if let Some(line) = lines.get_mut(l % n) {
                    if let Some(eq) = line.find('=') {
                        line.replace_range(..eq, &format!("{key} "));
                    }
                }
            }
            Mutation::InsertLine(l, t) => lines.insert(l % n, t.clone()),
            Mutation::Truncate(f) => truncate = Some(*f),
        }
    }
    let mut out = lines.join("\n");
    if let Some(f) = truncate {
        let mut cut = out.len() * (f as usize) / (u16::MAX as usize + 1);
        while !out.is_char_boundary(cut) {
            cut -= 1;
        }
        out.truncate(cut);
    }
    out
}

/// Load `text`; never panics (a panic fails the property). Accepted input must round-trip.
fn check(text: &str) -> Result<Option<Scenario>, TestCaseError> {
    INPUTS.with(|c| c.set(c.get() + 1));
    match Scenario::from_toml_str(text, Path::new("fuzz.toml")) {
        Ok(sc) => {
            ACCEPTED.with(|c| c.set(c.get() + 1));
            let back = sc
                .try_to_toml()
                .map_err(|e| TestCaseError::fail(format!("accepted but not writable: {e}")))?;
            let again = Scenario::from_toml_str(&back, Path::new("fuzz.toml"))
                .map_err(|e| TestCaseError::fail(format!("written form rejected: {e}\n{back}")))?;
            prop_assert_eq!(&again.servicers, &sc.servicers);
            prop_assert_eq!(&again.controller, &sc.controller);
            prop_assert_eq!(&again.sim, &sc.sim);
            Ok(Some(sc))
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.starts_with("fuzz.toml: "),
                "error does not name the file: {}",
                msg
            );
            Ok(None)
        }
    }
}

/// Run `strategy` through `body` for `n` cases; panics (and so fails) with proptest's minimal
/// counterexample. Prints how many inputs ran and how many were accepted.
fn fuzz<S: Strategy>(
    name: &str,
    n: u32,
    strategy: S,
    body: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let before = (INPUTS.with(Cell::get), ACCEPTED.with(Cell::get));
    let mut runner = proptest::test_runner::TestRunner::new(config(n));
    if let Err(e) = runner.run(&strategy, body) {
        panic!("{name}: {e}");
    }
    eprintln!(
        "{name}: {} inputs, {} accepted, no panic",
        INPUTS.with(Cell::get) - before.0,
        ACCEPTED.with(Cell::get) - before.1
    );
}

#[test]
fn random_text_never_panics() {
    fuzz("random text", cases(10_000), "\\PC{0,400}", |text| {
        check(&text).map(|_| ())
    });
}

#[test]
fn random_toml_shaped_text_never_panics() {
    let shape = "(\\[{1,2}[a-z_.]{0,12}\\]{1,2}\n|[a-z_]{1,16} = ([-+]?[0-9.e]{1,8}|\\[[-0-9., ]{0,20}\\]|\"[a-z]{0,6}\"|nan|inf|true)\n){0,30}";
    fuzz("TOML-shaped text", cases(10_000), shape, |text| {
        check(&text).map(|_| ())
    });
}

#[test]
fn mutated_paper_scenario_never_panics() {
    fuzz(
        "mutated paper scenario",
        cases(10_000),
        prop::collection::vec(mutation(), 1..6),
        |muts| check(&apply(PAPER_TOML, &muts)).map(|_| ()),
    );
}

/// Accepted mutants of a short paper scenario run two MPC steps without a panic, with finite
/// recorded states.
#[test]
fn accepted_mutants_simulate_without_panic() {
    let base = PAPER_TOML.replace("duration_s = 40.0", "duration_s = 0.2");
    fuzz(
        "simulated mutants",
        48,
        prop::collection::vec(
            (any::<usize>(), 0usize..4, 0..REPLACEMENTS.len())
                .prop_map(|(l, n, r)| Mutation::ReplaceNumber(l, n, r)),
            1..3,
        ),
        |muts| {
            if let Some(mut sc) = check(&apply(&base, &muts))? {
                // Keep the run short whatever the mutant says.
                sc.sim.mpc_steps = sc.sim.mpc_steps.min(2);
                sc.controller.horizon = sc.controller.horizon.min(20);
                if let Ok(run) = rvdock::sim::run(&sc) {
                    for s in &run.samples {
                        prop_assert!(
                            s.position_m.iter().all(|v| v.is_finite()),
                            "non-finite state at t = {}",
                            s.t_s
                        );
                    }
                }
            }
            Ok(())
        },
    );
}
