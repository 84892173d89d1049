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

// ---- Every remaining field check, one test each, asserting on the message. ----

/// `MIN` with `section` prepended (TOML tables must come before `[[servicers]]`).
fn with(section: &str) -> String {
    format!("{section}\n{MIN}")
}

#[test]
fn name_cannot_point_outside_the_output_directory() {
    let e = err(&with("name = \"../../etc\""));
    assert!(
        e.contains("field `name` = \"../../etc\": may hold only ASCII letters"),
        "{e}"
    );
    let e = err(&with("name = \"\""));
    assert!(
        e.contains("field `name`") && e.contains("must not be empty"),
        "{e}"
    );
    let e = err(&with("name = \".hidden\""));
    assert!(e.contains("must not start with `.`"), "{e}");
    let e = err(&with(&format!("name = \"{}\"", "a".repeat(65))));
    assert!(e.contains("at most 64 characters"), "{e}");
}

#[test]
fn duration_must_be_whole_mpc_steps() {
    let e = err(&with("[sim]\nduration_s = 1.05"));
    assert!(
        e.contains("field `sim.duration_s` = 1.05: must be a whole number (≥ 1) of sim.mpc_dt_s"),
        "{e}"
    );
    let e = err(&with("[sim]\nduration_s = 0.01"));
    assert!(
        e.contains("sim.duration_s") && e.contains("whole number"),
        "{e}"
    );
}

#[test]
fn nan_and_infinite_durations_are_rejected() {
    let e = err(&with("[sim]\nduration_s = nan"));
    assert!(
        e.contains("field `sim.duration_s` = NaN: must be a finite number > 0"),
        "{e}"
    );
    let e = err(&with("[sim]\nintegrator_dt_s = inf"));
    assert!(e.contains("field `sim.integrator_dt_s` = inf"), "{e}");
}

#[test]
fn mpc_step_upper_bound() {
    let e = err(&with("[sim]\nmpc_dt_s = 7200.0\nduration_s = 7200.0"));
    assert!(
        e.contains("field `sim.mpc_dt_s` = 7200.0: must be at most 3.6e3 s"),
        "{e}"
    );
}

#[test]
fn too_many_mpc_steps() {
    let e = err(&with("[sim]\nduration_s = 1e12"));
    assert!(
        e.contains("sim.duration_s") && e.contains("MPC steps"),
        "{e}"
    );
}

#[test]
fn too_many_samples_for_the_memory_budget() {
    // 3e6 steps with one servicer: fewer than MAX_MPC_STEPS, more samples than MAX_SAMPLES.
    let e = err(&with("[sim]\nduration_s = 300000.0"));
    assert!(
        e.contains("sim.duration_s") && e.contains("samples, more than 2000000"),
        "{e}"
    );
}

#[test]
fn too_many_integrator_substeps() {
    let e = err(&with("[sim]\nintegrator_dt_s = 1e-7"));
    assert!(
        e.contains("sim.integrator_dt_s") && e.contains("1..=100000"),
        "{e}"
    );
}

#[test]
fn qp_memory_budget_bounds_horizon_and_bodies() {
    let mut text = String::from("[controller]\nhorizon = 200\n");
    for i in 0..40 {
        let y = 10.0 + 2.0 * i as f64;
        let ang = i as f64 * 0.157;
        text.push_str(&format!(
            "[[servicers]]\ninitial_position_m = [-8.0, {y}, 16.0]\ndocking_port_m = [{}, {}, 0.0]\n",
            7.0 * ang.cos(),
            7.0 * ang.sin()
        ));
    }
    let e = err(&text);
    assert!(
        e.contains("field `controller.horizon` = 200") && e.contains("matrix entries"),
        "{e}"
    );
}

#[test]
fn too_many_bodies() {
    let mut text = String::new();
    for i in 0..257 {
        text.push_str(&format!(
            "[[servicers]]\ninitial_position_m = [{}.0, 50.0, 0.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n",
            2 * i
        ));
    }
    let e = err(&text);
    assert!(
        e.contains("field `servicers` = 257: at most 256 servicers"),
        "{e}"
    );
    let mut text = MIN.to_owned();
    for i in 0..257 {
        text.push_str(&format!(
            "[[obstacles]]\ncenter_m = [{}.0, -50.0, 0.0]\nradius_m = 0.1\n",
            i
        ));
    }
    let e = err(&text);
    assert!(e.contains("at most 256 obstacles"), "{e}");
}

