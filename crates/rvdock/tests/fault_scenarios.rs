//! The flight-fault scenarios of `scenarios/faults/`, each a full 40 s closed loop (run in
//! release mode: about 10 s each). Each test states what the scenario must show; the figures
//! are those of `summary.json`.

use rvdock::scenario::Scenario;
use rvdock::sim::{run, RunResult, Summary};
use std::path::Path;

fn run_file(name: &str) -> RunResult {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/faults")
        .join(name);
    let sc = Scenario::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
    let r = run(&sc).unwrap();
    // Whatever the fault: every recorded number finite, nothing non-finite reached the plant.
    for s in &r.samples {
        for v in [
            s.position_m,
            s.velocity_mps,
            s.force_n,
            s.torque_nm,
            s.force_cmd_n,
        ] {
            assert!(v.iter().all(|x| x.is_finite()), "{name}: t = {}", s.t_s);
        }
    }
    assert_eq!(r.summary.faults.nonfinite_commands_blocked, 0, "{name}");
    assert!(r.summary.faults.injected, "{name}");
    r
}

/// No pair closer than `r_CAS` (1 m) at any integrator step.
fn no_collision(s: &Summary) {
    assert_eq!(
        s.violations.servicer, 0,
        "{}: pairs {:#?}",
        s.scenario, s.servicer_pairs
    );
    for p in &s.servicer_pairs {
        assert!(p.min_separation_m >= 1.0, "{}: {p:?}", s.scenario);
    }
}

fn docked(s: &Summary, ids: &[usize]) {
    for &i in ids {
        assert!(
            s.servicers[i - 1].docked,
            "{}: servicer {i} did not dock",
            s.scenario
        );
    }
}

fn kinds(s: &Summary) -> Vec<&'static str> {
    s.faults.events.iter().map(|e| e.kind.as_str()).collect()
}

#[test]
fn half_the_messages_lost() {
    let s = run_file("message-loss-50.toml").summary;
    no_collision(&s);
    assert!(s.docked_all);
    assert_eq!(s.violations.total(), 0, "{:?}", s.violations);
    let m = &s.faults.messages;
    assert_eq!(m.sent, 6 * 401);
    let lost = m.lost as f64 / m.sent as f64;
    assert!((0.45..0.55).contains(&lost), "lost fraction {lost}");
    assert!(
        m.max_age_used_s >= 0.3,
        "stale messages were used: {}",
        m.max_age_used_s
    );
}

#[test]
fn every_message_half_a_second_late() {
    let s = run_file("message-delay-0.5s.toml").summary;
    no_collision(&s);
    assert!(s.docked_all);
    assert_eq!(s.violations.total(), 0, "{:?}", s.violations);
    assert_eq!(s.faults.messages.lost, 0);
    assert!((s.faults.messages.max_age_used_s - 0.5).abs() < 1e-9);
}

#[test]
fn messages_lost_and_late() {
    let s = run_file("message-loss-and-delay.toml").summary;
    no_collision(&s);
    assert!(s.docked_all);
    assert_eq!(s.violations.total(), 0, "{:?}", s.violations);
}

#[test]
fn a_servicer_stops_controlling_at_10_s_and_the_others_keep_clear() {
    let s = run_file("stop-control-10s.toml").summary;
    no_collision(&s);
    docked(&s, &[1, 2]);
    assert!(!s.servicers[2].docked);
    assert_eq!(s.faults.control_stopped_at_s, [None, None, Some(10.0)]);
    // Both others switch to free drift one drift_detect_s after the stop.
    let det: Vec<_> = s
        .faults
        .events
        .iter()
        .filter(|e| e.kind.as_str() == "neighbour_drift_detected")
        .collect();
    assert_eq!(det.len(), 2, "{det:?}");
    assert!(det.iter().all(|e| (e.t_s - 11.0).abs() < 0.05), "{det:?}");
    // The drifter's own violations are its own: the others have none.
    assert_eq!(s.servicers[0].violations.total(), 0);
    assert_eq!(s.servicers[1].violations.total(), 0);
}

