//! Every constraint of docs/design.md, § Constraint rows, checked on the MPC's predicted
//! trajectory from the physical formulas, independently of the QP rows.
//!
//! After a solve at a mid-approach step of the closed loop, the plan `U_0 … U_{N−1}`
//! (`last_solution`), the predicted errors `X_0 … X_N` (`predicted_errors`, `X_{k+1} = A_d X_k +
//! B_d U_k`) and the predicted target views and docking references (`predicted_views`,
//! `predicted_references`) give the physical quantities:
//!
//! | quantity | formula | k | limit (true) | MPC's limit |
//! |---|---|---|---|---|
//! | body force | `InnerLoop::force_body` (the inner force law), at `(X_k, U_k)` | 0…N−1 (hard), end of hold `(X_{k+1}, U_k)` (soft) | `f_max` | `(1 − c) f_max` |
//! | body torque | `InnerLoop::torque_body` with `ω = R_dᵀΔω + ω_d` | as force | `τ_max` | `(1 − c) τ_max` |
//! | LVLH velocity | `Δṙ_k + ṙ_d,k` | 1…N | `v_max` | `(1 − c) v_max` |
//! | body rate | `R_d,kᵀ Δω_k + ω_d,k` | 1…N | `ω_max` | `(1 − c) ω_max` |
//! | target keep-out | `n̂_kᵀ r_k ≥ r_hold`, `n̂_k = r̄_k/‖r̄_k‖`; and `‖r_k‖ ≥ r_hold` | 1…N | `r_hold` | `r_hold + d` |
//! | servicer keep-out | eq. (14) linearized at `r̄_k`; and `‖r_k − r_j,k‖ ≥ r_CAS` | 1…N | `r_CAS` | `r_CAS + d` |
//! | obstacle | the same with `c_o`, `ρ_o` | 1…N | `ρ_o` | `ρ_o + d` |
//!
//! (`c` = `constraint_margin`, `d` = `keep_out_margin_m`.)
//!
//! **Attitude in `R_CO,k`.** The force is affine in the error state only once the attitude in
//! `R_CO,k` is fixed. At k = 0 it is the measured attitude, so `f_0` is checked exactly (and
//! equals the inner loop's actual first command). For k ≥ 1 the MPC uses the *linearization*:
//! `exp(Δφ̄_k) R_d,k` with `Δφ̄_k` the previous step's prediction shifted by one step
//! (`X̄_k = X^prev_{k+1}`, `X^prev_{N+1} = A_d X^prev_N`). The test records the previous
//! prediction before the solve and uses that same attitude; it also reports how much the force
//! would differ with the new prediction's attitude `exp(Δφ_k) R_d,k`.
//!
//! The linearization points `r̄_k` of the keep-out rows are the same shifted previous
//! prediction. A neighbour's `r_j,k` is its message's error propagated with `A_d^k` (U = 0)
//! plus its predicted reference `R_OT,k p_j`.
//!
//! Input rows are hard: they must hold to 1e-6 N (N m) against the tightened limit, so the true
//! limit holds with the room `c f_max`. State rows are soft: each must lie beyond its tightened
//! limit by no more than the slack the solve reported (zero at almost every checked step), and
//! at zero slack the true limits hold with room (`c v_max`, `c ω_max`, `d` for the target row
//! and for every true distance, which the linearized sphere rows imply by convexity).
//!
//! Measured, not asserted: the force at k ≥ 1 re-evaluated with the *new* prediction's attitude.
//! While the servicers accelerate at `f_max` and turn (t < ~1.7 s in the paper scenario) it
//! exceeds `f_max` by up to ~9 N: the lagged attitude linearization makes the plan's later
//! inputs only approximately feasible. Only `U_0` is applied, and `f_0` is exact.
//!
//! Three runs: the paper scenario (t = 0.1 … 3.0 s: force, torque, velocity and body rate bind),
//! a crowded variant (obstacle and servicer keep-outs bind) and a near-target variant (the
//! target keep-out binds). Each asserts that the groups it is for do bind, so the checks are not
//! vacuous, and a negative control runs the same checks on the prediction with `U = 0` (the
//! inner loop alone), which must report a violation.

use nalgebra::{Rotation3, Vector3};
use rvdock::agent::Agent;
use rvdock::control::model::{Input6, State12};
use rvdock::control::{MpcOutcome, MpcStatus, NeighbourState, OwnState};
use rvdock::math::so3;
use rvdock::scenario::{Obstacle, Scenario};
use rvdock::sim::{Monitor, Simulation};

