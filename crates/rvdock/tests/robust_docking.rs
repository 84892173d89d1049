//! The robust GNC of `scenarios/paper-mc.toml` (onboard navigation filter, approach corridor,
//! navigation margins, obstacle braking) in single closed-loop runs, against oracles:
//!
//! - **Offset-free tracking.** With a 10 % heavier servicer and 2 % weaker thrusters on every
//!   axis and no noise, the filter's acceleration-bias estimate lets the inner loop and the MPC
//!   cancel the error: over the last 5 s the docking error stays within 5 mm and 1 mm/s. The
//!   same errors with `filter = "none"` (no bias estimate) leave several centimetres, the
//!   steady error that the estimate removes.
//! - **The rotating corridor.** Each recorded position, taken into the target's body frame with
//!   the recorded target attitude, is checked against the round cone from its formula: whenever
//!   a servicer is inside the holding sphere, it is inside its cone (the angle from the axis at
//!   the apex is at most the half-angle, to 1 mm) (the MPC's rows are the inscribed pyramid, predicted with the target's attitude
//!   along the horizon; the check is on the truth, as the target tumbles at 0.54 rad/s).
//! - **Capture.** The port's position and velocity rebuilt from the target's recorded attitude,
//!   rate and orbit equal the recorded reference; the envelope recomputed
//!   from them, and its dwell, give the summary's `t_capture_s`.
//! - **Close ports.** `scenarios/close-ports.toml` (four servicers, ports 1.16–1.18 m apart, a
//!   pair of neighbours that must pass each other at r_CAS) docks and captures every servicer
//!   with every constraint held.
//! - **Twelve on an icosahedron.** `scenarios/twelve.toml` (ports 1.05 m apart): with the
//!   port-clearance floor of the holding radius, and with the own-cell floor, every servicer
//!   docks and is captured with every constraint held; with the paper's schedule
//!   (`holding_radius_floor = "none"`) servicers that reach `r_hold,min` over a neighbour's
//!   port slide along the sphere through docked neighbours and some do not dock in the 40 s.
//!   With the servicers chasing their ports (`approach_aim = "port"`) as well, every servicer
//!   still docks in the nominal run; the jam is with the paper's schedule and the paper's aim.
//! - **Intercept aim.** A servicer of `scenarios/twelve.toml` 20 m out broadcasts as its aim
//!   a point of the target body on the circle its corridor waypoint turns on (same distance from
//!   the tumble axis, same height along it), turned ahead by the angle `θ` the target turns in
//!   the time `τ = θ/|ω|` it takes the servicer to fly there at `v_max` (`‖a − ρ‖ = v_max τ`,
//!   the geometry checked from the estimate, not from the search); its message still names its
//!   port. At its port the aim is the port.
//! - **Handover prior.** With `target_rate_prior_radps` every servicer plans at its first tick
//!   (t = 0); without it the target filter needs a second pose fix and the first plan is at
//!   0.1 s.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use rvdock::agent::{Agent, ApproachAim, MpcState};
use rvdock::plant::{Perturbations, Plant};
use rvdock::scenario::{FilterKind, HoldingFloorKind, Scenario};
use rvdock::sim::{run, run_perturbed, EventLog, RunResult, ServicerSample, TargetSample};

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::from_file(&path).expect("scenario loads")
}

fn rows(r: &RunResult, id: usize) -> Vec<&ServicerSample> {
    r.samples.iter().filter(|s| s.id == id).collect()
}

/// The largest position and velocity error of every servicer over the last `last_s` seconds.
fn steady_error(r: &RunResult, end_s: f64, last_s: f64) -> (f64, f64) {
    r.samples
        .iter()
        .filter(|s| s.t_s >= end_s - last_s)
        .fold((0.0, 0.0), |(p, v), s| {
            (f64::max(p, s.pos_err_m), f64::max(v, s.vel_err_mps))
        })
}

fn mass_and_thrust_errors(sc: &Scenario) -> Perturbations {
    let mut p = Perturbations::none(sc);
    for s in &mut p.servicers {
        s.mass_kg *= 1.10;
        s.force_error = Some(Matrix3::from_diagonal_element(0.98));
    }
    p
}

#[test]
fn offset_free_tracking_cancels_mass_and_thrust_errors() {
    let sc = scenario("paper-mc.toml");
    assert_eq!(sc.navigation.filter, FilterKind::Kalman);
    let end = sc.sim.duration_s;
    let p = mass_and_thrust_errors(&sc);
    let with = run_perturbed(&sc, &p).expect("run");
    let (pos, vel) = steady_error(&with, end, 5.0);
    println!(
        "with the bias estimate: steady error {:.2} mm, {:.3} mm/s",
        pos * 1e3,
        vel * 1e3
    );
    assert!(with.summary.docked_all, "every servicer docks");
    assert!(pos <= 5e-3, "steady position error {pos} m");
    assert!(vel <= 1e-3, "steady velocity error {vel} m/s");

    let mut plain = sc.clone();
    plain.navigation.filter = FilterKind::None;
    let without = run_perturbed(&plain, &mass_and_thrust_errors(&plain)).expect("run");
    let (pos0, vel0) = steady_error(&without, end, 5.0);
    println!("without: {:.2} mm, {:.3} mm/s", pos0 * 1e3, vel0 * 1e3);
    assert!(
        pos0 > 0.02,
        "without a bias estimate the error stays: {pos0} m"
    );
}