#[test]
fn semi_major_axis_beyond_the_hill_sphere() {
    let e = err(&with("[orbit]\nsemi_major_axis_m = 1e10"));
    assert!(
        e.contains("field `orbit.semi_major_axis_m`") && e.contains("Hill sphere"),
        "{e}"
    );
}

#[test]
fn negative_eccentricity_and_nan_angles() {
    let e = err(&with("[orbit]\neccentricity = -0.1"));
    assert!(
        e.contains("field `orbit.eccentricity` = -0.1: must be a finite number ≥ 0"),
        "{e}"
    );
    let e = err(&with("[orbit]\ninclination_deg = nan"));
    assert!(
        e.contains("field `orbit.inclination_deg` = NaN: must be finite"),
        "{e}"
    );
    let e = err(&with("[orbit]\nraan_deg = -inf"));
    assert!(e.contains("orbit.raan_deg"), "{e}");
}

#[test]
fn gains_must_be_slow_against_the_integrator_step() {
    let e = err(&with("[controller]\nkp = 10000.0"));
    assert!(
        e.contains("field `controller.kp` = 10000.0")
            && e.contains("the digital inner loop would not follow"),
        "{e}"
    );
    let e = err(&with("[controller]\nkw = 80.0"));
    assert!(
        e.contains("field `controller.kw` = 80.0") && e.contains("h k"),
        "{e}"
    );
}

#[test]
fn non_positive_gains_and_weights() {
    let e = err(&with("[controller]\nkc = 0.0"));
    assert!(
        e.contains("field `controller.kc` = 0.0: must be a finite number > 0"),
        "{e}"
    );
    let e = err(&with("[controller]\nq_attitude = -1.0"));
    assert!(
        e.contains("field `controller.q_attitude` = -1.0: must be a finite number in [0e0, 1e12]"),
        "{e}"
    );
    let e = err(&with("[controller]\nr_torque = 1e20"));
    assert!(
        e.contains("field `controller.r_torque` = 1e20: must be at most 1e12"),
        "{e}"
    );
    let e = err(&with("[controller]\nsoft_penalty_l1 = nan"));
    assert!(e.contains("controller.soft_penalty_l1"), "{e}");
}

#[test]
fn rate_and_speed_limits() {
    let e = err(&with("[controller]\nmax_velocity_mps = 0.0"));
    assert!(
        e.contains("field `controller.max_velocity_mps` = 0.0"),
        "{e}"
    );
    let e = err(&with("[controller]\nmax_angular_velocity_radps = 100.0"));
    assert!(
        e.contains(
            "field `controller.max_angular_velocity_radps` = 100.0: must be at most 1e1 rad/s"
        ),
        "{e}"
    );
}

#[test]
fn holding_radius_schedule() {
    let e = err(&with("[controller]\nholding_radius_scale = 1.0"));
    assert!(
        e.contains("controller.holding_radius_scale") && e.contains("shrinks"),
        "{e}"
    );
    let e = err(&with(
        "[controller]\nholding_radius_min_m = 4.0\nholding_radius_initial_m = 3.0",
    ));
    assert!(
        e.contains("field `controller.holding_radius_min_m` = 4.0: must not exceed"),
        "{e}"
    );
    let e = err(&with("[controller]\nholding_radius_eval_distance_m = -1.0"));
    assert!(
        e.contains("controller.holding_radius_eval_distance_m"),
        "{e}"
    );
}

#[test]
fn constraint_margins() {
    let e = err(&with("[controller]\nconstraint_margin = 0.5"));
    assert!(
        e.contains("controller.constraint_margin") && e.contains("below 0.5"),
        "{e}"
    );
    let e = err(&with("[controller]\nkeep_out_margin_m = -0.1"));
    assert!(e.contains("controller.keep_out_margin_m"), "{e}");
}

#[test]
fn target_rate_grows_beyond_the_limit_during_the_run() {
    let e = err(&with(
        "[target]\nangular_acceleration_radps2 = [0.01, 0.0, 0.0]",
    ));
    assert!(
        e.contains("field `target.angular_acceleration_radps2`")
            && e.contains("by the end of the run (t = 40 s)"),
        "{e}"
    );
}

