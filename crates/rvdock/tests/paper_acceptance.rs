//! The paper scenario's acceptance figures, on both truth models. Run these in
//! release mode (`cargo test --release`): each is one full 40 s, 3-servicer closed loop.

use rvdock::scenario::{Scenario, TruthKind};
use rvdock::sim::{run, Summary};

fn check(s: &Summary) {
    assert!(s.docked_all, "not all docked: {s:#?}");
    for v in &s.servicers {
        let tp = v.t_pos_conv_s.expect("position converged");
        let tv = v.t_vel_conv_s.expect("velocity converged");
        let ta = v.t_att_conv_s.expect("attitude converged");
        let tw = v.t_angvel_conv_s.expect("rate converged");
        assert!(tp <= 25.0, "servicer {}: t_pos_conv {tp}", v.id);
        assert!(tv <= 26.0, "servicer {}: t_vel_conv {tv}", v.id);
        assert!(
            ta < tp && tw < tp,
            "servicer {}: attitude ({ta}, {tw}) not faster than position {tp}",
            v.id
        );
        assert!(
            v.max_abs_velocity_mps <= 1.001,
            "servicer {}: |v| {}",
            v.id,
            v.max_abs_velocity_mps
        );
        assert!(
            v.max_abs_angular_velocity_radps <= 0.501,
            "servicer {}: |w| {}",
            v.id,
            v.max_abs_angular_velocity_radps
        );
    }
    assert_eq!(s.violations.total(), 0, "violations {:?}", s.violations);
    assert!(
        s.min_servicer_separation_m.unwrap() >= 0.999,
        "separation {:?}",
        s.min_servicer_separation_m
    );
    for (o, c) in s.min_obstacle_clearance_m.iter().enumerate() {
        assert!(*c >= -0.001, "obstacle {o}: clearance {c}");
    }
    assert!(
        s.min_target_clearance_m >= -0.001,
        "target clearance {}",
        s.min_target_clearance_m
    );
    assert_eq!(s.mpc.failures, 0, "MPC failures");
}

#[test]
fn paper_scenario_nonlinear_truth() {
    let sc = Scenario::paper();
    assert_eq!(sc.sim.truth, TruthKind::Nonlinear);
    check(&run(&sc).unwrap().summary);
}

#[test]
fn paper_scenario_cw_truth() {
    let mut sc = Scenario::paper();
    sc.sim.truth = TruthKind::Cw;
    check(&run(&sc).unwrap().summary);
}

fn variant(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/variants")
        .join(name);
    Scenario::from_file(&path).unwrap()
}

#[test]
fn variant_four_servicers() {
    check(&run(&variant("four-servicers.toml")).unwrap().summary);
}

#[test]
fn variant_other_obstacles() {
    check(&run(&variant("other-obstacles.toml")).unwrap().summary);
}

/// Another tumble and initial attitudes that pass through a π attitude error (the log-map
/// branch jump that `agent::keep_branch` guards against).
#[test]
fn variant_other_tumble() {
    check(&run(&variant("other-tumble.toml")).unwrap().summary);
}
