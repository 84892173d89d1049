//! Fault detection, isolation and recovery on board: the navigation guard, the neighbour
//! trackers (aged messages, free-drift detection), and the MPC's aged and drifting neighbour
//! predictions, each against an oracle.

use nalgebra::{Vector3, Vector6};
use rvdock::agent::{Agent, Measurements, NavGuard, NavStatus};
use rvdock::control::inner::cw_matrices;
use rvdock::control::{FreeDrift, NeighbourState, NeighbourTracker, TrackerEvent};
use rvdock::plant::{exact_own_state, exact_target_view, Truth};
use rvdock::scenario::Scenario;

fn paper_bits() -> (Scenario, Truth) {
    let sc = Scenario::paper();
    let truth = Truth::new(&sc);
    (sc, truth)
}

fn drift(sc: &Scenario, truth: &Truth) -> FreeDrift {
    let (a_v, a_r) = cw_matrices(truth.orbit.mean_motion_radps());
    FreeDrift::new(&a_v, &a_r, sc.sim.mpc_dt_s, 20)
}

fn x6(r: Vector3<f64>, v: Vector3<f64>) -> Vector6<f64> {
    let mut x = Vector6::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&r);
    x.fixed_rows_mut::<3>(3).copy_from(&v);
    x
}

#[test]
fn free_drift_power_by_squaring_matches_repeated_steps() {
    let (sc, truth) = paper_bits();
    let d = drift(&sc, &truth);
    let mut p = d.power(1);
    for _ in 1..57 {
        p *= d.power(1);
    }
    assert!((d.power(57) - p).abs().max() < 1e-12);
    // The CW transition keeps a relative equilibrium: r = (0, y0, 0), ṙ = 0 stays put.
    let x = x6(Vector3::new(0.0, 10.0, 0.0), Vector3::zeros());
    assert!((d.power(400) * x - x).norm() < 1e-9);
}

#[test]
fn nav_guard_passes_valid_measurements_unchanged() {
    let (sc, truth) = paper_bits();
    let mut g = NavGuard::new(sc.agent_config(0).unwrap().mpc.inner, 10.0);
    let m = (exact_own_state(&truth, 0), exact_target_view(&truth));
    let (s, est) = g.update(Some(m));
    assert_eq!(s, NavStatus::Measured);
    assert_eq!(est, Some(m));
}

#[test]
fn nav_guard_rejects_nan_and_dead_reckons_free_drift_exactly_enough() {
    let (sc, truth) = paper_bits();
    let mut g = NavGuard::new(sc.agent_config(0).unwrap().mpc.inner, 10.0);
    let mut m = (exact_own_state(&truth, 0), exact_target_view(&truth));
    m.0.angular_velocity_radps = Vector3::zeros();
    g.update(Some(m));
    // 5 s of NaN measurements with zero input: the estimate must follow CW free drift.
    let mut bad = m;
    bad.0.position_m.x = f64::NAN;
    let h = 0.01;
    let mut last = None;
    for _ in 0..500 {
        let (s, est) = g.update(Some(bad));
        assert_eq!(s, NavStatus::Rejected);
        last = est;
        g.propagate(&Vector3::zeros(), &Vector3::zeros(), h);
    }
    let (s, est) = g.update(None);
    assert_eq!(s, NavStatus::DeadReckoned);
    let (own, _) = est.unwrap();
    assert!(last.is_some());
    let d = drift(&sc, &truth);
    let oracle = d.power(50) * x6(m.0.position_m, m.0.velocity_mps);
    let err = (x6(own.position_m, own.velocity_mps) - oracle).norm();
    assert!(err < 1e-5, "dead reckoning error {err:e} after 5 s");
    // Every number the controller may see is finite.
    assert!(own
        .position_m
        .iter()
        .chain(own.velocity_mps.iter())
        .all(|v| v.is_finite()));
}