#[test]
fn target_vectors_must_be_finite() {
    let e = err(&with(
        "[target]\ninitial_rotation_vector_rad = [nan, 0.0, 0.0]",
    ));
    assert!(
        e.contains("field `target.initial_rotation_vector_rad` = [NaN, 0.0, 0.0]: every component must be finite"),
        "{e}"
    );
    let e = err(&with(
        "[target]\ninitial_rotation_vector_rad = [1e300, 1e300, 0.0]",
    ));
    assert!(e.contains("its magnitude must be at most 1e3 rad"), "{e}");
}

#[test]
fn target_inertia_must_be_physical() {
    let e = err(&with(
        "[target]\nmotion = \"torque_free\"\ninertia_kgm2 = [1.0, 1.0, 3.0]",
    ));
    assert!(
        e.contains("field `target.inertia_kgm2`") && e.contains("triangle inequality"),
        "{e}"
    );
}

#[test]
fn huge_inertia_is_rejected_before_the_eigen_solver() {
    let e = err(&with(
        "[servicer_defaults]\ninertia_kgm2 = [1e300, 1e300, 1e300]",
    ));
    assert!(
        e.contains("servicer_defaults.inertia_kgm2") && e.contains("at most 1e12 kg m²"),
        "{e}"
    );
}

#[test]
fn mass_range() {
    let e = err(&with("[servicer_defaults]\nmass_kg = 0.0"));
    assert!(
        e.contains(
            "field `servicer_defaults.mass_kg` = 0.0: must be a finite number in [1e-3, 1e9]"
        ),
        "{e}"
    );
    let e = err(&format!("{MIN}mass_kg = -5.0\n"));
    assert!(e.contains("field `servicers[0].mass_kg` = -5.0"), "{e}");
}

#[test]
fn actuator_authority() {
    let e = err(&with("[servicer_defaults]\nmax_force_n = 1e9"));
    assert!(
        e.contains("field `servicer_defaults.max_force_n` = 1000000000.0: f_max / m"),
        "{e}"
    );
    let e = err(&format!("{MIN}max_torque_nm = 1e8\n"));
    assert!(
        e.contains("field `servicers[0].max_torque_nm` = 100000000.0: τ_max / J_min"),
        "{e}"
    );
    let e = err(&with("[servicer_defaults]\nmax_torque_nm = -1.0"));
    assert!(e.contains("servicer_defaults.max_torque_nm"), "{e}");
}

#[test]
fn angular_momentum_must_be_finite_and_bounded() {
    let e = err(&with(
        "[servicer_defaults]\nangular_momentum = [inf, 0.0, 0.0]",
    ));
    assert!(
        e.contains("field `servicer_defaults.angular_momentum`") && e.contains("finite"),
        "{e}"
    );
}

#[test]
fn servicer_state_envelope() {
    let e = err(
        "[[servicers]]\ninitial_position_m = [1e6, 0.0, 0.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n",
    );
    assert!(
        e.contains("field `servicers[0].initial_position_m` = [1000000.0, 0.0, 0.0]: its magnitude must be at most 1e5 m"),
        "{e}"
    );
    let e = err(&format!("{MIN}initial_velocity_mps = [0.0, 5000.0, 0.0]\n"));
    assert!(e.contains("servicers[0].initial_velocity_mps"), "{e}");
    let e = err(&format!(
        "{MIN}initial_angular_velocity_radps = [0.0, nan, 0.0]\n"
    ));
    assert!(
        e.contains("servicers[0].initial_angular_velocity_radps"),
        "{e}"
    );
    let e = err(&format!(
        "{MIN}initial_rotation_vector_rad = [0.0, 0.0, -inf]\n"
    ));
    assert!(
        e.contains("servicers[0].initial_rotation_vector_rad"),
        "{e}"
    );
    let e = err("[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0]\ndocking_port_m = [0.0, nan, 1.0]\n");
    assert!(e.contains("servicers[0].docking_port_m"), "{e}");
}

#[test]
fn coincident_docking_ports() {
    let two = "[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n[[servicers]]\ninitial_position_m = [-8.0, 18.0, 16.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n";
    let e = err(two);
    assert!(
        e.contains("field `servicers[1].docking_port_m` = [0.0, 0.0, 1.0]: is 0.000 m from servicers[0].docking_port_m"),
        "{e}"
    );
}

