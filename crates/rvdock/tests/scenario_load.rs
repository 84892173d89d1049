//! Scenario loading: defaults, the embedded file, and errors that name file, field and reason.

use rvdock::scenario::{Scenario, ScenarioError, PAPER_TOML};
use std::path::Path;

fn load(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(text, Path::new("test.toml"))
}

fn err(text: &str) -> String {
    load(text).expect_err("must be rejected").to_string()
}

const MIN: &str = r#"
[[servicers]]
initial_position_m = [-8.0, 15.0, 16.0]
docking_port_m = [0.0, 0.0, 1.0]
"#;

#[test]
fn embedded_paper_scenario_is_the_spec_file() {
    let sc = Scenario::paper();
    assert_eq!(sc.name, "paper");
    assert_eq!(sc.servicers.len(), 3);
    assert_eq!(sc.obstacles.len(), 3);
    assert_eq!(sc.sim.substeps, 10);
    assert_eq!(sc.sim.mpc_steps, 400);
    assert!((sc.controller.kv - (4.0f64 * 0.55).sqrt()).abs() < 1e-15);
    assert!((sc.controller.kw - (4.0f64 * 0.36).sqrt()).abs() < 1e-15);
    assert!(PAPER_TOML.contains("holding_radius_eval_distance_m = 0.7071067811865476"));
}

#[test]
fn a_minimal_file_takes_the_paper_defaults() {
    let sc = load(MIN).unwrap();
    let paper = Scenario::paper();
    assert_eq!(sc.controller, paper.controller);
    assert_eq!(sc.orbit, paper.orbit);
    assert_eq!(sc.target, paper.target);
    assert_eq!(sc.success, paper.success);
    assert_eq!(sc.sim.duration_s, 40.0);
    assert!(sc.obstacles.is_empty(), "no [[obstacles]] means none");
    let s = &sc.servicers[0];
    assert_eq!(s.mass_kg, 150.0);
    assert_eq!(s.inertia_kgm2[(1, 1)], 94.0);
    assert_eq!(s.initial_velocity_mps.norm(), 0.0);
}

#[test]
fn written_toml_round_trips() {
    let sc = Scenario::paper();
    let back = load(&sc.to_toml()).unwrap();
    assert_eq!(back.servicers, sc.servicers);
    assert_eq!(back.controller, sc.controller);
    assert_eq!(back.obstacles, sc.obstacles);
}

#[test]
fn per_servicer_overrides_and_full_inertia() {
    let text = format!(
        "{MIN}mass_kg = 120.0\ninertia_kgm2 = [[80.0, 1.0, 0.0], [1.0, 90.0, 0.0], [0.0, 0.0, 95.0]]\n"
    );
    let sc = load(&text).unwrap();
    assert_eq!(sc.servicers[0].mass_kg, 120.0);
    assert_eq!(sc.servicers[0].inertia_kgm2[(0, 1)], 1.0);
}

#[test]
fn unknown_field_is_named() {
    let e = err(&format!("[sim]\nduration = 3.0\n{MIN}"));
    assert!(e.starts_with("test.toml:"), "{e}");
    assert!(e.contains("unknown field `duration`"), "{e}");
}

#[test]
fn wrong_type_is_reported_with_its_field() {
    let e = err(&format!("[controller]\nhorizon = \"eleven\"\n{MIN}"));
    assert!(e.contains("horizon"), "{e}");
}

#[test]
fn missing_servicers_is_an_error() {
    let e = err("name = \"x\"\n");
    assert!(e.contains("servicers"), "{e}");
    let e = err("servicers = []\n");
    assert!(
        e.contains("field `servicers`") && e.contains("at least one"),
        "{e}"
    );
}

#[test]
fn non_positive_step_names_field_value_and_reason() {
    let e = err(&format!("[sim]\nmpc_dt_s = -0.1\n{MIN}"));
    assert!(
        e.contains("field `sim.mpc_dt_s` = -0.1: must be a finite number > 0"),
        "{e}"
    );
}

