//! Run a scenario and write its CCSDS messages.
//!
//! ```text
//! cargo run --release -p rvdock-ccsds --example 01_paper_ccsds -- OUT_DIR \
//!     [--scenario FILE.toml] [--epoch 2016-12-31T23:59:40Z] [--inputs inputs.csv]
//! ```
//!
//! The run's target ECI states are not recorded by the simulator, so they are rebuilt here by
//! propagating [`TargetOrbit`] with the run's integrator step (the same RK4 steps the plant
//! takes; the exporter checks them against the recorded `R_OI`). The epoch defaults to
//! `2000-01-01T12:00:00Z`; `CREATION_DATE` is fixed to the epoch so the files are
//! reproducible. `--inputs` also writes the exporter's inputs at full precision (shortest
//! round-trip decimals) for an independent check of the messages
//! (`crates/rvdock-ccsds/tests/check_messages.py`). Prints the time taken by the export
//! alone.

use std::path::PathBuf;
use std::time::Instant;

use rvdock::scenario::Scenario;
use rvdock::time::UtcEpoch;
use rvdock_ccsds::{ExportOptions, RunEphemeris};

#[path = "../tests/common/run.rs"]
mod run;
use run::ephemeris;

/// The inputs as CSV: `body,k,t_s,x,y,z,vx,vy,vz,qw,qx,qy,qz,ow,ox,oy,oz` with, for the
/// target, its ECI state, `q_IB` and `R_OI`; for `servicer<i>`, its LVLH state and `q_IB`.
fn inputs_csv(e: &RunEphemeris) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "# epoch={} j2={} mu_m3ps2={:e}\nbody,k,t_s,x,y,z,vx,vy,vz,qw,qx,qy,qz,ow,ox,oy,oz\n",
        e.epoch,
        e.j2,
        rvdock::math::MU_EARTH_M3PS2
    );
    let q = |q: &nalgebra::UnitQuaternion<f64>| format!("{:e},{:e},{:e},{:e}", q.w, q.i, q.j, q.k);
    let v = |v: &nalgebra::Vector3<f64>| format!("{:e},{:e},{:e}", v.x, v.y, v.z);
    for (k, t) in e.target.iter().enumerate() {
        let _ = writeln!(
            s,
            "target,{k},{:e},{},{},{},{}",
            t.t_s,
            v(&t.position_eci_m),
            v(&t.velocity_eci_mps),
            q(&t.q_body_to_eci),
            q(&t.q_eci_to_lvlh)
        );
    }
    for (i, ss) in e.servicers.iter().enumerate() {
        for (k, x) in ss.iter().enumerate() {
            let _ = writeln!(
                s,
                "servicer{},{k},{:e},{},{},{},,,,",
                i + 1,
                e.target[k].t_s,
                v(&x.position_lvlh_m),
                v(&x.velocity_lvlh_mps),
                q(&x.q_body_to_eci)
            );
        }
    }
    s
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: 01_paper_ccsds OUT_DIR [--scenario FILE] [--epoch UTC] [--inputs FILE]";
    let out = PathBuf::from(args.next().ok_or(usage)?);
    let (mut sc, mut epoch, mut inputs) = (Scenario::paper(), UtcEpoch::default(), None);
    while let Some(flag) = args.next() {
        let value = args.next().ok_or(usage)?;
        match flag.as_str() {
            "--scenario" => sc = Scenario::from_file(value.as_ref())?,
            "--epoch" => epoch = UtcEpoch::parse(&value)?,
            "--inputs" => inputs = Some(PathBuf::from(value)),
            _ => return Err(usage.into()),
        }
    }
    let t0 = Instant::now();
    let run = rvdock::sim::run(&sc)?;
    let sim_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let eph = ephemeris(&sc, &run, epoch);
    let rebuild_s = t1.elapsed().as_secs_f64();
    let mut opts = ExportOptions::new(epoch);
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
    if let Some(p) = inputs {
        std::fs::write(&p, inputs_csv(&eph)).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let bytes: u64 = paths
        .iter()
        .map(|p| std::fs::metadata(p).map_or(0, |m| m.len()))
        .sum();
    println!(
        "{} servicers, {} samples, {:.1} s simulated: run {:.3} s; target orbit rebuilt {:.2} ms, \
         messages as text {:.2} ms, written {:.2} ms ({} files, {} kB in {})",
        eph.servicers.len(),
        eph.target.len(),
        sc.sim.duration_s,
        sim_s,
        rebuild_s * 1e3,
        text_s * 1e3,
        write_s * 1e3,
        paths.len(),
        bytes / 1000,
        out.display()
    );
    Ok(())
}