#[test]
fn obstacle_fields() {
    let e = err(&format!(
        "{MIN}[[obstacles]]\ncenter_m = [nan, 11.0, 11.2]\nradius_m = 1.6\n"
    ));
    assert!(e.contains("field `obstacles[0].center_m`"), "{e}");
    let e = err(&format!(
        "{MIN}[[obstacles]]\ncenter_m = [-6.1, 11.0, 11.2]\nradius_m = 0.0\n"
    ));
    assert!(
        e.contains("field `obstacles[0].radius_m` = 0.0: must be a finite number > 0"),
        "{e}"
    );
    let e = err(&format!(
        "{MIN}[[obstacles]]\ncenter_m = [-6.1, 11.0, 11.2]\n"
    ));
    assert!(e.contains("missing field `radius_m`"), "{e}");
}

#[test]
fn obstacle_over_the_docking_ports() {
    let e = err(&format!(
        "{MIN}[[obstacles]]\ncenter_m = [1.5, 0.0, 0.0]\nradius_m = 1.0\n"
    ));
    assert!(
        e.contains("field `obstacles[0]`") && e.contains("that the docking ports sweep"),
        "{e}"
    );
}

#[test]
fn success_tolerances_must_be_positive() {
    for f in [
        "position_tol_m",
        "velocity_tol_mps",
        "attitude_tol_rad",
        "angular_velocity_tol_radps",
    ] {
        let e = err(&with(&format!("[success]\n{f} = 0.0")));
        assert!(
            e.contains(&format!(
                "field `success.{f}` = 0.0: must be a finite number > 0"
            )),
            "{e}"
        );
    }
    let e = err(&with("[success]\nposition_tol_m = nan"));
    assert!(e.contains("success.position_tol_m"), "{e}");
}

#[test]
fn wrong_types_and_shapes() {
    let e = err(&format!("{MIN}docking_port_m = [0.0, 1.0]\n"));
    assert!(e.contains("test.toml:"), "{e}");
    let e = err(
        "[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0]\ndocking_port_m = [0.0, 0.0]\n",
    );
    assert!(
        e.contains("docking_port_m") || e.contains("expected an array of 3"),
        "{e}"
    );
    let e = err(&with("[sim]\ntruth = \"exact\""));
    assert!(e.contains("unknown variant `exact`"), "{e}");
    let e = err(&with("[controller]\nhorizon = -3"));
    assert!(e.contains("horizon"), "{e}");
    let e = err(&with("[orbit]\nj2 = 1"));
    assert!(e.contains("j2") || e.contains("bool"), "{e}");
}

#[test]
fn unknown_fields_in_every_table_are_named() {
    for table in [
        "sim",
        "orbit",
        "target",
        "servicer_defaults",
        "controller",
        "success",
    ] {
        let e = err(&with(&format!("[{table}]\nbogus_field = 1")));
        assert!(e.contains("unknown field `bogus_field`"), "[{table}]: {e}");
    }
    let e = err(&format!("{MIN}bogus = 1\n"));
    assert!(e.contains("unknown field `bogus`"), "{e}");
    let e = err(&format!("bogus_top = 1\n{MIN}"));
    assert!(e.contains("unknown field `bogus_top`"), "{e}");
}

