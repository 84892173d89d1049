//! `[navigation]`: the raw sensors of the plant, their rates and latencies, the filter's
//! statuses under navigation faults, the broadcast schedule, and the section's validation.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};
use rvdock::agent::{Agent, Measurements, NavStatus};
use rvdock::control::NeighbourState;
use rvdock::math::so3;
use rvdock::plant::{exact_own_state, exact_target_view, Comms, Plant};
use rvdock::scenario::{Scenario, ScenarioError, PAPER_TOML};
use rvdock::sim::{EventLog, Monitor, Simulation};

/// The paper scenario with `extra` TOML appended, cut to `duration_s`.
/// Servicer 1 at one tick: position, velocity, rate, attitude, target attitude.
type PastTick = (
    Vector3<f64>,
    Vector3<f64>,
    Vector3<f64>,
    Rotation3<f64>,
    Rotation3<f64>,
);

fn paper_with(extra: &str, duration_s: f64) -> Scenario {
    let text = format!("{PAPER_TOML}\n{extra}\n");
    let mut file: rvdock::scenario::ScenarioFile = toml::from_str(&text).expect("parses");
    file.sim.duration_s = duration_s;
    Scenario::from_parsed(file, Path::new("nav.toml")).expect("valid")
}

const KALMAN: &str = r#"
[navigation]
filter = "kalman"
relative_rate_hz = 10.0
relative_latency_s = 0.05
gyro_rate_hz = 50.0
gyro_latency_s = 0.02
star_tracker_rate_hz = 5.0
target_pose_rate_hz = 10.0
target_pose_latency_s = 0.1
"#;

/// Exact raw sensors: each field arrives only at the ticks `k` with `k − L` a multiple of its
/// period `P` (in integrator steps), holds the truth of tick `k − L`, and says its age `L h`;
/// the LVLH frame comes every tick and is the current one.
#[test]
fn raw_sensors_deliver_at_their_rates_with_their_latency() {
    let sc = paper_with(KALMAN, 2.0);
    let h = sc.sim.integrator_dt_s;
    let mut plant = Plant::new(&sc).expect("plant");
    let mut log = EventLog::default();
    let zero = vec![Vector3::zeros(); sc.servicers.len()];
    // (position, velocity, rate, attitude, target attitude) of servicer 1 at every tick.
    let mut past: Vec<PastTick> = Vec::new();
    let close =
        |a: &Rotation3<f64>, b: &Rotation3<f64>| so3::log(&(a.inverse() * b)).norm() < 1e-12;
    let mut seen = [0usize; 4];
    for k in 0..200usize {
        let t = k as f64 * h;
        let own = exact_own_state(plant.truth(), 0);
        let view = exact_target_view(plant.truth());
        past.push((
            own.position_m,
            own.velocity_mps,
            own.angular_velocity_radps,
            own.attitude,
            view.attitude,
        ));
        let m = plant.measure(0, t, &mut log);
        let due = |period: usize, latency: usize| k >= latency && (k - latency) % period == 0;
        // Relative navigation: P = 10, L = 5.
        assert_eq!(m.position_m.is_some(), due(10, 5), "tick {k}");
        assert_eq!(m.velocity_mps.is_some(), due(10, 5), "tick {k}");
        if let Some(r) = m.position_m {
            let p = &past[k - 5];
            assert!((r - p.0).norm() < 1e-12 && (m.velocity_mps.unwrap() - p.1).norm() < 1e-12);
            assert!((m.relative_age_s.unwrap() - 5.0 * h).abs() < 1e-12);
            seen[0] += 1;
        }
        // Gyro: P = 2, L = 2.
        assert_eq!(m.angular_velocity_radps.is_some(), due(2, 2), "tick {k}");
        if let Some(w) = m.angular_velocity_radps {
            assert!((w - past[k - 2].2).norm() < 1e-15);
            assert!((m.angular_velocity_age_s.unwrap() - 2.0 * h).abs() < 1e-12);
            seen[1] += 1;
        }
        // Star tracker: P = 20, L = 0.
        assert_eq!(m.attitude.is_some(), due(20, 0), "tick {k}");
        if let Some(a) = m.attitude {
            assert!(close(&a, &past[k].3));
            assert_eq!(m.attitude_age_s, Some(0.0));
            seen[2] += 1;
        }
        // Target pose: P = 10, L = 10.
        assert_eq!(m.target_attitude.is_some(), due(10, 10), "tick {k}");
        if let Some(a) = m.target_attitude {
            assert!(close(&a, &past[k - 10].4));
            seen[3] += 1;
        }
        // Never measured by the raw sensors.
        assert!(m.target_angular_velocity_radps.is_none());
        assert!(m.target_angular_acceleration_radps2.is_none());
        assert_eq!(m.lvlh, Some(view.lvlh));
        plant.step(&zero, &zero, h);
    }
    assert_eq!(seen, [20, 99, 10, 19]);
}

