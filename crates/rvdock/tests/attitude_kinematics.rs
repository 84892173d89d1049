//! For large attitude errors the LTI model's `Δφ̇ = Δω` departs from the kinematics
//! `Δφ̇ = J_r⁻¹(Δφ) Δω`. The MPC corrects its end-of-hold torque row of the applied interval to
//! first order; this checks the correction against the truth: after one MPC period under the
//! inner loop, the true `Δφ` is closer to the corrected prediction than to the LTI one.

use nalgebra::Vector3;
use rvdock::agent::{Observation, ServicerAgent};
use rvdock::control::inner::tracking_error;
use rvdock::math::so3;
use rvdock::scenario::{Scenario, TruthKind};
use rvdock::sim::{measure, truth::Truth};

#[test]
fn corrected_attitude_prediction_beats_the_lti_one_for_large_errors() {
    let mut sc = Scenario::paper();
    sc.sim.truth = TruthKind::Cw;
    let mut truth = Truth::new(&sc);
    let n = truth.orbit.mean_motion_radps();
    let ns = sc.servicers.len();
    let mut agents: Vec<ServicerAgent> = sc
        .servicers
        .iter()
        .map(|s| {
            ServicerAgent::new(s, &sc.controller, &sc.obstacles, ns - 1, n, sc.sim.mpc_dt_s)
                .unwrap()
        })
        .collect();
    let mut worst_ratio: f64 = 0.0;
    let mut checked = 0;
    for _step in 0..30 {
        let view = measure::target_view(&truth);
        let mut preds = Vec::new();
        for i in 0..ns {
            let slots: Vec<_> = (0..ns)
                .filter(|&j| j != i)
                .map(|j| {
                    Some(measure::neighbour_message(
                        &truth,
                        j,
                        &sc.servicers[j].docking_port_m,
                    ))
                })
                .collect();
            let obs = Observation {
                time_s: 0.0,
                own: measure::own_state(&truth, i),
                target: view,
                neighbours: &slots,
            };
            agents[i].plan(&obs);
            let p = agents[i].mpc().predicted_errors();
            preds.push((
                p[0].fixed_rows::<3>(6).into_owned(),
                p[1].fixed_rows::<3>(6).into_owned(),
            ));
        }
        for _ in 0..sc.sim.substeps {
            let view = measure::target_view(&truth);
            let mut f = vec![Vector3::zeros(); ns];
            let mut t = vec![Vector3::zeros(); ns];
            for i in 0..ns {
                let c = agents[i].command(&measure::own_state(&truth, i), &view);
                f[i] = c.force_body_n.map(|v| v.clamp(-120.0, 120.0));
                t[i] = c.torque_body_nm.map(|v| v.clamp(-40.0, 40.0));
            }
            truth.step(&f, &t, sc.sim.integrator_dt_s);
        }
        let view = measure::target_view(&truth);
        for i in 0..ns {
            let (phi0, phi1_lti) = preds[i];
            if phi0.norm() < 1.0 || phi0.norm() > 3.0 {
                continue;
            }
            let rf = view.docking_reference(&sc.servicers[i].docking_port_m);
            let phi_true = tracking_error(&measure::own_state(&truth, i), &view, &rf)
                .fixed_rows::<3>(6)
                .into_owned();
            let jr = so3::right_jacobian_inv(&(0.5 * (phi0 + phi1_lti)));
            let phi1_corr = phi0 + jr * (phi1_lti - phi0);
            let e_lti = (phi1_lti - phi_true).norm();
            let e_corr = (phi1_corr - phi_true).norm();
            worst_ratio = worst_ratio.max(e_corr / e_lti);
            checked += 1;
        }
    }
    assert!(checked > 20, "only {checked} large-error samples");
    assert!(
        worst_ratio < 0.5,
        "corrected prediction not clearly better: worst ratio {worst_ratio}"
    );
}
