//! Run a scenario and write its CCSDS messages.
//!
//! ```text
//! cargo run --release -p rvdock-ccsds --example 01_paper_ccsds -- OUT_DIR \
//!     [--scenario FILE.toml] [--epoch 2016-12-31T23:59:40Z]
//! ```
//!
//! The ephemeris is made of the run's recorded rows (the target's ECI state is one of them),
//! as `rvdock export ccsds` makes it of a run directory. `--epoch` replaces the scenario's
//! `orbit.epoch` (default `2000-01-01T12:00:00Z`); `CREATION_DATE` is fixed to the epoch so
//! the files are reproducible. Prints the time taken by each step of the export.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rvdock::scenario::Scenario;
use rvdock::time::UtcEpoch;
use rvdock_ccsds::{ExportOptions, RunEphemeris};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: 01_paper_ccsds OUT_DIR [--scenario FILE] [--epoch UTC]";
    let out = PathBuf::from(args.next().ok_or(usage)?);
    let mut sc = Scenario::paper();
    let mut epoch = None;
    while let Some(flag) = args.next() {
        let value = args.next().ok_or(usage)?;
        match flag.as_str() {
            "--scenario" => sc = Scenario::from_file(value.as_ref())?,
            "--epoch" => epoch = Some(UtcEpoch::parse(&value)?),
            _ => return Err(usage.into()),
        }
    }
    if let Some(e) = epoch {
        let mut file = sc.file.clone();
        file.orbit.epoch = e;
        sc = Scenario::from_parsed(file, Path::new(&sc.source))?;
    }
    let t0 = Instant::now();
    let run = rvdock::sim::run(&sc)?;
    let sim_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let eph = RunEphemeris::from_run(&sc, &run)?;
    let rows_s = t1.elapsed().as_secs_f64();
    let mut opts = ExportOptions::new(sc.epoch);
    opts.run_comment = Some(format!("Scenario {}", sc.name.to_uppercase()));
    // The messages as text (best of 5), then written to files.
    let mut text_s = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        std::hint::black_box(rvdock_ccsds::export(&eph, &opts)?);
        text_s = text_s.min(t.elapsed().as_secs_f64());
    }
    let t2 = Instant::now();
    let paths = rvdock_ccsds::write_dir(&out, &eph, &opts)?;
    let write_s = t2.elapsed().as_secs_f64();
    let bytes: u64 = paths
        .iter()
        .map(|p| std::fs::metadata(p).map_or(0, |m| m.len()))
        .sum();
    println!(
        "{} servicers, {} samples, {:.1} s simulated: run {:.3} s; ephemeris from the rows \
         {:.2} ms, messages as text {:.2} ms, written {:.2} ms ({} files, {} kB in {})",
        eph.servicers.len(),
        eph.target.len(),
        sc.sim.duration_s,
        sim_s,
        rows_s * 1e3,
        text_s * 1e3,
        write_s * 1e3,
        paths.len(),
        bytes / 1000,
        out.display()
    );
    Ok(())
}