/// With the default `filter = "none"` every tick delivers the complete navigation solution.
#[test]
fn without_a_filter_every_tick_is_the_complete_solution() {
    let sc = paper_with("", 1.0);
    let mut plant = Plant::new(&sc).expect("plant");
    let mut log = EventLog::default();
    let zero = vec![Vector3::zeros(); sc.servicers.len()];
    for k in 0..50 {
        let m = plant.measure(1, k as f64 * 0.01, &mut log);
        assert!(m.solution().is_some(), "tick {k}");
        assert!(m.relative_age_s.is_none() && m.attitude_age_s.is_none());
        plant.step(&zero, &zero, 0.01);
    }
}

/// Records every servicer's navigation status at every integrator step.
#[derive(Default)]
struct Statuses(Vec<(f64, [NavStatus; 3])>);

impl Monitor for Statuses {
    fn on_inputs(&mut self, sim: &Simulation) {
        self.0.push((
            sim.time_s(),
            [sim.nav_status(0), sim.nav_status(1), sim.nav_status(2)],
        ));
    }
}

/// The `[[faults.navigation]]` windows with the filter: a dropout dead-reckons from its first
/// missed measurement and is lost once the relative navigation has been overdue for
/// `max_dead_reckon_s`; a NaN window is rejected at every tick (the gyro delivers every
/// tick) and counted; both recover at the first measurements after the window.
#[test]
fn navigation_faults_dead_reckon_reject_and_lose_as_the_guard_does() {
    let sc = paper_with(
        r#"
[navigation]
filter = "kalman"
[fdir]
max_dead_reckon_s = 1.5
[[faults.navigation]]
servicer = 1
start_s = 5.0
end_s = 8.0
mode = "dropout"
[[faults.navigation]]
servicer = 2
start_s = 10.0
end_s = 11.0
mode = "nan"
"#,
        14.0,
    );
    let mut sim = Simulation::new(&sc).expect("builds");
    let mut st = Statuses::default();
    sim.run_to_end(&mut st);
    let at = |t: f64, i: usize| {
        st.0.iter()
            .find(|(s, _)| (s - t).abs() < 1e-9)
            .map(|(_, v)| v[i])
            .expect("a tick")
    };
    assert_eq!(at(4.99, 0), NavStatus::Measured);
    assert_eq!(at(5.0, 0), NavStatus::DeadReckoned);
    // The last fix before the window was taken at 4.9 s; overdue by 1.5 s after 6.49 s.
    assert_eq!(at(6.49, 0), NavStatus::DeadReckoned);
    assert_eq!(at(6.5, 0), NavStatus::Lost);
    assert_eq!(at(7.99, 0), NavStatus::Lost);
    assert_eq!(at(8.0, 0), NavStatus::Measured);
    assert_eq!(at(9.99, 1), NavStatus::Measured);
    for k in 1000..1100 {
        assert_eq!(at(k as f64 * 0.01, 1), NavStatus::Rejected, "tick {k}");
    }
    assert_eq!(at(11.0, 1), NavStatus::Measured);
    // Servicer 3 is lost only while it acquires the target's rate (its first two pose fixes).
    assert!(st
        .0
        .iter()
        .all(|(t, v)| v[2] != NavStatus::Lost || *t < 0.1 - 1e-9));
    // Every servicer is back on track: the estimate of servicer 1 after its loss is within
    // millimetres of the truth.
    let f = sim
        .agent(0)
        .expect("agent 0")
        .nav_filter()
        .expect("a filter");
    let err = (f.translation().unwrap().position_m()
        - exact_own_state(sim.plant().truth(), 0).position_m)
        .norm();
    assert!(err < 5e-3, "{err}");
    let report = sim.into_fault_report();
    assert_eq!(report.nav.rejected_steps, 100, "{:?}", report.nav);
    assert_eq!(report.nav.lost_steps, 150 + 3 * 10, "{:?}", report.nav);
}

