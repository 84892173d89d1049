//! The inner loop turns the plant into the LTI error model (paper eq. 19–21): on the CW truth
//! the closed-loop error after one MPC period equals `A_d X_0 + B_d U` to integration accuracy.

use nalgebra::Vector3;
use rvdock::agent::ServicerAgent;
use rvdock::control::inner::tracking_error;
use rvdock::control::model::{Input6, State12};
use rvdock::control::ErrorModel;
use rvdock::scenario::{Scenario, TruthKind};
use rvdock::sim::measure;
use rvdock::sim::truth::Truth;

fn cw_paper() -> Scenario {
    let mut sc = Scenario::paper();
    sc.sim.truth = TruthKind::Cw;
    sc
}

/// Propagate the CW truth for `steps` integrator steps under the inner loop with the correction
/// `u` held, and return (X_0, X_end) of servicer 0.
fn closed_loop(sc: &Scenario, u: &Input6, steps: usize) -> (State12, State12) {
    let mut truth = Truth::new(sc);
    let n = truth.orbit.mean_motion_radps();
    let mut agent = ServicerAgent::new(
        &sc.servicers[0],
        &sc.controller,
        &[],
        sc.servicers.len() - 1,
        n,
        sc.sim.mpc_dt_s,
    )
    .unwrap();
    agent.set_correction(*u);
    let port = agent.docking_port_m();
    let err = |truth: &Truth| {
        let v = measure::target_view(truth);
        let own = measure::own_state(truth, 0);
        tracking_error(&own, &v, &v.docking_reference(&port))
    };
    let x0 = err(&truth);
    let ns = sc.servicers.len();
    for _ in 0..steps {
        let view = measure::target_view(&truth);
        let own = measure::own_state(&truth, 0);
        let c = agent.command(&own, &view);
        let mut f = vec![Vector3::zeros(); ns];
        let mut t = vec![Vector3::zeros(); ns];
        f[0] = c.force_body_n;
        t[0] = c.torque_body_nm;
        truth.step(&f, &t, sc.sim.integrator_dt_s);
    }
    (x0, err(&truth))
}

#[test]
fn translational_error_follows_the_lti_model_on_cw_truth() {
    let sc = cw_paper();
    let model = ErrorModel::new(&sc.controller, sc.sim.mpc_dt_s).unwrap();
    let u = Input6::new(0.3, -0.2, 0.1, 0.05, -0.02, 0.04);
    let (x0, x1) = closed_loop(&sc, &u, sc.sim.substeps);
    let pred = model.ad * x0 + model.bd * u;
    let dr = (x1.fixed_rows::<3>(0) - pred.fixed_rows::<3>(0)).norm();
    let dv = (x1.fixed_rows::<3>(3) - pred.fixed_rows::<3>(3)).norm();
    // RK4 with the force held over each 10 ms step: the hold, not RK4, sets the error.
    assert!(dr < 1e-6, "Δr mismatch {dr} m");
    assert!(dv < 1e-5, "Δṙ mismatch {dv} m/s");
}

#[test]
fn rotational_rate_error_follows_the_lti_model_for_small_errors() {
    // Start the servicer aligned with the target and at its rate, so that Δφ is small and the
    // linearization Δφ̇ ≈ Δω holds; then Δω̇ = −K_c Δφ − K_w Δω + Δβ exactly.
    let mut sc = cw_paper();
    let s = &mut sc.servicers[0];
    s.initial_rotation_vector_rad = sc.target.initial_rotation_vector_rad;
    s.initial_angular_velocity_radps = sc.target.angular_velocity_radps;
    let model = ErrorModel::new(&sc.controller, sc.sim.mpc_dt_s).unwrap();
    let u = Input6::new(0.0, 0.0, 0.0, 0.01, -0.02, 0.015);
    let (x0, x1) = closed_loop(&sc, &u, sc.sim.substeps);
    let pred = model.ad * x0 + model.bd * u;
    let dphi = (x1.fixed_rows::<3>(6) - pred.fixed_rows::<3>(6)).norm();
    let dw = (x1.fixed_rows::<3>(9) - pred.fixed_rows::<3>(9)).norm();
    assert!(dw < 1e-6, "Δω mismatch {dw}");
    assert!(dphi < 1e-6, "Δφ mismatch {dphi}");
}
