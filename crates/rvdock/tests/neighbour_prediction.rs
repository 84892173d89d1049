//! The saturated neighbour prediction (`[controller] neighbour_prediction = "saturated"`):
//! unsaturated it is the paper's stabilized prediction, saturated it flies the neighbour no
//! faster than its thrust and velocity limits and as fast as its thrust allows, and a message
//! too old to roll out is predicted by free drift.

mod common;

use nalgebra::{Vector3, Vector6};
use rvdock::control::inner::cw_matrices;
use rvdock::control::{FreeDrift, NeighbourState};
use rvdock::plant::{exact_target_view, Truth};
use rvdock::scenario::schema::NeighbourPredictionKind;
use rvdock::scenario::Scenario;

/// Servicer 1's MPC of the paper scenario with one neighbour slot, predicting it by `kind`,
/// after one step with `nb` in that slot.
fn predicted(kind: NeighbourPredictionKind, nb: NeighbourState) -> (Scenario, Vec<Vector3<f64>>) {
    let (sc, mpc) = common::paper_first_step(|setup| setup.neighbour_prediction = kind, |_| nb);
    let path = (0..=sc.controller.horizon)
        .map(|k| mpc.predicted_neighbour_position(0, k).unwrap())
        .collect();
    (sc, path)
}

fn neighbour_at(error_m: Vector3<f64>, error_mps: Vector3<f64>, age_s: f64) -> NeighbourState {
    let sc = Scenario::paper();
    let truth = Truth::new(&sc);
    let port = sc.servicers[1].docking_port_m;
    let rf = exact_target_view(&truth)
        .predict(-age_s)
        .docking_reference(&port);
    NeighbourState {
        age_s,
        ..NeighbourState::new(rf.position_m + error_m, rf.velocity_mps + error_mps, port)
    }
}

#[test]
fn unsaturated_the_rollout_is_the_stabilized_prediction() {
    // Near its port the neighbour's inner loop stays inside f_max and v_max: the rollout's
    // substeps are the ZOH of the same error dynamics whose period ZOH is A_d, so the two
    // predictions agree to round-off.
    let dr = Vector3::new(0.05, -0.03, 0.04);
    let dv = Vector3::new(0.01, 0.0, -0.005);
    let nb = neighbour_at(dr, dv, 0.0);
    let (_, paper) = predicted(NeighbourPredictionKind::Stabilized, nb);
    let (_, rollout) = predicted(NeighbourPredictionKind::Saturated, nb);
    let tol = 1e-9;
    for (k, (p, q)) in paper.iter().zip(&rollout).enumerate() {
        let d = (p - q).norm();
        assert!(d < tol, "k = {k}: {d:.2e} m apart (tolerance {tol:.1e})");
    }
    assert_eq!(paper[0], rollout[0], "both start at the broadcast position");
}

#[test]
fn saturated_the_rollout_flies_as_fast_as_the_thrust_allows_and_no_faster() {
    // 25 m from its port and at rest in LVLH, the neighbour's PD demand (K_p |Δr| ≈ 14 m/s²)
    // is far beyond a_max = f_max/m = 0.8 m/s². The rollout's period-to-period second
    // differences stay within a_max (plus the CW terms, < 0.01 m/s² here), its per-axis speed
    // within v_max, and over the horizon it covers ½ a_max T² toward the port, within 5 %.
    let dr = Vector3::new(-10.0, 15.0, 17.0);
    let at_port = neighbour_at(dr, Vector3::zeros(), 0.0);
    let nb = NeighbourState::new(at_port.position_m, Vector3::zeros(), at_port.docking_port_m);
    let (sc, path) = predicted(NeighbourPredictionKind::Saturated, nb);
    let dt = sc.sim.mpc_dt_s;
    let a_max = sc.servicers[0].max_force_n / sc.servicers[0].mass_kg;
    let v_max = sc.controller.max_velocity_mps;
    for k in 1..path.len() {
        let step = path[k] - path[k - 1];
        assert!(step.amax() <= v_max * dt * (1.0 + 1e-12), "k = {k}: {step}");
        if k >= 2 {
            let second = (path[k] - 2.0 * path[k - 1] + path[k - 2]).norm() / (dt * dt);
            assert!(second <= a_max + 0.01, "k = {k}: {second} m/s²");
        }
    }
    let t = (path.len() - 1) as f64 * dt;
    let moved = (path[path.len() - 1] - path[0]).norm();
    let full = 0.5 * a_max * t * t;
    assert!(
        (moved - full).abs() < 0.05 * full,
        "moved {moved} m, ½ a_max T² = {full} m"
    );
    let toward = (path[path.len() - 1] - path[0])
        .normalize()
        .dot(&(-dr.normalize()));
    assert!(toward > 0.99, "direction cosine to the port {toward}");
    // The paper's prediction ignores the limit and moves it metres.
    let (_, paper) = predicted(NeighbourPredictionKind::Stabilized, nb);
    assert!((paper[paper.len() - 1] - paper[0]).norm() > 5.0 * full);
}

#[test]
fn a_message_too_old_to_roll_out_is_predicted_by_free_drift() {
    let nb = neighbour_at(
        Vector3::new(-5.0, 9.0, 8.0),
        Vector3::new(0.4, -0.7, -0.2),
        0.0,
    );
    let nb = NeighbourState { age_s: 20.0, ..nb };
    let (sc, path) = predicted(NeighbourPredictionKind::Saturated, nb);
    let truth = Truth::new(&sc);
    let (a_v, a_r) = cw_matrices(truth.orbit.mean_motion_radps());
    let drift = FreeDrift::new(&a_v, &a_r, sc.sim.mpc_dt_s, 300);
    let mut x = Vector6::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&nb.position_m);
    x.fixed_rows_mut::<3>(3).copy_from(&nb.velocity_mps);
    for (k, p) in path.iter().enumerate() {
        let oracle = (drift.power(200 + k) * x).fixed_rows::<3>(0).into_owned();
        assert!((p - oracle).norm() < 1e-9, "k = {k}");
    }
}