#[test]
fn malformed_toml_and_oversized_or_binary_files() {
    let e = err("[[servicers]\ninitial_position_m = [");
    assert!(
        e.starts_with("test.toml: TOML parse error at line 1"),
        "{e}"
    );
    let dir = std::env::temp_dir().join(format!("rvdock-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("big.toml");
    std::fs::write(
        &big,
        vec![b'#'; (rvdock::scenario::MAX_FILE_BYTES + 10) as usize],
    )
    .unwrap();
    let e = Scenario::from_file(&big).unwrap_err().to_string();
    assert!(e.contains("the file is larger than"), "{e}");
    let bin = dir.join("bin.toml");
    std::fs::write(&bin, [0x6e, 0x61, 0xff, 0xfe, 0x00]).unwrap();
    let e = Scenario::from_file(&bin).unwrap_err().to_string();
    assert!(
        e.contains("not UTF-8 text (invalid byte at offset 2)"),
        "{e}"
    );
    let e = Scenario::from_file(&dir).unwrap_err().to_string();
    assert!(e.contains("cannot read the scenario"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_shipped_scenario_loads_and_writes_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut n = 0;
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                let sc = Scenario::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
                let back = load(&sc.try_to_toml().unwrap()).unwrap();
                assert_eq!(back.servicers, sc.servicers, "{}", p.display());
                n += 1;
            }
        }
    }
    assert!(n >= 4);
}

#[test]
fn three_vectors_must_have_exactly_three_components() {
    // The toml crate alone would drop the fourth component silently (found by the corpus).
    let e = err("[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0, 1.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n");
    assert!(
        e.contains("invalid length 4, expected an array of 3 numbers"),
        "{e}"
    );
    let e = err(&format!("{MIN}angular_momentum = [1.0, 2.0, 3.0, 4.0]\n"));
    assert!(e.contains("invalid length 4"), "{e}");
    let e = err(&with(
        "[servicer_defaults]\ninertia_kgm2 = [[85.0, 0.0, 0.0, 0.0], [0.0, 94.0, 0.0], [0.0, 0.0, 92.0]]",
    ));
    assert!(e.contains("expected an inertia (kg m²)"), "{e}");
    let e = err(&with(
        "[servicer_defaults]\ninertia_kgm2 = [85.0, 94.0, 92.0, 1.0]",
    ));
    assert!(e.contains("expected an inertia (kg m²)"), "{e}");
}

// ---- [faults] and [fdir] ----

#[test]
fn fault_sections_load_and_round_trip() {
    let text = format!(
        "{MIN}[[faults.actuator]]\nservicer = 1\nstart_s = 5.0\nactuator = \"torque\"\naxis = \"y\"\nlimit = 3.0\n[faults.comms]\nloss_probability = 0.25\ndelay_steps = 2\nseed = 9\n[[faults.stop_control]]\nservicer = 1\nstart_s = 20.0\n[[faults.navigation]]\nservicer = 1\nstart_s = 1.0\nend_s = 2.0\nmode = \"nan\"\n[fdir]\ndrift_detect_s = 2.0\n"
    );
    let sc = load(&text).unwrap();
    assert_eq!(sc.faults.actuator[0].limit, 3.0);
    assert_eq!(sc.faults.comms.as_ref().unwrap().delay_steps, 2);
    assert_eq!(sc.fdir.drift_detect_s, 2.0);
    let back = load(&sc.try_to_toml().unwrap()).unwrap();
    assert_eq!(back.faults, sc.faults);
    assert_eq!(back.fdir, sc.fdir);
    // No [faults]: none, and none written back.
    let plain = load(MIN).unwrap();
    assert!(plain.faults.is_empty());
    assert!(!plain.try_to_toml().unwrap().contains("[faults"));
}

#[test]
fn fault_servicer_ids_must_exist() {
    let e = err(&format!(
        "{MIN}[[faults.stop_control]]\nservicer = 2\nstart_s = 10.0\n"
    ));
    assert!(
        e.contains("field `faults.stop_control[0].servicer` = 2: must name a servicer by its 1-based id, 1..=1"),
        "{e}"
    );
    let e = err(&format!("{MIN}[[faults.actuator]]\nservicer = 0\nstart_s = 1.0\nactuator = \"force\"\naxis = \"x\"\nlimit = 0.0\n"));
    assert!(e.contains("faults.actuator[0].servicer"), "{e}");
}

#[test]
fn fault_times() {
    let e = err(&format!(
        "{MIN}[[faults.stop_control]]\nservicer = 1\nstart_s = -1.0\n"
    ));
    assert!(
        e.contains("field `faults.stop_control[0].start_s` = -1.0: must be a finite time ≥ 0"),
        "{e}"
    );
    let e = err(&format!(
        "{MIN}[[faults.stop_control]]\nservicer = 1\nstart_s = 40.0\n"
    ));
    assert!(
        e.contains("is not before the end of the run (t = 40 s)"),
        "{e}"
    );
    let e = err(&format!("{MIN}[[faults.navigation]]\nservicer = 1\nstart_s = 5.0\nend_s = 5.0\nmode = \"dropout\"\n"));
    assert!(
        e.contains(
            "field `faults.navigation[0].end_s` = 5.0: must be a finite time after start_s = 5"
        ),
        "{e}"
    );
    let e = err(&format!(
        "{MIN}[faults.comms]\nstart_s = 5.0\nend_s = nan\n"
    ));
    assert!(e.contains("faults.comms.end_s"), "{e}");
}

#[test]
fn fault_values() {
    let e = err(&format!("{MIN}[faults.comms]\nloss_probability = 1.5\n"));
    assert!(
        e.contains("field `faults.comms.loss_probability` = 1.5: must be a probability in [0, 1]"),
        "{e}"
    );
    let e = err(&format!("{MIN}[faults.comms]\ndelay_steps = 5000\n"));
    assert!(e.contains("must be at most 1000 MPC steps"), "{e}");
    let e = err(&format!("{MIN}[[faults.actuator]]\nservicer = 1\nstart_s = 1.0\nactuator = \"force\"\naxis = \"x\"\nlimit = -1.0\n"));
    assert!(e.contains("field `faults.actuator[0].limit` = -1.0"), "{e}");
    let e = err(&format!("{MIN}[[faults.actuator]]\nservicer = 1\nstart_s = 1.0\nactuator = \"force\"\naxis = \"w\"\nlimit = 0.0\n"));
    assert!(e.contains("unknown variant `w`"), "{e}");
    let e = err(&format!(
        "{MIN}[[faults.navigation]]\nservicer = 1\nstart_s = 1.0\nend_s = 2.0\nmode = \"jam\"\n"
    ));
    assert!(
        e.contains("unknown variant `jam`, expected `dropout` or `nan`"),
        "{e}"
    );
    let e = err(&format!("{MIN}[faults]\nmeteor = true\n"));
    assert!(e.contains("unknown field `meteor`"), "{e}");
}

#[test]
fn fdir_values() {
    let e = err(&with("[fdir]\ndrift_accel_tol_mps2 = 0.0"));
    assert!(
        e.contains(
            "field `fdir.drift_accel_tol_mps2` = 0.0: must be a finite number in (0, 1e3] m/s²"
        ),
        "{e}"
    );
    let e = err(&with("[fdir]\ndrift_detect_s = inf"));
    assert!(e.contains("fdir.drift_detect_s"), "{e}");
    let e = err(&with("[fdir]\nmax_dead_reckon_s = -1.0"));
    assert!(e.contains("fdir.max_dead_reckon_s"), "{e}");
}

#[test]
fn orbit_epoch_defaults_to_noon_2000_and_is_not_written_back() {
    let sc = load(MIN).unwrap();
    assert_eq!(sc.epoch, rvdock::time::UtcEpoch::default());
    assert_eq!(sc.epoch.to_string(), rvdock::time::DEFAULT_EPOCH_UTC);
    // The default leaves the written file as it was before the field existed.
    assert!(!sc.to_toml().contains("epoch"), "{}", sc.to_toml());
    assert!(!Scenario::paper().to_toml().contains("epoch"));
}

#[test]
fn orbit_epoch_reads_a_string_or_a_toml_date_time_and_round_trips() {
    for (value, want) in [
        ("\"2016-12-31T23:59:60.5Z\"", "2016-12-31T23:59:60.5Z"),
        ("2026-01-01T00:00:00Z", "2026-01-01T00:00:00Z"),
        ("2026-03-04T05:06:07.25Z", "2026-03-04T05:06:07.25Z"),
    ] {
        let sc = load(&with(&format!("[orbit]\nepoch = {value}"))).unwrap();
        assert_eq!(sc.epoch.to_string(), want, "{value}");
        let written = sc.to_toml();
        assert!(
            written.contains(&format!("epoch = \"{want}\"")),
            "{written}"
        );
        assert_eq!(load(&written).unwrap().epoch, sc.epoch);
    }
}

#[test]
fn a_bad_orbit_epoch_names_the_file_the_field_the_line_and_the_reason() {
    let text = with("[orbit]\nepoch = \"2026-13-01T00:00:00Z\"");
    let line = 1 + text.lines().position(|l| l.starts_with("epoch")).unwrap();
    let e = err(&text);
    assert!(
        e.starts_with("test.toml")
            && e.contains("orbit.epoch")
            && e.contains(&format!("line {line}"))
            && e.contains("month 13"),
        "{e}"
    );
    for (value, reason) in [
        ("\"2026-06-30T23:59:60Z\"", "leap second"),
        ("\"1970-01-01T00:00:00Z\"", "1972"),
        ("\"2026-01-01T00:00:00\"", "must end in `Z`"),
        ("2026-01-01T00:00:00+01:00", "must end in `Z`"),
        ("2026-01-01T00:00:00", "must end in `Z`"),
        ("12.5", "a UTC epoch"),
    ] {
        let e = err(&with(&format!("[orbit]\nepoch = {value}")));
        assert!(
            e.contains("orbit.epoch") || e.contains("epoch ="),
            "{value}: {e}"
        );
        assert!(e.contains(reason) && e.contains("line "), "{value}: {e}");
    }
}