#[test]
fn without_the_drift_switch_the_stopped_servicer_is_not_avoided() {
    // The same run, predicting the drifter toward its port as the paper does: servicer 1 comes
    // closer than r_CAS. This is why the switch exists.
    let s = run_file("stop-control-10s-no-detection.toml").summary;
    assert_eq!(s.faults.drift_detections, 0);
    let p13 = &s.servicer_pairs[1];
    assert_eq!(p13.ids, [1, 3]);
    assert!(p13.min_separation_m < 1.0, "{p13:?}");
    assert!(p13.violations > 0);
}

#[test]
fn a_stopped_servicer_with_lost_and_late_messages() {
    let s = run_file("stop-control-and-comms.toml").summary;
    no_collision(&s);
    docked(&s, &[1, 2]);
    assert_eq!(s.faults.drift_detections, 2);
}

#[test]
fn a_stopped_servicer_whose_path_is_clear() {
    let s = run_file("stop-control-10s-servicer2.toml").summary;
    no_collision(&s);
    docked(&s, &[1, 3]);
    assert_eq!(s.faults.drift_detections, 2);
}

#[test]
fn a_thruster_axis_stuck_at_zero() {
    // Servicer 1 is not told; with one body axis of thrust gone it cannot track the tumbling
    // port and does not dock, but nobody collides and the others dock.
    let s = run_file("thruster-stuck.toml").summary;
    no_collision(&s);
    docked(&s, &[2, 3]);
    assert!(!s.servicers[0].docked);
    assert!(s.faults.actuator_clipped_steps > 0);
    assert_eq!(kinds(&s), ["actuator_fault"]);
}

#[test]
fn a_torque_axis_limited_to_a_quarter() {
    let s = run_file("torque-limited.toml").summary;
    no_collision(&s);
    assert!(s.docked_all);
    assert!(s.faults.actuator_clipped_steps > 0);
}

#[test]
fn a_three_second_navigation_dropout_is_dead_reckoned() {
    let s = run_file("nav-dropout.toml").summary;
    no_collision(&s);
    assert!(s.docked_all);
    assert_eq!(s.faults.nav.dead_reckoned_steps, 300);
    assert_eq!(s.faults.nav.lost_steps, 0);
}

#[test]
fn nan_navigation_never_reaches_the_controller() {
    let s = run_file("nav-nan.toml").summary;
    no_collision(&s);
    assert!(s.docked_all);
    assert_eq!(s.faults.nav.rejected_steps, 100);
    assert_eq!(s.mpc.failures, 0);
}

#[test]
fn a_dropout_longer_than_dead_reckoning_allows() {
    let r = run_file("nav-dropout-long.toml");
    let s = &r.summary;
    no_collision(s);
    assert!(s.docked_all, "servicer 2 recovers and docks late");
    assert_eq!(s.faults.nav.dead_reckoned_steps, 500);
    assert_eq!(s.faults.nav.lost_steps, 1000);
    let k = kinds(s);
    for want in [
        "nav_dead_reckoning",
        "nav_lost",
        "neighbour_silent",
        "nav_recovered",
        "neighbour_heard",
    ] {
        assert!(k.contains(&want), "{want} missing from {k:?}");
    }
    // Without navigation (from 11 s) servicer 2 broadcasts nothing; once its last message
    // (10.9 s) is older than neighbour_silence_s (2 s), the others predict it by free drift,
    // until they hear it again (21 s).
    let silence = rvdock::scenario::FdirSection::default().neighbour_silence_s;
    for x in r.samples.iter().filter(|x| x.id != 2) {
        let silent = x.t_s > 10.9 + silence + 1e-9 && x.t_s < 21.0 - 1e-9;
        assert_eq!(
            x.drifting_neighbours,
            usize::from(silent),
            "servicer {} at t = {}",
            x.id,
            x.t_s
        );
    }
    // While lost, servicer 2 commanded nothing and its MPC was idle.
    for x in r
        .samples
        .iter()
        .filter(|x| x.id == 2 && (11.0..21.0).contains(&x.t_s))
    {
        assert_eq!(x.mpc_status.as_str(), "nav_lost", "t = {}", x.t_s);
        assert_eq!(x.force_cmd_n.norm(), 0.0);
    }
}