/// The guard advances its estimate when it next needs it (a dropout), not at each
/// `propagate`: over a pattern of measurements and dropouts under changing inputs, what it
/// gives is, to the bit, what a guard made to advance at every step gives.
#[test]
fn nav_guard_dead_reckons_lazily_to_the_bit() {
    let (sc, truth) = paper_bits();
    let inner = sc.agent_config(0).unwrap().mpc.inner;
    let (mut lazy, mut eager) = (NavGuard::new(inner, 10.0), NavGuard::new(inner, 10.0));
    let m = (exact_own_state(&truth, 0), exact_target_view(&truth));
    for k in 0..300_u32 {
        let t = f64::from(k) * 0.01;
        // Dropouts in runs of one to seven ticks, a valid measurement between them.
        let meas = (k % 11 == 0 || k % 13 == 0).then(|| {
            let mut mk = m;
            mk.0.position_m.x += 1e-3 * t;
            mk
        });
        let (a, b) = (lazy.update(meas), eager.update(meas));
        assert_eq!(a, b, "tick {k}");
        let force = Vector3::new(t.sin(), 2.0 * t.cos(), -0.5) * 20.0;
        let torque = Vector3::new(0.3 * t, -1.0, t.cos()) * 4.0;
        lazy.propagate(&force, &torque, 0.01);
        eager.propagate(&force, &torque, 0.01);
        // Make the eager guard advance now: a dropout that brings nothing new.
        eager.update(None);
    }
}

#[test]
fn nav_guard_gives_up_after_max_dead_reckoning_and_recovers() {
    let (sc, truth) = paper_bits();
    let mut g = NavGuard::new(sc.agent_config(0).unwrap().mpc.inner, 0.5);
    // No valid measurement yet: nothing to dead-reckon.
    assert_eq!(g.update(None), (NavStatus::Lost, None));
    let m = (exact_own_state(&truth, 0), exact_target_view(&truth));
    g.update(Some(m));
    let mut statuses = Vec::new();
    for _ in 0..100 {
        statuses.push(g.update(None).0);
        g.propagate(&Vector3::zeros(), &Vector3::zeros(), 0.01);
    }
    assert!(statuses[..51].iter().all(|s| *s == NavStatus::DeadReckoned));
    assert!(statuses[52..].iter().all(|s| *s == NavStatus::Lost));
    assert_eq!(g.update(None).1, None);
    assert_eq!(g.update(Some(m)), (NavStatus::Measured, Some(m)));
}

fn msg(r: Vector3<f64>, v: Vector3<f64>, age_s: f64) -> NeighbourState {
    NeighbourState {
        age_s,
        ..NeighbourState::new(r, v, Vector3::new(0.0, 0.0, -1.0))
    }
}

#[test]
fn tracker_ages_the_last_message_and_ignores_older_and_non_finite_ones() {
    let (sc, truth) = paper_bits();
    let d = drift(&sc, &truth);
    let f = Scenario::paper().agent_config(0).unwrap().fdir.drift;
    let mut tr = NeighbourTracker::default();
    let (none, _) = tr.update(0.0, None, &d, &f);
    assert!(none.is_none(), "no message yet: rows off");
    let m0 = msg(Vector3::new(1.0, 2.0, 3.0), Vector3::zeros(), 0.2);
    let (s, _) = tr.update(1.0, Some(&m0), &d, &f);
    assert!((s.unwrap().age_s - 0.2).abs() < 1e-12);
    let (s, _) = tr.update(1.3, None, &d, &f);
    assert!(
        (s.unwrap().age_s - 0.5).abs() < 1e-12,
        "aged by the 0.3 s without news"
    );
    // An older message (sent at 0.7 < 0.8) changes nothing.
    let older = msg(Vector3::new(9.0, 9.0, 9.0), Vector3::zeros(), 0.7);
    let (s, _) = tr.update(1.4, Some(&older), &d, &f);
    assert_eq!(s.unwrap().position_m, m0.position_m);
    // A NaN message is dropped and counted.
    let nan = msg(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros(), 0.0);
    let (s, _) = tr.update(1.5, Some(&nan), &d, &f);
    assert_eq!(s.unwrap().position_m, m0.position_m);
    assert_eq!(tr.rejected, 1);
}