fn seg3(x: &State12, at: usize) -> Vector3<f64> {
    x.fixed_rows::<3>(at).into_owned()
}

/// The worst value of each constrained quantity against its limit: `excess = value − limit`
/// (≤ 0 when the constraint holds; for keep-outs, `limit − distance`). Each is recorded against
/// the MPC's tightened limit and the true one.
#[derive(Debug, Clone, Copy, Default)]
struct Excess {
    tight: f64,
    truth: f64,
    /// Where the worst tightened excess occurred.
    k: usize,
}

impl Excess {
    fn new() -> Self {
        Self {
            tight: f64::NEG_INFINITY,
            truth: f64::NEG_INFINITY,
            k: 0,
        }
    }
    fn add(&mut self, k: usize, tight: f64, truth: f64) {
        if tight > self.tight {
            self.tight = tight;
            self.k = k;
        }
        self.truth = self.truth.max(truth);
    }
}

#[derive(Debug, Clone, Copy)]
struct Report {
    force: Excess,
    force_end: Excess,
    torque: Excess,
    torque_end: Excess,
    velocity: Excess,
    angular_velocity: Excess,
    target: Excess,
    target_nonlinear: Excess,
    servicer: Excess,
    servicer_nonlinear: Excess,
    obstacle: Excess,
    obstacle_nonlinear: Excess,
    /// The force at k ≥ 1 with the new prediction's attitude `exp(Δφ_k) R_d,k` instead of the
    /// linearization's: what the inner loop would command if the prediction came true.
    force_new_attitude: Excess,
    /// Largest `|f_k(new attitude) − f_k(linearization attitude)|∞`, k ≥ 1 (N).
    force_attitude_effect: f64,
    /// `|f_0 − command|∞`, `|τ_0 − command|∞`.
    force0_vs_command: f64,
    torque0_vs_command: f64,
}

/// Everything the checks need from one agent at one step.
struct Step<'a> {
    agent: &'a Agent,
    own: OwnState,
    neighbours: &'a [Option<NeighbourState>],
    obstacles: &'a [Obstacle],
    /// The previous prediction `X^prev_0 … X^prev_N`.
    prev: &'a [State12],
    /// The plan `U_0 … U_{N−1}` and its errors `X_0 … X_N`.
    u: Vec<Input6>,
    x: Vec<State12>,
}

/// Predict errors from `x0` under `u` with the agent's model.
fn predict(agent: &Agent, x0: &State12, u: &[Input6]) -> Vec<State12> {
    let m = &agent.mpc().setup().model;
    let mut x = vec![*x0];
    for uk in u {
        let next = m.ad * x[x.len() - 1] + m.bd * uk;
        x.push(next);
    }
    x
}

