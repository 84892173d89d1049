//! The navigation columns of `trajectory.csv` (`est_*`, `sig_*`, `docs/outputs.md`):
//!
//! - with the Kalman filter, the recorded estimate is the agent's, read independently by a
//!   monitor of its own at the same ticks, and each σ is the square root of a diagonal element
//!   of the filter's covariance blocks (and lies where the worst-direction σ of the block,
//!   its largest eigenvalue's root, puts it: between the largest diagonal σ and the root of
//!   the trace);
//! - with `filter = "none"` and no sensor noise, the estimate is the truth, the biases are
//!   zero and the σ cells are empty;
//! - the columns round-trip through the run-file reader, and a file without them still reads.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use rvdock::math::so3;
use rvdock::mc::{draw, run_seed};
use rvdock::runfile::{column_names, csv_text, read_csv, TrajectoryRow};
use rvdock::scenario::{FilterKind, Scenario, ScenarioFile, PAPER_TOML};
use rvdock::sim::{self, Monitor, NavAxes, Recorder, Simulation, TRAJECTORY_CSV_HEADER};

const PAPER_MC: &str = include_str!("../../../scenarios/paper-mc.toml");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-navcols-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// What the probe read of one servicer at one MPC tick, straight from the agent and its
/// filter: the estimate and the covariance diagonals, and the worst-direction σ of each block.
struct Read {
    estimate: Option<[Vector3<f64>; 8]>,
    /// Per block, the diagonal variances.
    variances: Option<[Vector3<f64>; 8]>,
    worst: [f64; 8],
}

/// A monitor that reads every agent at every MPC tick, independently of the recorder.
#[derive(Default)]
struct Probe {
    reads: Vec<Read>,
}

fn diag(p: &dyn Fn(usize, usize) -> f64, off: usize) -> Vector3<f64> {
    Vector3::new(p(off, off), p(off + 1, off + 1), p(off + 2, off + 2))
}

impl Monitor for Probe {
    fn on_sample(&mut self, sim: &Simulation) {
        for i in 0..sim.servicers() {
            let a = sim.agent(i).expect("an agent in this process");
            let f = a.nav_filter().expect("a Kalman filter");
            let estimate = a.estimate().map(|(own, tg)| {
                [
                    own.position_m,
                    own.velocity_mps,
                    so3::log(&own.attitude),
                    own.angular_velocity_radps,
                    so3::log(&tg.attitude),
                    tg.angular_velocity_radps,
                    a.acceleration_bias_body_mps2(),
                    a.angular_acceleration_bias_radps2(),
                ]
            });
            let variances = match (
                f.translation_covariance(),
                f.attitude_covariance(),
                f.target_covariance(),
            ) {
                (Some(tr), Some(at), Some(tg)) => {
                    let ab = f.acceleration_bias_covariance().unwrap();
                    let wb = f.angular_acceleration_bias_covariance().unwrap();
                    Some([
                        diag(&|r, c| tr[(r, c)], 0),
                        diag(&|r, c| tr[(r, c)], 3),
                        diag(&|r, c| at[(r, c)], 0),
                        diag(&|r, c| at[(r, c)], 3),
                        diag(&|r, c| tg[(r, c)], 0),
                        diag(&|r, c| tg[(r, c)], 3),
                        diag(&|r, c| ab[(r, c)], 0),
                        diag(&|r, c| wb[(r, c)], 0),
                    ])
                }
                _ => None,
            };
            let s = f.sigmas();
            self.reads.push(Read {
                estimate,
                variances,
                worst: [
                    s.position_m,
                    s.velocity_mps,
                    s.attitude_rad,
                    s.angular_velocity_radps,
                    s.target_attitude_rad,
                    s.target_angular_velocity_radps,
                    s.acceleration_bias_mps2,
                    s.angular_acceleration_bias_radps2,
                ],
            });
        }
    }
}