/// Servicer 1 alone, its plant with the sensor latencies of [`KALMAN`], flown by `agent` with
/// the measurements passed through `edit`; the largest target-attitude estimation error
/// over the last second (rad).
fn fly(agent: &mut Agent, sc: &Scenario, edit: impl Fn(&mut Measurements)) -> f64 {
    let mut plant = Plant::new(sc).expect("plant");
    let mut log = EventLog::default();
    let h = sc.sim.integrator_dt_s;
    let steps = sc.sim.mpc_steps * sc.sim.substeps;
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let t = k as f64 * h;
        let mut m = plant.measure(0, t, &mut log);
        edit(&mut m);
        agent.sense(t, &m);
        if k % sc.sim.substeps == 0 {
            agent.plan(t, &[]);
        }
        let c = agent.command();
        let a = plant.actuate(0, t, &c.force_body_n, &c.torque_body_nm, Some(&mut log));
        agent.applied(&a.force_saturated_n, &a.torque_saturated_nm, h);
        if k + 100 >= steps {
            let (_, view) = agent.estimate().expect("an estimate");
            let truth = exact_target_view(plant.truth()).attitude;
            worst = worst.max(so3::log(&(view.attitude.inverse() * truth)).norm());
        }
        plant.step(&[a.force_n], &[a.torque_nm], h);
    }
    worst
}

/// Latency: with exact sensors, a filter that knows when each measurement was taken (from
/// the measurement's age, or from its configured latency when the age is not given) tracks
/// the target's attitude to a micro-radian; one that takes the delayed fixes for fresh ones
/// is off by the target's turn over the pose latency (0.54 rad/s × 0.1 s).
#[test]
fn latency_is_compensated_from_the_ages_or_the_configuration() {
    let mut sc = paper_with(KALMAN, 6.0);
    sc.servicers.truncate(1);
    let mk = || Agent::new(sc.agent_config(0).expect("config")).expect("agent");
    let with_ages = fly(&mut mk(), &sc, |_| {});
    let from_config = fly(&mut mk(), &sc, |m| {
        m.relative_age_s = None;
        m.angular_velocity_age_s = None;
        m.attitude_age_s = None;
        m.target_attitude_age_s = None;
    });
    let ignored = fly(&mut mk(), &sc, |m| {
        for a in [
            &mut m.relative_age_s,
            &mut m.angular_velocity_age_s,
            &mut m.attitude_age_s,
            &mut m.target_attitude_age_s,
        ] {
            if a.is_some() {
                *a = Some(0.0);
            }
        }
    });
    assert!(with_ages < 1e-5, "{with_ages:e}");
    assert!(from_config < 1e-5, "{from_config:e}");
    assert!(ignored > 0.03, "{ignored:e}");
}