/// Feed a tracker the states of a trajectory (one per MPC step); return the detection times.
fn detections(
    traj: impl Fn(usize) -> (Vector3<f64>, Vector3<f64>),
    steps: usize,
) -> Vec<(f64, TrackerEvent)> {
    let (sc, truth) = paper_bits();
    let d = drift(&sc, &truth);
    let f = Scenario::paper().agent_config(0).unwrap().fdir.drift;
    let mut tr = NeighbourTracker::default();
    let mut out = Vec::new();
    for k in 0..steps {
        let (r, v) = traj(k);
        let (_, e) = tr.update(k as f64 * 0.1, Some(&msg(r, v, 0.0)), &d, &f);
        for e in e.into_iter().flatten() {
            out.push((k as f64 * 0.1, e));
        }
    }
    out
}

#[test]
fn tracker_detects_free_drift_after_drift_detect_s_and_clears_on_thrust() {
    let (sc, truth) = paper_bits();
    let d = drift(&sc, &truth);
    let x0 = x6(
        Vector3::new(-8.0, 15.0, 16.0),
        Vector3::new(0.3, -0.5, -0.6),
    );
    // Thrusting (0.05 m/s² along x) for 3 s, then free drift for 3 s, then thrust again.
    let traj = |k: usize| {
        let t = k as f64 * 0.1;
        let drift_state = |x: Vector6<f64>, steps: usize| d.power(steps) * x;
        let a = 0.05;
        let x = if t < 3.0 - 1e-9 {
            // Constant acceleration on top of the drift (exact enough over 3 s for this test).
            let mut x = drift_state(x0, k);
            x[0] += 0.5 * a * t * t;
            x[3] += a * t;
            x
        } else {
            let mut x30 = drift_state(x0, 30);
            x30[0] += 0.5 * a * 9.0;
            x30[3] += a * 3.0;
            let mut x = drift_state(x30, k - 30);
            if t > 6.0 + 1e-9 {
                let tt = t - 6.0;
                x[0] += 0.5 * a * tt * tt;
                x[3] += a * tt;
            }
            x
        };
        (
            x.fixed_rows::<3>(0).into_owned(),
            x.fixed_rows::<3>(3).into_owned(),
        )
    };
    let ev = detections(traj, 90);
    assert_eq!(ev.len(), 2, "{ev:?}");
    assert_eq!(ev[0].1, TrackerEvent::DriftDetected);
    assert!(
        (ev[0].0 - 4.0).abs() < 0.15,
        "detected at {} (drift from 3 s, window 1 s)",
        ev[0].0
    );
    assert_eq!(ev[1].1, TrackerEvent::DriftCleared);
    assert!((ev[1].0 - 6.1).abs() < 0.15, "cleared at {}", ev[1].0);
}

#[test]
fn tracker_never_flags_a_servicer_docked_on_the_rotating_port() {
    // A docked servicer follows its port: r = R(t) p with the paper's tumble, about 0.3 m/s².
    let (_, truth) = paper_bits();
    let view0 = exact_target_view(&truth);
    let port = Vector3::new(0.0, 0.0, 1.0);
    let traj = |k: usize| {
        let v = view0.predict(k as f64 * 0.1);
        let rf = v.docking_reference(&port);
        (rf.position_m, rf.velocity_mps)
    };
    assert!(detections(traj, 300).is_empty());
}

/// An agent for servicer 1 of the paper, planned once with `neighbours`.
fn plan_with(neighbours: &[Option<NeighbourState>]) -> Agent {
    let (sc, truth) = paper_bits();
    let mut agent = Agent::new(sc.agent_config(0).unwrap()).unwrap();
    let m = Measurements::complete(&exact_own_state(&truth, 0), &exact_target_view(&truth));
    agent.sense(5.0, &m);
    agent.plan(5.0, neighbours);
    agent
}