/// One dispersed run of paper-mc with the Kalman filter, `duration_s` long: the recorder's
/// samples and the probe's reads.
fn kalman_run(duration_s: f64, seed: u64) -> (Recorder, Probe) {
    let mut file: ScenarioFile = toml::from_str(PAPER_MC).unwrap();
    file.navigation.filter = FilterKind::Kalman;
    file.sim.duration_s = duration_s;
    let base = Scenario::from_parsed(file, Path::new("paper-mc-kalman.toml")).unwrap();
    let run = draw(&base, run_seed(seed, 0)).unwrap();
    let mut sim = Simulation::builder(&run.scenario)
        .with_perturbations(&run.perturbations)
        .build()
        .unwrap();
    let mut monitors = (Recorder::new(&run.scenario), Probe::default());
    sim.run_to_end(&mut monitors);
    monitors
}

/// `a` and `b` agree to the ten significant digits of `{:.9e}`.
fn close(what: &str, a: f64, b: f64) {
    let ok = a == b || (a - b).abs() <= 6e-10 * a.abs().max(b.abs());
    assert!(ok, "{what}: {a:e} vs {b:e}");
}

#[test]
fn the_recorded_estimate_and_sigmas_are_the_filters() {
    let (rec, probe) = kalman_run(3.0, 5);
    assert_eq!(rec.samples.len(), probe.reads.len());
    let (mut with_estimate, mut with_sigma) = (0, 0);
    for (s, r) in rec.samples.iter().zip(&probe.reads) {
        // The estimate: the same numbers, bit for bit.
        assert_eq!(
            s.estimate.map(|e| e.as_array()),
            r.estimate,
            "t = {} s",
            s.t_s
        );
        match (&s.sigma, &r.variances) {
            (Some(sig), Some(var)) => {
                with_sigma += 1;
                for (b, (sv, vv)) in sig.as_array().iter().zip(var).enumerate() {
                    for k in 0..3 {
                        assert_eq!(sv[k], vv[k].sqrt(), "block {b}, axis {k}, t = {} s", s.t_s);
                    }
                    // The worst direction's σ = sqrt(λ_max): max diagonal ≤ λ_max ≤ trace.
                    let (lo, hi) = (sv.amax(), sv.norm());
                    let w = r.worst[b];
                    assert!(
                        w >= lo * (1.0 - 1e-9) && w <= hi * (1.0 + 1e-9),
                        "block {b}: {w:e} not in [{lo:e}, {hi:e}]"
                    );
                }
            }
            (None, None) => {}
            (a, b) => panic!("t = {} s: recorded {a:?}, filter {}", s.t_s, b.is_some()),
        }
        with_estimate += usize::from(s.estimate.is_some());
    }
    // The filter acquires within the first half second: most ticks carry both.
    let n = rec.samples.len();
    assert!(
        with_estimate > n * 3 / 4 && with_sigma > n * 3 / 4,
        "{with_estimate}, {with_sigma} of {n}"
    );

    // Through the file: within its precision, and a fixed point of read-then-write.
    let dir = tmp("kalman");
    let rows: Vec<TrajectoryRow> = rec.samples.iter().map(TrajectoryRow::from).collect();
    let text = csv_text(&rows);
    let path = dir.join("trajectory.csv");
    std::fs::write(&path, &text).unwrap();
    let back: Vec<TrajectoryRow> = read_csv(&path).unwrap();
    assert_eq!(csv_text(&back), text);
    for (row, s) in back.iter().zip(&rec.samples) {
        for (got, want, what) in [
            (row.estimate(), s.estimate, "estimate"),
            (row.sigma(), s.sigma, "sigma"),
        ] {
            assert_eq!(got.is_some(), want.is_some(), "{what} at t = {} s", s.t_s);
            if let (Some(g), Some(w)) = (got, want) {
                for (gv, wv) in g.as_array().iter().zip(w.as_array()) {
                    for k in 0..3 {
                        close(what, gv[k], wv[k]);
                    }
                }
            }
        }
    }
}

