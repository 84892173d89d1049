//! The inner loop turns the plant into the LTI error model (paper eq. (22)–(27)). The model
//! assumes a continuous inner loop; rvdock's runs digitally at the integrator rate `h`, holding
//! each command over one step. So on the CW truth the closed-loop error after one MPC period
//! equals `A_d X_0 + B_d U` up to the hold, an O(h) term: the oracle is that the mismatch
//! vanishes at first order as `h → 0`.

use nalgebra::Vector3;
use rvdock::agent::Agent;
use rvdock::control::inner::tracking_error;
use rvdock::control::model::{Input6, State12};
use rvdock::plant::Truth;
use rvdock::plant::{exact_own_state, exact_target_view};
use rvdock::scenario::{Scenario, TruthKind};

fn cw_paper() -> Scenario {
    let mut sc = Scenario::paper();
    sc.sim.truth = TruthKind::Cw;
    sc
}

/// Propagate the CW truth for `steps` integrator steps under the inner loop with the correction
/// `u` held, and return (X_0, X_end) of servicer 0.
fn closed_loop(sc: &Scenario, u: &Input6, h: f64) -> (State12, State12) {
    let steps = (sc.sim.mpc_dt_s / h).round() as usize;
    let mut truth = Truth::new(sc);
    let mut cfg = sc.agent_config(0).unwrap();
    cfg.mpc.obstacles.clear();
    let mut agent = Agent::new(cfg).unwrap();
    agent.set_correction(*u);
    let port = agent.docking_port_m();
    let err = |truth: &Truth| {
        let v = exact_target_view(truth);
        let own = exact_own_state(truth, 0);
        tracking_error(&own, &v, &v.docking_reference(&port))
    };
    let x0 = err(&truth);
    let ns = sc.servicers.len();
    for _ in 0..steps {
        let view = exact_target_view(&truth);
        let own = exact_own_state(&truth, 0);
        let c = agent.command_for(&own, &view);
        let mut f = vec![Vector3::zeros(); ns];
        let mut t = vec![Vector3::zeros(); ns];
        f[0] = c.force_body_n;
        t[0] = c.torque_body_nm;
        truth.step(&f, &t, h);
    }
    (x0, err(&truth))
}

#[test]
fn translational_error_follows_the_lti_model_on_cw_truth() {
    let sc = cw_paper();
    let model = sc.error_model().unwrap();
    let u = Input6::new(0.3, -0.2, 0.1, 0.05, -0.02, 0.04);
    let mismatch = |h: f64| {
        let (x0, x1) = closed_loop(&sc, &u, h);
        let pred = model.ad * x0 + model.bd * u;
        (x1.fixed_rows::<6>(0) - pred.fixed_rows::<6>(0)).norm()
    };
    let (e1, e2, e3) = (mismatch(0.01), mismatch(0.005), mismatch(0.0005));
    // First order in h: halving h halves the mismatch; at h = 0.5 ms it is 20× smaller still.
    assert!((1.8..2.2).contains(&(e1 / e2)), "order: {e1} / {e2}");
    assert!(e3 < e1 / 15.0, "{e3} vs {e1}");
    // Starting 24 m off, the PD force is ~2 kN (13 m/s²): the hold then costs ~1 cm/s per period.
    assert!(e1 < 2e-2, "{e1}");
}

#[test]
fn rotational_rate_error_follows_the_lti_model_for_small_errors() {
    // Start the servicer aligned with the target and at its rate, so that Δφ is small and the
    // linearization Δφ̇ ≈ Δω holds; then Δω̇ = −K_c Δφ − K_w Δω + Δβ exactly.
    let mut sc = cw_paper();
    let s = &mut sc.servicers[0];
    s.initial_rotation_vector_rad = sc.target.initial_rotation_vector_rad;
    s.initial_angular_velocity_radps = sc.target.angular_velocity_radps;
    let model = sc.error_model().unwrap();
    let u = Input6::new(0.0, 0.0, 0.0, 0.01, -0.02, 0.015);
    let mismatch = |h: f64| {
        let (x0, x1) = closed_loop(&sc, &u, h);
        let pred = model.ad * x0 + model.bd * u;
        (x1.fixed_rows::<6>(6) - pred.fixed_rows::<6>(6)).norm()
    };
    let (e1, e2, e3) = (mismatch(0.01), mismatch(0.005), mismatch(0.0005));
    assert!((1.7..2.3).contains(&(e1 / e2)), "order: {e1} / {e2}");
    assert!(e3 < e1 / 10.0, "{e3} vs {e1}");
}