#[test]
fn an_aged_message_predicts_what_a_fresh_one_would_under_the_stabilized_model() {
    // Neighbour j follows its stabilized model exactly: its error at the send time t − a is
    // x_s; now it is A_d^(a/Δt) x_s. An aged message from t − a must give the MPC the same
    // predicted positions as a fresh one from t.
    let (sc, truth) = paper_bits();
    let view = exact_target_view(&truth);
    let port = sc.servicers[1].docking_port_m;
    let age_steps = 7;
    let a = age_steps as f64 * sc.sim.mpc_dt_s;
    let rf_then = view.predict(-a).docking_reference(&port);
    let dr = Vector3::new(-6.0, 14.0, 12.0);
    let dv = Vector3::new(0.1, -0.3, 0.2);
    let aged = NeighbourState {
        age_s: a,
        ..NeighbourState::new(rf_then.position_m + dr, rf_then.velocity_mps + dv, port)
    };
    let model = sc.error_model().unwrap();
    let mut x = nalgebra::SVector::<f64, 12>::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&dr);
    x.fixed_rows_mut::<3>(3).copy_from(&dv);
    for _ in 0..age_steps {
        x = model.ad * x;
    }
    let rf_now = view.docking_reference(&port);
    let fresh = NeighbourState::new(
        rf_now.position_m + x.fixed_rows::<3>(0),
        rf_now.velocity_mps + x.fixed_rows::<3>(3),
        port,
    );
    let far = NeighbourState::new(
        Vector3::new(30.0, 30.0, 30.0),
        Vector3::zeros(),
        sc.servicers[2].docking_port_m,
    );
    let a1 = plan_with(&[Some(aged), Some(far)]);
    let a2 = plan_with(&[Some(fresh), Some(far)]);
    for k in 0..=sc.controller.horizon {
        let p1 = a1.mpc().predicted_neighbour_position(0, k).unwrap();
        let p2 = a2.mpc().predicted_neighbour_position(0, k).unwrap();
        assert!((p1 - p2).norm() < 1e-9, "k = {k}: {p1} vs {p2}");
    }
}

#[test]
fn a_drifting_neighbour_is_predicted_by_free_drift_from_its_aged_state() {
    let (sc, truth) = paper_bits();
    let d = drift(&sc, &truth);
    let r = Vector3::new(-5.0, 9.0, 8.0);
    let v = Vector3::new(0.4, -0.7, -0.2);
    let nb = NeighbourState {
        age_s: 0.3,
        drifting: true,
        ..NeighbourState::new(r, v, sc.servicers[1].docking_port_m)
    };
    // The agent's tracker sets `drifting` itself; hand it to the MPC directly.
    let mut setup = sc.agent_config(0).unwrap().mpc;
    setup.neighbours = 1;
    let mut mpc = rvdock::control::Mpc::new(setup).unwrap();
    let own = exact_own_state(&truth, 0);
    let view = exact_target_view(&truth);
    let rf = view.docking_reference(&sc.servicers[0].docking_port_m);
    let x0 = rvdock::control::inner::tracking_error(&own, &view, &rf);
    mpc.step(&rvdock::control::MpcInput {
        x0: &x0,
        own: &own,
        view: &view,
        port_m: &sc.servicers[0].docking_port_m,
        neighbours: &[Some(nb)],
        holding_radius_m: 3.0,
        nav: Default::default(),
    });
    for k in 0..=sc.controller.horizon {
        let p = mpc.predicted_neighbour_position(0, k).unwrap();
        let oracle = (d.power(3 + k) * x6(r, v)).fixed_rows::<3>(0).into_owned();
        assert!((p - oracle).norm() < 1e-12, "k = {k}");
    }
}
