//! The MPC's declared zero pattern of `A` against the matrices it assembles.
//!
//! The active-set backend skips the entries outside [`rvdock::qp::QpProblem::pattern`] in its
//! violation scan, so a row written outside its pattern would be silently misread. Over whole
//! closed-loop runs of the shipped scenarios (the paper's; `paper-mc.toml` with its filter,
//! corridor and braking rows; `close-ports.toml`; `twelve.toml` with eleven neighbour slots),
//! every entry of every agent's assembled `A` outside the pattern must be exactly zero.
//!
//! Not vacuous: the pattern must leave out most of `A` (it is about a quarter of it), and the
//! runs must write non-zeros into most of the pattern's columns.
//!
//! With the scalar gains of these scenarios the MPC keeps `A` as its state rows
//! ([`rvdock::qp::QpProblem::state_rows`]) and `last_qp` forms the matrix from them, so the
//! check covers the entries that the active set reads ([`rvdock::qp::StateRows::row_into`])
//! and the product it takes through the predicted states; the unit test of the MPC compares
//! them with the general path, which writes `A` from the Markov parameters.

use std::path::Path;

use rvdock::scenario::Scenario;
use rvdock::sim::{Monitor, Simulation};

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::from_file(&path).expect("scenario loads")
}

#[derive(Default)]
struct PatternCheck {
    steps: usize,
    /// Columns with a non-zero entry seen at some step, per agent.
    cols_seen: Vec<Vec<bool>>,
    /// Steps whose `A` was compared with its state rows.
    state_rows_steps: usize,
}

impl Monitor for PatternCheck {
    fn on_sample(&mut self, sim: &Simulation) {
        self.cols_seen.resize(sim.servicers(), Vec::new());
        for i in 0..sim.servicers() {
            if sim.report(i).outcome.is_none() {
                continue;
            }
            let qp = sim.agent(i).expect("in-process agents").mpc().last_qp();
            let pattern = qp.pattern.as_ref().expect("the MPC declares its pattern");
            let (m, n) = qp.a.shape();
            assert_eq!((pattern.rows(), pattern.cols()), (m, n));
            let seen = &mut self.cols_seen[i];
            seen.resize(n, false);
            for c in 0..n {
                for r in 0..m {
                    let v = qp.a[(r, c)];
                    if pattern.contains(r, c) {
                        seen[c] |= v != 0.0;
                    } else {
                        assert!(
                            v == 0.0,
                            "t = {:.1} s, servicer {}: A[({r}, {c})] = {v:e} outside the pattern",
                            sim.time_s(),
                            i + 1
                        );
                    }
                }
            }
            if qp.given_rows().is_some() {
                self.state_rows_steps += 1;
            }
            self.steps += 1;
        }
    }
}

fn check(sc: &Scenario, label: &str) {
    let mut check = PatternCheck::default();
    Simulation::new(sc).unwrap().run_to_end(&mut check);
    assert!(check.steps > 100, "{label}: {} steps", check.steps);
    // The shipped scenarios have scalar gains, so every step gives its state rows.
    assert_eq!(
        check.state_rows_steps, check.steps,
        "{label}: steps with state rows"
    );
    let sim = Simulation::new(sc).unwrap();
    let qp = sim.agent(0).unwrap().mpc().last_qp();
    let pattern = qp.pattern.as_ref().unwrap();
    let (m, n) = qp.a.shape();
    let share = pattern.nonzeros() as f64 / (m * n) as f64;
    assert!(share < 0.4, "{label}: the pattern is {share:.2} of A");
    for (i, seen) in check.cols_seen.iter().enumerate() {
        let live = seen.iter().filter(|&&s| s).count();
        assert!(
            live == n,
            "{label}, servicer {}: {live} of {n} columns written",
            i + 1
        );
    }
    eprintln!(
        "{label}: {} QPs of {m} × {n}, pattern {} entries ({:.1} %)",
        check.steps,
        pattern.nonzeros(),
        100.0 * share
    );
}

#[test]
fn paper_scenario_writes_a_inside_its_pattern() {
    check(&Scenario::paper(), "paper");
}

#[test]
fn robust_scenarios_write_a_inside_their_pattern() {
    for name in ["paper-mc.toml", "close-ports.toml", "twelve.toml"] {
        check(&scenario(name), name);
    }
}
