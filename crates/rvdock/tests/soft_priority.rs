//! `[controller] soft_priority = c`: the servicer's own soft rows (velocity, body rate,
//! target, corridor, obstacles, braking, and the neighbour rows of the first
//! [`NEAR_NEIGHBOUR_STEPS`]) are scaled by `c`, so that their slack costs `c ρ₁ s + ½ c² ρ₂ s²`
//! in the row's own unit; the later neighbour rows are not.
//!
//! - **The rows.** From the same state, the QP assembled with `c = 10` is the one assembled
//!   with `c = 1` with exactly those rows multiplied by 10 (`A`, `lb`, `ub`), every other row
//!   unchanged; the soft flags, the Hessian and the linear cost are the same.
//! - **The closed loop.** Run 6232 of `rvdock mc scenarios/paper-mc.toml --runs 10000 --seed 1`
//!   (seed 16927712454197347344): servicer 1 meets a neighbour 1.4 s in, at the velocity limit
//!   on two axes. With one `ρ` for every row (`c = 1`) its MPC plans through the velocity limit
//!   to ease the neighbour rows late in the horizon, and the truth flies more than 1 % over
//!   `v_max`; with the file's `c = 10` it keeps within 0.1 % and still clears the neighbour.

mod common;

use std::path::Path;

use nalgebra::Vector3;
use rvdock::control::mpc::NEAR_NEIGHBOUR_STEPS;
use rvdock::control::NeighbourState;
use rvdock::mc::dispersion::draw;
use rvdock::scenario::Scenario;
use rvdock::sim::run_perturbed;

/// Servicer 1's first QP of the paper scenario, with one neighbour 1.5 m away and priority `c`.
fn qp(c: f64) -> (rvdock::qp::QpProblem, rvdock::control::mpc::MpcLayout) {
    let (_, mpc) = common::paper_first_step(
        |setup| setup.soft_priority = c,
        |own| {
            NeighbourState::new(
                own.position_m + Vector3::new(0.0, 1.5, 0.0),
                Vector3::zeros(),
                Scenario::paper().servicers[1].docking_port_m,
            )
        },
    );
    (mpc.last_qp().clone(), *mpc.layout())
}

#[test]
fn the_own_rows_and_the_near_neighbour_rows_are_scaled() {
    let (q1, lay) = qp(1.0);
    let (q10, _) = qp(10.0);
    let n = lay.variables / 6;
    let scaled = |r: usize| {
        (lay.velocity..lay.servicer).contains(&r)
            || (lay.servicer..lay.obstacle).contains(&r)
                && (r - lay.servicer) % n < NEAR_NEIGHBOUR_STEPS
            || r >= lay.obstacle
    };
    assert_eq!(q1.h, q10.h);
    assert_eq!(q1.f, q10.f);
    assert_eq!(q1.soft, q10.soft);
    let mut rows_scaled = 0;
    for r in 0..lay.rows {
        let s = if scaled(r) { 10.0 } else { 1.0 };
        rows_scaled += usize::from(scaled(r));
        let same = |a: f64, b: f64| {
            if a.is_infinite() {
                a == b
            } else {
                (s * a - b).abs() <= 1e-12 * (1.0 + b.abs())
            }
        };
        assert!(
            same(q1.lb[r], q10.lb[r]),
            "row {r}: lb {} vs {}",
            q1.lb[r],
            q10.lb[r]
        );
        assert!(
            same(q1.ub[r], q10.ub[r]),
            "row {r}: ub {} vs {}",
            q1.ub[r],
            q10.ub[r]
        );
        for c in 0..lay.variables {
            let (a, b) = (q1.a[(r, c)], q10.a[(r, c)]);
            assert!(
                (s * a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "row {r}, column {c}: {a} × {s} ≠ {b}"
            );
        }
    }
    // Velocity, rate, target (3 N + 3 N + N), the neighbour's first steps, the obstacles.
    assert_eq!(rows_scaled, 7 * n + NEAR_NEIGHBOUR_STEPS + 3 * n);
}

#[test]
fn priority_keeps_the_velocity_limit_in_a_neighbour_conflict() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-mc.toml");
    let base = Scenario::from_file(&path).expect("paper-mc loads");
    assert_eq!(base.controller.soft_priority, 10.0);
    let run = |c: f64| {
        let d = draw(&base, 16927712454197347344).expect("draw");
        let mut sc = d.scenario;
        sc.controller.soft_priority = c;
        let r = run_perturbed(&sc, &d.perturbations).expect("run");
        (r.summary.servicers[0].max_abs_velocity_mps, r.summary)
    };
    let v_max = base.controller.max_velocity_mps;
    let (v1, _) = run(1.0);
    let (v10, s10) = run(10.0);
    eprintln!("largest |v| of servicer 1: c = 1 {v1:.4} m/s, c = 10 {v10:.4} m/s");
    assert!(v1 > 1.01 * v_max, "one ρ: the plan trades the limit ({v1})");
    assert!(v10 <= 1.001 * v_max, "c = 10 keeps it ({v10})");
    assert!(s10.docked_all);
    assert!(s10.min_servicer_separation_m.unwrap() >= base.controller.servicer_safety_distance_m);
}