#[test]
fn without_a_filter_and_without_noise_the_estimate_is_the_truth() {
    let mut file: ScenarioFile = toml::from_str(PAPER_TOML).unwrap();
    file.sim.duration_s = 2.0;
    let sc = Scenario::from_parsed(file, Path::new("paper.toml")).unwrap();
    assert!(sc.agent_config(0).unwrap().navigation.filter.is_none());
    let run = sim::run(&sc).unwrap();
    let ns = sc.servicers.len();
    assert_eq!(run.samples.len(), run.target.len() * ns);
    for (k, s) in run.samples.iter().enumerate() {
        let t = &run.target[k / ns];
        let e: NavAxes = s.estimate.expect("the guard's estimate");
        assert!(s.sigma.is_none(), "the guard has no covariance");
        let truth = [
            s.position_m,
            s.velocity_mps,
            s.rotation_vector_rad,
            s.angular_velocity_radps,
            t.rotation_vector_rad,
            t.angular_velocity_radps,
            Vector3::zeros(),
            Vector3::zeros(),
        ];
        for (b, (ev, tv)) in e.as_array().iter().zip(truth).enumerate() {
            assert!(
                (ev - tv).amax() <= 1e-12 * tv.amax().max(1.0),
                "block {b} at t = {} s: {ev:?} vs {tv:?}",
                s.t_s
            );
        }
        // In the file the σ cells are empty.
        let row = TrajectoryRow::from(s);
        assert!(row.sigma().is_none() && row.sig_x_m.is_none() && row.est_x_m.is_some());
    }
}

#[test]
fn the_columns_round_trip_and_older_files_still_read() {
    let names = column_names::<TrajectoryRow>();
    assert_eq!(names.join(","), *TRAJECTORY_CSV_HEADER);
    let est: Vec<_> = names.iter().filter(|c| c.starts_with("est_")).collect();
    let sig: Vec<_> = names.iter().filter(|c| c.starts_with("sig_")).collect();
    assert_eq!((est.len(), sig.len()), (24, 24));
    // Every column has its unit in its name, and every estimate its σ.
    for c in est.iter().chain(&sig) {
        assert!(
            ["_m", "_mps", "_rad", "_radps", "_mps2", "_radps2"]
                .iter()
                .any(|u| c.ends_with(u)),
            "{c}"
        );
    }

    let (rec, _) = kalman_run(1.0, 2);
    let rows: Vec<TrajectoryRow> = rec.samples.iter().map(TrajectoryRow::from).collect();
    let text = csv_text(&rows);
    let dir = tmp("older");
    // The header names every column once; the file read back writes the same text.
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header, names);
    let path = dir.join("trajectory.csv");
    std::fs::write(&path, &text).unwrap();
    assert_eq!(csv_text(&read_csv::<TrajectoryRow>(&path).unwrap()), text);

    // The same file without the navigation columns (as written before they existed).
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("est_") && !header[i].starts_with("sig_"))
        .collect();
    let older: String = text
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",") + "\n"
        })
        .collect();
    let path = dir.join("older.csv");
    std::fs::write(&path, &older).unwrap();
    let back: Vec<TrajectoryRow> = read_csv(&path).unwrap();
    assert_eq!(back.len(), rows.len());
    for (b, r) in back.iter().zip(&rows) {
        assert!(b.estimate().is_none() && b.sigma().is_none());
        for k in 0..3 {
            close("r", b.position_m()[k], r.position_m()[k]);
            close(
                "phi",
                b.rotation_vector_rad()[k],
                r.rotation_vector_rad()[k],
            );
        }
    }
    // A truth column stays required.
    let no_x: String = text
        .lines()
        .map(|l| l.split(',').skip(3).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(&path, no_x).unwrap();
    let err = read_csv::<TrajectoryRow>(&path).unwrap_err().to_string();
    assert!(err.contains("missing column `t_s`"), "{err}");
}
