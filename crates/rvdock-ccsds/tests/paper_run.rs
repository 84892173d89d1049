//! A simulated run exported and read back: the paper scenario (nonlinear truth) and its CW
//! variant, shortened to 5 s. The exporter's frame check confirms that the rebuilt target
//! orbit is the one the simulator recorded (`R_OI` per sample), and the relative OEM read back
//! is the simulator's relative state.

use std::path::Path;

use rvdock::scenario::{Scenario, PAPER_TOML};
use rvdock::time::UtcEpoch;
use rvdock_ccsds::{export, ExportOptions, Oem};

mod common;

fn check(truth: &str) {
    let text = PAPER_TOML
        .replace("duration_s = 40.0", "duration_s = 5.0")
        .replace("truth = \"nonlinear\"", &format!("truth = \"{truth}\""));
    let sc = Scenario::from_toml_str(&text, Path::new("paper-5s")).unwrap();
    let run = rvdock::sim::run(&sc).unwrap();
    let epoch = UtcEpoch::parse("2026-01-01T00:00:00Z").unwrap();
    let eph = common::run::ephemeris(&sc, &run, epoch);
    assert_eq!(eph.target.len(), 51);
    let msgs = export(&eph, &ExportOptions::new(epoch)).unwrap();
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
}

#[test]
fn paper_nonlinear_run_exports() {
    check("nonlinear");
}

#[test]
fn paper_cw_run_exports() {
    check("cw");
}
