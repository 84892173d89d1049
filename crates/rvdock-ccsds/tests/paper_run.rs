//! A simulated run exported and read back: the paper scenario (nonlinear truth) and its CW
//! variant, shortened to 5 s, at a scenario epoch of 2026.
//!
//! The ephemeris is made of the run's recorded rows ([`RunEphemeris::from_run`], the path of
//! a run directory). Oracles: the target's recorded ECI state equals an independent
//! propagation of the scenario's orbit ([`TargetOrbit`] stepped with the run's integrator
//! step); the exporter's frame check passes (the recorded `R_OI` is the LVLH frame of the
//! recorded state); the relative OEM read back is the simulator's relative state; and a run
//! written to a directory and read back gives the same messages to the files' rounding.

use std::path::Path;

use rvdock::dynamics::{step_translation, TargetOrbit, TranslationModel};
use rvdock::scenario::{Scenario, TruthKind, PAPER_TOML};
use rvdock::time::UtcEpoch;
use rvdock_ccsds::{export, read_run, ExportOptions, Oem, RunEphemeris};

fn scenario(truth: &str) -> Scenario {
    let text = PAPER_TOML
        .replace("duration_s = 40.0", "duration_s = 5.0")
        .replace("truth = \"nonlinear\"", &format!("truth = \"{truth}\""))
        .replace("[orbit]", "[orbit]\nepoch = \"2026-01-01T00:00:00Z\"");
    Scenario::from_toml_str(&text, Path::new("paper-5s")).unwrap()
}

/// The target's ECI states at the run's sample times, propagated here.
fn propagated_target(
    sc: &Scenario,
    samples: usize,
) -> Vec<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)> {
    let model = match sc.sim.truth {
        TruthKind::Nonlinear => TranslationModel::Nonlinear { j2: sc.j2 },
        TruthKind::Cw => TranslationModel::Cw,
    };
    let mut orbit = TargetOrbit::new(&sc.orbit, model);
    (0..samples)
        .map(|k| {
            if k > 0 {
                for _ in 0..sc.sim.substeps {
                    step_translation(&mut orbit, &mut [], &[], sc.sim.integrator_dt_s);
                }
            }
            orbit.eci_state()
        })
        .collect()
}

fn check(truth: &str) {
    let sc = scenario(truth);
    let epoch = UtcEpoch::parse("2026-01-01T00:00:00Z").unwrap();
    assert_eq!(sc.epoch, epoch);
    let run = rvdock::sim::run(&sc).unwrap();
    let eph = RunEphemeris::from_run(&sc, &run).unwrap();
    assert_eq!(eph.epoch, epoch);
    assert_eq!(eph.target.len(), 51);
    for (t, (r, v)) in eph.target.iter().zip(propagated_target(&sc, 51)) {
        assert!((t.position_eci_m - r).amax() <= 1e-6, "t = {}", t.t_s);
        assert!((t.velocity_eci_mps - v).amax() <= 1e-9, "t = {}", t.t_s);
    }
    let opts = ExportOptions::new(epoch);
    let msgs = export(&eph, &opts).unwrap();
    assert_eq!(msgs.len(), 2 + 3 * sc.servicers.len());
    for id in 1..=sc.servicers.len() {
        let name = format!("servicer_{id}_lvlh.oem");
        let m = msgs.iter().find(|m| m.file_name == name).unwrap();
        let oem = Oem::from_kvn(&m.kvn).unwrap();
        let states = &oem.segments[0].states;
        let recorded: Vec<_> = run.samples.iter().filter(|s| s.id == id).collect();
        assert_eq!(states.len(), recorded.len());
        for (s, r) in states.iter().zip(recorded) {
            assert!((s.epoch.seconds_since(&epoch) - r.t_s).abs() < 1e-9);
            assert!((s.position_m - r.position_m).amax() <= 0.5e-6);
            assert!((s.velocity_mps - r.velocity_mps).amax() <= 0.5e-9);
        }
    }

    // The run's directory gives the same messages, to the rounding of its files.
    let dir = std::env::temp_dir().join(format!("rvdock-ccsds-{truth}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    rvdock::sim::write_run(&dir, &sc, &run).unwrap();
    let (sc_back, eph_back) = read_run(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(sc_back.epoch, epoch);
    for name in ["target.oem", "servicer_2.oem"] {
        let kvn = |msgs: &[rvdock_ccsds::Message]| {
            let m = msgs.iter().find(|m| m.file_name == name).unwrap();
            Oem::from_kvn(&m.kvn).unwrap().segments.remove(0).states
        };
        let back = export(&eph_back, &opts).unwrap();
        for (a, b) in kvn(&msgs).iter().zip(kvn(&back)) {
            assert_eq!(a.epoch, b.epoch);
            assert!((a.position_m - b.position_m).amax() <= 2e-6, "{name}");
            assert!((a.velocity_mps - b.velocity_mps).amax() <= 2e-9, "{name}");
        }
    }
}

#[test]
fn paper_nonlinear_run_exports() {
    check("nonlinear");
}

#[test]
fn paper_cw_run_exports() {
    check("cw");
}

/// A `target.csv` without the ECI columns (an older run) is refused with the line and why.
#[test]
fn a_run_without_the_target_eci_state_is_refused_by_line() {
    let sc = scenario("nonlinear");
    let mut file = sc.file.clone();
    file.sim.duration_s = 0.2;
    let sc = Scenario::from_parsed(file, Path::new("short")).unwrap();
    let run = rvdock::sim::run(&sc).unwrap();
    let dir = std::env::temp_dir().join(format!("rvdock-ccsds-old-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    rvdock::sim::write_run(&dir, &sc, &run).unwrap();
    let p = dir.join("target.csv");
    let old: String = std::fs::read_to_string(&p)
        .unwrap()
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            cells[..cells.len() - 6].join(",") + "\n"
        })
        .collect();
    std::fs::write(&p, old).unwrap();
    let e = read_run(&dir).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        e.contains("target.csv: line 2: no ECI state of the target") && e.contains("run it again"),
        "{e}"
    );
}