fn check(s: &Step) -> Report {
    let setup = s.agent.mpc().setup();
    let inner = setup.inner;
    let n = setup.horizon;
    let views = s.agent.mpc().predicted_views();
    let refs = s.agent.mpc().predicted_references();
    let ad = setup.model.ad;
    let c = setup.constraint_margin;
    let d = setup.keep_out_margin_m;
    let (f_max, tau_max) = (setup.max_force_n, setup.max_torque_nm);
    let (v_max, w_max) = (setup.max_velocity_mps, setup.max_angular_velocity_radps);
    let r_hold = s.agent.holding_radius_m();
    let r_cas = setup.servicer_safety_distance_m;

    // Linearization: the previous prediction shifted by one step.
    let mut lin: Vec<State12> = s.prev[1..].to_vec();
    lin.push(ad * s.prev[n]);
    assert_eq!(lin.len(), n + 1);

    let attitude_lin = |k: usize| -> Rotation3<f64> {
        if k == 0 {
            s.own.attitude
        } else {
            so3::exp(&seg3(&lin[k], 6)) * views[k].attitude
        }
    };
    // The attitude of the new prediction, for comparison only.
    let attitude_new = |k: usize| so3::exp(&seg3(&s.x[k], 6)) * views[k].attitude;
    let own_at = |k: usize, attitude: Rotation3<f64>| -> OwnState {
        let x = &s.x[k];
        let rd_t = views[k].attitude.inverse();
        OwnState {
            position_m: seg3(x, 0) + refs[k].position_m,
            velocity_mps: seg3(x, 3) + refs[k].velocity_mps,
            attitude,
            angular_velocity_radps: rd_t * seg3(x, 9) + views[k].angular_velocity_radps,
        }
    };
    let force = |ks: usize, ku: usize, attitude: Rotation3<f64>| -> Vector3<f64> {
        let own = own_at(ks, attitude);
        let da = s.u[ku].fixed_rows::<3>(0).into_owned();
        inner.force_body(&own, &views[ks], &s.x[ks], &refs[ks], &da)
    };
    // The torque does not depend on the attitude: it is exactly affine in the error state
    // (docs/design.md, § Constraint rows).
    let torque = |ks: usize, ku: usize| -> Vector3<f64> {
        let own = own_at(ks, attitude_lin(ks));
        let db = s.u[ku].fixed_rows::<3>(3).into_owned();
        inner.torque_body(&own, &views[ks], &s.x[ks], &db)
    };

    let mut r = Report {
        force: Excess::new(),
        force_end: Excess::new(),
        torque: Excess::new(),
        torque_end: Excess::new(),
        velocity: Excess::new(),
        angular_velocity: Excess::new(),
        target: Excess::new(),
        target_nonlinear: Excess::new(),
        servicer: Excess::new(),
        servicer_nonlinear: Excess::new(),
        obstacle: Excess::new(),
        obstacle_nonlinear: Excess::new(),
        force_new_attitude: Excess::new(),
        force_attitude_effect: 0.0,
        force0_vs_command: 0.0,
        torque0_vs_command: 0.0,
    };
    let f_t = (1.0 - c) * f_max;
    let tau_t = (1.0 - c) * tau_max;
    for k in 0..n {
        let f = force(k, k, attitude_lin(k));
        r.force.add(k, f.amax() - f_t, f.amax() - f_max);
        let fe = force(k + 1, k, attitude_lin(k + 1));
        r.force_end.add(k, fe.amax() - f_t, fe.amax() - f_max);
        if k >= 1 {
            let f_new = force(k, k, attitude_new(k));
            r.force_attitude_effect = r.force_attitude_effect.max((f_new - f).amax());
            r.force_new_attitude
                .add(k, f_new.amax() - f_t, f_new.amax() - f_max);
        }
        let t = torque(k, k);
        r.torque.add(k, t.amax() - tau_t, t.amax() - tau_max);
        let te = torque(k + 1, k);
        r.torque_end.add(k, te.amax() - tau_t, te.amax() - tau_max);
    }
    // k = 0 is exactly what the inner loop commands at the first integrator step.
    let cmd = s.agent.command_for(&s.own, &views[0]);
    r.force0_vs_command = (force(0, 0, s.own.attitude) - cmd.force_body_n).amax();
    r.torque0_vs_command = (torque(0, 0) - cmd.torque_body_nm).amax();

    // Neighbours: the message's error, propagated with U = 0.
    let neighbour_positions: Vec<Vec<Vector3<f64>>> = s
        .neighbours
        .iter()
        .flatten()
        .map(|nb| {
            let rf0 = views[0].docking_reference(&nb.docking_port_m);
            let mut xj = State12::zeros();
            xj.fixed_rows_mut::<3>(0)
                .copy_from(&(nb.position_m - rf0.position_m));
            xj.fixed_rows_mut::<3>(3)
                .copy_from(&(nb.velocity_mps - rf0.velocity_mps));
            let mut out = Vec::with_capacity(n + 1);
            for v in views.iter().take(n + 1) {
                out.push(seg3(&xj, 0) + v.r_ot() * nb.docking_port_m);
                xj = ad * xj;
            }
            out
        })
        .collect();

    // Sphere keep-out about `centre` of radius `rho`, linearized at `r̄`: the halfspace
    // n̂ᵀ(r − c) ≥ (ρ² + ‖r̄ − c‖²)/(2‖r̄ − c‖), which implies ‖r − c‖ ≥ ρ (convexity).
    let sphere = |lin_excess: &mut Excess,
                  nl_excess: &mut Excess,
                  k: usize,
                  rk: &Vector3<f64>,
                  rbar: &Vector3<f64>,
                  centre: &Vector3<f64>,
                  rho: f64| {
        let db = rbar - centre;
        let nb = db.norm();
        let nhat = db / nb;
        let lhs = nhat.dot(&(rk - centre));
        let need = |rho: f64| (rho * rho + nb * nb) / (2.0 * nb);
        lin_excess.add(k, need(rho + d) - lhs, need(rho) - lhs);
        let dist = (rk - centre).norm();
        nl_excess.add(k, rho + d - dist, rho - dist);
    };

    for k in 1..=n {
        let x = &s.x[k];
        let v = &views[k];
        let rf = &refs[k];
        let vel = seg3(x, 3) + rf.velocity_mps;
        r.velocity
            .add(k, vel.amax() - (1.0 - c) * v_max, vel.amax() - v_max);
        let w = v.attitude.inverse() * seg3(x, 9) + v.angular_velocity_radps;
        r.angular_velocity
            .add(k, w.amax() - (1.0 - c) * w_max, w.amax() - w_max);
        let rk = seg3(x, 0) + rf.position_m;
        let rbar = seg3(&lin[k], 0) + rf.position_m;
        let nhat = rbar.normalize();
        let lhs = nhat.dot(&rk);
        r.target.add(k, r_hold + d - lhs, r_hold - lhs);
        r.target_nonlinear
            .add(k, r_hold + d - rk.norm(), r_hold - rk.norm());
        for pos in &neighbour_positions {
            sphere(
                &mut r.servicer,
                &mut r.servicer_nonlinear,
                k,
                &rk,
                &rbar,
                &pos[k],
                r_cas,
            );
        }
        for o in s.obstacles {
            sphere(
                &mut r.obstacle,
                &mut r.obstacle_nonlinear,
                k,
                &rk,
                &rbar,
                &o.center_m,
                o.radius_m,
            );
        }
    }
    r
}