/// The port's state from the target's recorded attitudes and rate: with `R_OT = R_OI R_d`,
/// `r_d = R_OT p` and `ṙ_d = (R_OT ω_d − ω_O) × r_d`, where the LVLH rate is `ω_O = R_OI (r × v)
/// / ‖r‖²` from the target's recorded ECI state (two-body orbit, no J2).
fn port_state(r: &RunResult, t_s: f64, port_m: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let tg = target_at(r, t_s);
    let r_oi = tg.r_oi.to_rotation_matrix();
    let r_ot = r_oi * tg.quaternion.to_rotation_matrix();
    let (re, ve) = (tg.position_eci_m, tg.velocity_eci_mps);
    let w_o = r_oi * (re.cross(&ve) / re.norm_squared());
    let rd = r_ot * port_m;
    (rd, (r_ot * tg.angular_velocity_radps - w_o).cross(&rd))
}

fn target_at(r: &RunResult, t_s: f64) -> &TargetSample {
    r.target
        .iter()
        .find(|t| (t.t_s - t_s).abs() < 1e-9)
        .expect("a target sample at every servicer sample")
}

#[test]
fn servicers_fly_inside_the_rotating_corridor_and_capture() {
    let sc = scenario("paper-mc.toml");
    let settings = sc.corridor.expect("a corridor");
    let cap = sc.capture.clone();
    let r = run(&sc).expect("run");
    assert!(r.summary.docked_all && r.summary.captured_all);
    assert_eq!(r.summary.violations.target, 0);
    let tan_a = settings.half_angle_rad.tan();
    let mut inside_checked = 0;
    for s in &sc.servicers {
        let port = s.docking_port_m;
        let axis = port.normalize();
        let apex = port - settings.apex_offset_m * axis;
        let mut since: Option<f64> = None;
        let mut t_capture = None;
        for row in rows(&r, s.id) {
            let (rd, vd) = port_state(&r, row.t_s, &port);
            assert!(
                (rd - row.ref_position_m).norm() < 1e-9,
                "reference position at {} s: {rd} against {}",
                row.t_s,
                row.ref_position_m
            );
            assert!(
                (vd - row.ref_velocity_mps).norm() < 1e-9,
                "reference velocity"
            );
            // The cone, in the body frame of the tumbling target.
            let tg = target_at(&r, row.t_s);
            let r_ot = tg.r_oi.to_rotation_matrix() * tg.quaternion.to_rotation_matrix();
            let rho = r_ot.inverse() * row.position_m - apex;
            let along = rho.dot(&axis);
            let beside = (rho - along * axis).norm();
            // Inside the holding sphere only through the corridor.
            if row.position_m.norm() < row.holding_radius_m {
                inside_checked += 1;
                assert!(
                    along > 0.0 && beside <= along * tan_a + 1e-3,
                    "servicer {} at {} s: {beside} m from the axis at {along} m from the apex",
                    s.id,
                    row.t_s
                );
            }
            // The capture envelope from the rebuilt port state.
            let e = row.position_m - rd;
            let de = row.velocity_mps - vd;
            let n = rd.normalize();
            let ax = n.dot(&e);
            let inside = ax.abs() <= cap.axial_m
                && (e - ax * n).norm() <= cap.lateral_m
                && -n.dot(&de) <= cap.closing_speed_mps
                && row.att_err_rad <= cap.attitude_deg.to_radians()
                && row.angvel_err_radps <= cap.rate_radps;
            if inside {
                let t0 = *since.get_or_insert(row.t_s);
                if t_capture.is_none() && row.t_s - t0 >= cap.dwell_s - 1e-9 {
                    t_capture = Some(row.t_s);
                }
            } else {
                since = None;
            }
        }
        let got = r.summary.servicers[s.id - 1].t_capture_s;
        let want = t_capture.expect("captured");
        assert!(
            (got.expect("t_capture_s") - want).abs() < 1e-6,
            "servicer {}: {got:?} against {want}",
            s.id
        );
    }
    assert!(inside_checked > 100, "the servicers enter their corridors");
}

/// Every servicer of `sc`'s nominal run docks and is captured, and no keep-out, velocity or
/// rate limit is broken on the truth.
fn docks_with_every_constraint_held(sc: &Scenario) {
    let r = run(sc).expect("run");
    let s = &r.summary;
    assert!(
        s.docked_all && s.captured_all,
        "every servicer docks and is captured"
    );
    let v = &s.violations;
    assert_eq!(
        (
            v.servicer,
            v.obstacle,
            v.target,
            v.velocity,
            v.angular_velocity
        ),
        (0, 0, 0, 0, 0)
    );
    assert!(
        s.min_servicer_separation_m.expect("pairs") >= sc.controller.servicer_safety_distance_m
    );
}

#[test]
fn close_ports_dock_with_every_constraint_held() {
    docks_with_every_constraint_held(&scenario("close-ports.toml"));
}