/// The nominal link of `[navigation] broadcast_*`: a message every second MPC tick (5 Hz),
/// read at the first MPC tick after its 0.15 s latency, with its age.
#[test]
fn broadcasts_go_at_their_rate_and_arrive_with_their_latency() {
    let mut comms = Comms::new(2, 0.1, 10.0, None).with_schedule(2, 2);
    let mut log = EventLog::default();
    let mut inbox = vec![vec![None]; 2];
    let mut got = Vec::new();
    for step in 0..8 {
        let msg = NeighbourState::new(
            Vector3::new(step as f64, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::z(),
        );
        comms.exchange(
            step,
            step as f64 * 0.1,
            &[Some(msg), Some(msg)],
            &mut inbox,
            &mut log,
        );
        got.push(inbox[0][0].map(|m| (m.position_m.x, m.age_s)));
    }
    let want = [
        None,
        None,
        Some((0.0, 0.2)),
        None,
        Some((2.0, 0.2)),
        None,
        Some((4.0, 0.2)),
        None,
    ];
    for (g, w) in got.iter().zip(want) {
        match (g, w) {
            (None, None) => {}
            (Some((x, a)), Some((wx, wa))) => {
                assert!((x - wx).abs() < 1e-12 && (a - wa).abs() < 1e-12, "{got:?}")
            }
            _ => panic!("{got:?}"),
        }
    }
    let sc = paper_with(
        "[navigation]\nbroadcast_rate_hz = 5.0\nbroadcast_latency_s = 0.15",
        1.0,
    );
    assert_eq!(sc.navigation.broadcast_every_steps, 2);
    assert_eq!(sc.navigation.broadcast_delay_steps, 2);
}

/// Every bad `[navigation]` entry is an error naming the field and the reason.
#[test]
fn bad_navigation_entries_name_the_field() {
    for (extra, field, needle) in [
        (
            "filter = \"kalman\"\nrelative_rate_hz = 30.0",
            "navigation.relative_rate_hz",
            "divide",
        ),
        (
            "filter = \"kalman\"\ngyro_rate_hz = 0.0",
            "navigation.gyro_rate_hz",
            "> 0",
        ),
        (
            "filter = \"kalman\"\ngyro_latency_s = 0.015",
            "navigation.gyro_latency_s",
            "whole number",
        ),
        (
            "filter = \"kalman\"\nstar_tracker_latency_s = 3.0",
            "navigation.star_tracker_latency_s",
            "[0, 2]",
        ),
        (
            "filter = \"kalman\"\ntarget_pose_rate_hz = 0.2",
            "navigation.target_pose_rate_hz",
            "π/2",
        ),
        (
            "broadcast_rate_hz = 3.0",
            "navigation.broadcast_rate_hz",
            "MPC rate",
        ),
        (
            "broadcast_latency_s = -1.0",
            "navigation.broadcast_latency_s",
            "finite time",
        ),
        (
            "[navigation.kalman]\ngyro_sigma_radps = 0.0",
            "navigation.kalman.gyro_sigma_radps",
            "> 0",
        ),
        (
            "[navigation.kalman]\nmass_prior = nan",
            "navigation.kalman.mass_prior",
            "finite",
        ),
        (
            "[navigation.kalman]\naccel_noise_mps2_per_sqrt_hz = -1.0",
            "navigation.kalman.accel_noise_mps2_per_sqrt_hz",
            "≥ 0",
        ),
    ] {
        let text = format!("{PAPER_TOML}\n[navigation]\n{extra}\n");
        let text = text.replace("[navigation]\n[navigation.kalman]", "[navigation.kalman]");
        let e = Scenario::from_toml_str(&text, Path::new("bad.toml")).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(&e, ScenarioError::Invalid { field: f, .. } if f == field),
            "{extra}: {msg}"
        );
        assert!(
            msg.contains("bad.toml") && msg.contains(needle),
            "{extra}: {msg}"
        );
    }
    // Unknown fields are errors; the sensor rates of the guard are not checked.
    let text = format!("{PAPER_TOML}\n[navigation]\ngyro_hz = 100.0\n");
    let msg = Scenario::from_toml_str(&text, Path::new("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("gyro_hz"), "{msg}");
    let text = format!("{PAPER_TOML}\n[navigation]\nrelative_rate_hz = 30.0\n");
    assert!(Scenario::from_toml_str(&text, Path::new("ok.toml")).is_ok());
    // The section round-trips, and is left out when at its defaults.
    let sc = paper_with(KALMAN, 40.0);
    let back = Scenario::from_toml_str(&sc.to_toml(), Path::new("back.toml")).unwrap();
    assert_eq!(back.file.navigation, sc.file.navigation);
    assert!(!Scenario::paper().to_toml().contains("[navigation"));
}