/// Assert every constraint of the report. `slack` is the largest soft-row slack the solve
/// reported (each row in its own unit, the same units as here).
///
/// * Hard input rows (force, torque at the start of each hold): within the MPC's tightened
///   limit to 1e-6, so the true limit holds with the room `c f_max` (`c τ_max`).
/// * Soft rows: beyond the tightened limit by no more than the slack; when the slack is zero,
///   the true limits hold with room (`c v_max`, `c ω_max`, `d` for the target row and for every
///   true distance, which the linearized rows imply by convexity).
/// * `f_0`, `τ_0` are the inner loop's actual first command.
fn assert_holds(label: &str, r: &Report, agent: &Agent, slack: f64) {
    let s = agent.mpc().setup();
    let tol = 1e-6;
    let c = s.constraint_margin;
    let d = s.keep_out_margin_m;
    for (name, e, room) in [
        ("force (hard)", &r.force, c * s.max_force_n),
        ("torque (hard)", &r.torque, c * s.max_torque_nm),
    ] {
        assert!(
            e.tight <= tol,
            "{label}: {name} beyond the MPC's limit: {e:?}"
        );
        assert!(e.truth <= -room + tol, "{label}: {name}: {e:?}");
    }
    let soft: [(&str, &Excess, f64); 10] = [
        ("force, end of hold", &r.force_end, c * s.max_force_n),
        ("torque, end of hold", &r.torque_end, c * s.max_torque_nm),
        ("velocity", &r.velocity, c * s.max_velocity_mps),
        (
            "angular velocity",
            &r.angular_velocity,
            c * s.max_angular_velocity_radps,
        ),
        ("target keep-out", &r.target, d),
        ("target distance", &r.target_nonlinear, d),
        // The linearized sphere rows: (ρ'² + ‖r̄−c‖²)/(2‖r̄−c‖) grows by less than d from ρ to
        // ρ + d; the true distances below carry the room d.
        ("servicer keep-out", &r.servicer, 0.0),
        ("servicer distance", &r.servicer_nonlinear, d),
        ("obstacle keep-out", &r.obstacle, 0.0),
        ("obstacle distance", &r.obstacle_nonlinear, d),
    ];
    for (name, e, room) in soft {
        assert!(
            e.tight <= slack + tol,
            "{label}: {name} beyond the MPC's limit by more than the slack {slack}: {e:?}"
        );
        if slack <= 1e-9 {
            assert!(
                e.truth <= -room + tol,
                "{label}: {name} without the room {room}: {e:?}"
            );
        }
    }
    assert!(r.force0_vs_command <= 1e-9, "{label}: {r:?}");
    assert!(r.torque0_vs_command <= 1e-9, "{label}: {r:?}");
}

/// One checked agent at one step.
struct Checked {
    label: String,
    report: Report,
    slack: f64,
}

/// Checks every agent's plan at the MPC ticks of `steps`, against the prediction its
/// previous plan left.
struct Checker {
    steps: std::ops::RangeInclusive<usize>,
    obstacles: Vec<Obstacle>,
    /// Per agent, the prediction of its plan at the previous tick.
    prev: Vec<Vec<State12>>,
    checked: Vec<Checked>,
}