#[test]
fn twelve_dock_with_every_constraint_held_above_the_docked_neighbours() {
    let sc = scenario("twelve.toml");
    assert_eq!(
        sc.controller.holding_radius_floor,
        HoldingFloorKind::PortClearance
    );
    assert_eq!(sc.controller.approach_aim, ApproachAim::Intercept);
    docks_with_every_constraint_held(&sc);
    let mut chase = sc.clone();
    chase.controller.approach_aim = ApproachAim::Port;
    docks_with_every_constraint_held(&chase);
    let mut own_cell = sc.clone();
    own_cell.controller.holding_radius_floor = HoldingFloorKind::OwnCell;
    docks_with_every_constraint_held(&own_cell);
    let mut paper = chase.clone();
    paper.controller.holding_radius_floor = HoldingFloorKind::None;
    let p = run(&paper).expect("run");
    let docked = p.summary.servicers.iter().filter(|s| s.docked).count();
    assert!(
        docked < 12,
        "the paper's schedule jams: {docked} of 12 dock"
    );
}

#[test]
fn the_intercept_aim_is_where_the_port_will_be_when_the_servicer_gets_there() {
    let mut sc = scenario("twelve.toml");
    sc.navigation.filter = FilterKind::None;
    let mut plant = Plant::new(&sc).expect("plant");
    let mut log = EventLog::default();
    let v_max = sc.controller.max_velocity_mps;
    for i in 0..sc.servicers.len() {
        let mut agent = Agent::new(sc.agent_config(i).expect("config")).expect("agent");
        agent.sense(0.0, &plant.measure(i, 0.0, &mut log));
        agent.plan(0.0, &[]);
        let (own, target) = *agent.estimate().expect("navigation");
        let msg = agent.state_message().expect("message");
        let port = sc.servicers[i].docking_port_m;
        assert_eq!(msg.docking_port_m, port);
        // The corridor waypoint at r_hold,0 = 3 m: the mouth, 0.6 m out along the port axis.
        let w = port + 0.6 * port.normalize();
        let r_to = target.r_ot().inverse();
        let rate = target.angular_velocity_radps - r_to * target.lvlh.omega_radps;
        let (k, rho, a) = (rate.normalize(), r_to * own.position_m, msg.aim_m);
        assert!(
            (k.dot(&a) - k.dot(&w)).abs() < 1e-9,
            "same height along the axis"
        );
        let (wp, ap) = (w - k.dot(&w) * k, a - k.dot(&a) * k);
        assert!(
            (wp.norm() - ap.norm()).abs() < 1e-9,
            "same distance from the axis"
        );
        let mut theta = wp.cross(&ap).dot(&k).atan2(wp.dot(&ap));
        if theta < 0.0 {
            theta += std::f64::consts::TAU;
        }
        // The target may turn more than once while the servicer flies in: τ = (θ + 2πn)/|ω|.
        let dist = (a - rho).norm();
        let tau = (0..10)
            .map(|n| (theta + std::f64::consts::TAU * n as f64) / rate.norm())
            .find(|tau| (dist - v_max * tau).abs() < 1e-6);
        assert!(
            tau.is_some_and(|t| t > 5.0),
            "servicer {}: {dist} m to fly, the aim turned by {theta} rad",
            i + 1
        );
    }
    // At its port, the servicer aims at the port.
    let mut at_port = sc.clone();
    at_port.controller.holding_radius_initial_m = at_port.controller.holding_radius_min_m;
    let mut plant = Plant::new(&at_port).expect("plant");
    let mut agent = Agent::new(at_port.agent_config(0).expect("config")).expect("agent");
    let mut m = plant.measure(0, 0.0, &mut log);
    let (_, view) = plant.measure_exact(0).solution().expect("complete");
    let rf = view.docking_reference(&at_port.servicers[0].docking_port_m);
    m.position_m = Some(rf.position_m);
    m.velocity_mps = Some(rf.velocity_mps);
    agent.sense(0.0, &m);
    agent.plan(0.0, &[]);
    let aim = agent.state_message().expect("message").aim_m;
    assert!(
        (aim - at_port.servicers[0].docking_port_m).norm() < 1e-9,
        "{aim}"
    );
}

#[test]
fn a_handover_prior_plans_from_the_first_tick() {
    let mut sc = scenario("paper-mc.toml");
    sc.sim.duration_s = 0.3;
    assert!(sc.navigation.settings.target.rate_prior.is_some());
    let first_plan = |sc: &Scenario| -> Vec<f64> {
        let r = run(sc).expect("run");
        (1..=sc.servicers.len())
            .map(|id| {
                rows(&r, id)
                    .iter()
                    .find(|s| matches!(s.mpc_status, MpcState::Planned(_)))
                    .expect("plans")
                    .t_s
            })
            .collect()
    };
    assert_eq!(first_plan(&sc), vec![0.0; 3]);
    let mut without = sc.clone();
    without.navigation.settings.target.rate_prior = None;
    let t = first_plan(&without);
    assert!(t.iter().all(|&t| (t - 0.1).abs() < 1e-9), "{t:?}");
}