#[test]
fn integrator_step_must_divide_the_mpc_step() {
    let e = err(&format!("[sim]\nintegrator_dt_s = 0.03\n{MIN}"));
    assert!(
        e.contains("sim.integrator_dt_s") && e.contains("must divide"),
        "{e}"
    );
}

#[test]
fn horizon_bounds() {
    assert!(err(&format!("[controller]\nhorizon = 0\n{MIN}")).contains("controller.horizon"));
    assert!(err(&format!("[controller]\nhorizon = 100000\n{MIN}")).contains("controller.horizon"));
}

#[test]
fn hyperbolic_orbit_and_perigee_inside_earth() {
    assert!(err(&format!("[orbit]\neccentricity = 1.2\n{MIN}")).contains("orbit.eccentricity"));
    let e = err(&format!(
        "[orbit]\nsemi_major_axis_m = 7000000.0\neccentricity = 0.2\n{MIN}"
    ));
    assert!(e.contains("inside the Earth"), "{e}");
}

#[test]
fn inertia_must_be_physical() {
    let e = err(&format!(
        "[servicer_defaults]\ninertia_kgm2 = [1.0, 1.0, 5.0]\n{MIN}"
    ));
    assert!(
        e.contains("servicer_defaults.inertia_kgm2") && e.contains("triangle"),
        "{e}"
    );
    let e = err(&format!(
        "[servicer_defaults]\ninertia_kgm2 = [1.0, -1.0, 1.0]\n{MIN}"
    ));
    assert!(e.contains("positive definite"), "{e}");
    let e = err(&format!(
        "[servicer_defaults]\ninertia_kgm2 = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n{MIN}"
    ));
    assert!(e.contains("symmetric"), "{e}");
}

#[test]
fn torque_free_target_needs_its_inertia() {
    let e = err(&format!("[target]\nmotion = \"torque_free\"\n{MIN}"));
    assert!(
        e.contains("target.inertia_kgm2") && e.contains("required"),
        "{e}"
    );
    load(&format!(
        "[target]\nmotion = \"torque_free\"\ninertia_kgm2 = [100.0, 120.0, 140.0]\n{MIN}"
    ))
    .unwrap();
}

#[test]
fn tumble_faster_than_the_servicers_can_turn() {
    let e = err(&format!(
        "[target]\nangular_velocity_radps = [0.6, 0.0, 0.0]\n{MIN}"
    ));
    assert!(
        e.contains("target.angular_velocity_radps") && e.contains("docking is impossible"),
        "{e}"
    );
}

#[test]
fn geometry_errors() {
    // Port inside the minimum holding radius.
    let e = err("[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0]\ndocking_port_m = [0.0, 0.0, 0.5]\n");
    assert!(
        e.contains("servicers[0].docking_port_m") && e.contains("holding_radius_min_m"),
        "{e}"
    );
    // Start inside the initial holding radius.
    let e = err(
        "[[servicers]]\ninitial_position_m = [0.0, 0.0, 2.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n",
    );
    assert!(e.contains("servicers[0].initial_position_m"), "{e}");
    // Ports too close.
    let two = "[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n[[servicers]]\ninitial_position_m = [-8.0, 18.0, 16.0]\ndocking_port_m = [0.0, 0.3, 1.0]\n";
    let e = err(two);
    assert!(
        e.contains("servicers[1].docking_port_m") && e.contains("both cannot dock"),
        "{e}"
    );
    // Starts overlapping.
    let two = "[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n[[servicers]]\ninitial_position_m = [-8.0, 15.5, 16.0]\ndocking_port_m = [0.0, 0.0, -1.0]\n";
    assert!(err(two).contains("servicers[1].initial_position_m"));
    // Start inside an obstacle.
    let e = err(&format!(
        "{MIN}[[obstacles]]\ncenter_m = [-8.0, 15.0, 15.0]\nradius_m = 2.0\n"
    ));
    assert!(e.contains("obstacles[0]"), "{e}");
}

#[test]
fn unreadable_file_names_the_path() {
    let e = Scenario::from_file(Path::new("/nonexistent/x.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("/nonexistent/x.toml: cannot read"), "{e}");
}