impl Monitor for Checker {
    fn on_sample(&mut self, sim: &Simulation) {
        let step = (sim.time_s() / 0.1).round() as usize;
        if self.steps.contains(&step) {
            for i in 0..sim.servicers() {
                let out = sim.report(i).outcome.expect("every agent plans");
                let label = format!("t = {:.1} s, servicer {}", sim.time_s(), i + 1);
                let agent = sim.agent(i).expect("in-process agents");
                let own = agent.estimate().expect("navigation").0;
                let report = check_agent(
                    &label,
                    agent,
                    &own,
                    sim.inbox(i),
                    &self.obstacles,
                    &out,
                    &self.prev[i],
                );
                self.checked.push(Checked {
                    label,
                    report,
                    slack: out.max_slack,
                });
            }
        }
        self.prev = (0..sim.servicers())
            .map(|i| {
                sim.agent(i)
                    .expect("in-process agents")
                    .mpc()
                    .predicted_errors()
                    .to_vec()
            })
            .collect();
    }
}

/// Run the closed loop of `sc` to the last of `steps`, checking every agent at each of `steps`
/// (all ≥ 1, so that a previous prediction exists).
fn run_and_check(mut sc: Scenario, steps: std::ops::RangeInclusive<usize>) -> Vec<Checked> {
    assert!(*steps.start() >= 1);
    assert_eq!(sc.sim.mpc_dt_s, 0.1);
    sc.sim.mpc_steps = *steps.end();
    let mut checker = Checker {
        steps,
        obstacles: sc.obstacles.clone(),
        prev: Vec::new(),
        checked: Vec::new(),
    };
    Simulation::new(&sc).unwrap().run_to_end(&mut checker);
    checker.checked
}

fn check_agent(
    label: &str,
    agent: &Agent,
    own: &OwnState,
    slots: &[Option<NeighbourState>],
    obstacles: &[Obstacle],
    out: &MpcOutcome,
    prev: &[State12],
) -> Report {
    assert_eq!(out.status, MpcStatus::Solved, "{label}");
    let n = agent.mpc().setup().horizon;
    let sol = agent.mpc().last_solution();
    let u: Vec<Input6> = (0..n)
        .map(|k| Input6::from_fn(|r, _| sol[6 * k + r]))
        .collect();
    let x = agent.mpc().predicted_errors().to_vec();
    // The reported prediction is the plan propagated with the model.
    let x_re = predict(agent, &x[0], &u);
    for k in 0..=n {
        assert!((x[k] - x_re[k]).amax() <= 1e-12, "{label}: X_{k}");
    }
    let st = Step {
        agent,
        own: *own,
        neighbours: slots,
        obstacles,
        prev,
        u,
        x,
    };
    let r = check(&st);
    assert_holds(label, &r, agent, out.max_slack);

    // Negative control: the same checks on the inner loop alone (U = 0) find a limit broken
    // (the force far from the port, the torque or a keep-out near it), so they can fail.
    let zero = vec![Input6::zeros(); n];
    let x0 = predict(agent, &st.x[0], &zero);
    let r0 = check(&Step {
        u: zero,
        x: x0,
        ..st
    });
    let worst0 = GROUPS
        .iter()
        .filter(|(g, _)| !g.starts_with("force_new"))
        .map(|(_, pick)| pick(&r0).tight)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        worst0 > 1e-3,
        "{label}: U = 0 should violate a limit: {r0:?}"
    );
    r
}

type Pick = fn(&Report) -> Excess;

const GROUPS: [(&str, Pick); 13] = [
    ("force", |r| r.force),
    ("force_end", |r| r.force_end),
    ("force_new_attitude", |r| r.force_new_attitude),
    ("torque", |r| r.torque),
    ("torque_end", |r| r.torque_end),
    ("velocity", |r| r.velocity),
    ("angular_velocity", |r| r.angular_velocity),
    ("target", |r| r.target),
    ("target_nonlinear", |r| r.target_nonlinear),
    ("servicer", |r| r.servicer),
    ("servicer_nonlinear", |r| r.servicer_nonlinear),
    ("obstacle", |r| r.obstacle),
    ("obstacle_nonlinear", |r| r.obstacle_nonlinear),
];

/// Print, per group, the worst excess over the agent-steps whose solve needed no slack
/// (tightened and true limit) and where; return the worst tightened excess by name.
fn summarize(name: &str, all: &[Checked]) -> Vec<(&'static str, f64)> {
    let checked: Vec<&Checked> = all.iter().filter(|c| c.slack <= 1e-9).collect();
    eprintln!(
        "{name}: {} agent-steps checked; {} with zero slack, summarized below (the others, \
         max slack {:.2e}, were checked against their slack); worst excess (value − limit, \
         ≤ 0 holds) against the MPC's limit / the true limit:",
        all.len(),
        checked.len(),
        all.iter().map(|c| c.slack).fold(0.0, f64::max)
    );
    let effect = checked
        .iter()
        .map(|c| c.report.force_attitude_effect)
        .fold(0.0, f64::max);
    let cmd = checked
        .iter()
        .map(|c| c.report.force0_vs_command.max(c.report.torque0_vs_command))
        .fold(0.0, f64::max);
    let out = GROUPS
        .iter()
        .map(|(g, pick)| {
            let worst = checked
                .iter()
                .max_by(|a, b| pick(&a.report).tight.total_cmp(&pick(&b.report).tight))
                .unwrap();
            let e = pick(&worst.report);
            let truth = checked
                .iter()
                .map(|c| pick(&c.report).truth)
                .fold(f64::NEG_INFINITY, f64::max);
            eprintln!(
                "  {g:<20} {:>11.3e} / {:>11.3e}   ({}, k = {})",
                e.tight, truth, worst.label, e.k
            );
            (*g, e.tight)
        })
        .collect();
    eprintln!(
        "  force change from the linearization attitude ≤ {effect:.3e} N; f_0, τ_0 vs the \
         inner loop's command ≤ {cmd:.1e}"
    );
    out
}

fn binding(worst: &[(&'static str, f64)], name: &str) -> bool {
    worst.iter().any(|(g, e)| *g == name && *e > -1e-6)
}

/// The paper scenario through the first 3 s: the force and torque limits bind while the
/// servicers accelerate and turn, then velocity and body rate ride their limits.
#[test]
fn paper_approach_predictions_meet_every_constraint() {
    let checked = run_and_check(Scenario::paper(), 1..=30);
    let worst = summarize("paper scenario, t = 0.1 … 3.0 s", &checked);
    assert!(checked.iter().all(|c| c.slack <= 1e-9));
    for g in ["force", "torque", "velocity", "angular_velocity"] {
        assert!(
            binding(&worst, g),
            "{g} never binds: the check would be vacuous"
        );
    }
}

/// A crowded variant of the paper scenario: servicer 1 heads for obstacle 1, placed on its
/// line of approach 1.4 m beyond the surface; servicer 2 starts 1.1 m beside servicer 1.
/// The obstacle and servicer keep-out rows bind.
#[test]
fn crowded_predictions_meet_keep_outs() {
    let mut sc = Scenario::paper();
    let p1 = sc.servicers[0].initial_position_m;
    let u = -p1.normalize();
    let e = u.cross(&Vector3::z()).normalize();
    sc.servicers[0].initial_velocity_mps = 0.3 * u;
    sc.obstacles[0].center_m = p1 + 3.0 * u;
    sc.servicers[1].initial_position_m = p1 + 1.1 * e;
    sc.servicers[1].initial_velocity_mps = Vector3::zeros();
    let checked = run_and_check(sc, 1..=15);
    let worst = summarize("crowded scenario, t = 0.1 … 1.5 s", &checked);
    for g in ["obstacle", "servicer", "force", "velocity"] {
        assert!(
            binding(&worst, g),
            "{g} never binds: the check would be vacuous"
        );
    }
}

/// The paper scenario with servicer 3 started 4.2 m from the target centre, closing at
/// 0.5 m/s: the target keep-out (`r_hold` = 3 m) binds.
#[test]
fn near_target_predictions_meet_target_keep_out() {
    let mut sc = Scenario::paper();
    let p3 = sc.servicers[2].initial_position_m.normalize();
    sc.servicers[2].initial_position_m = 4.2 * p3;
    sc.servicers[2].initial_velocity_mps = -0.5 * p3;
    let checked = run_and_check(sc, 1..=8);
    let worst = summarize("near-target scenario, t = 0.1 … 0.8 s", &checked);
    for g in ["target", "torque"] {
        assert!(
            binding(&worst, g),
            "{g} never binds: the check would be vacuous"
        );
    }
}
