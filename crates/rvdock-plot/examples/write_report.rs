//! Write `DIR/report.html` for the finished run in `DIR`, or `DIR/mc_report.html` for the
//! campaign in `DIR` (a directory with `runs.csv`).
//!
//! ```text
//! cargo run -p rvdock-plot --example write_report -- DIR
//! ```

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().ok_or("usage: write_report DIR")?);
    if let Some(a) = args.next() {
        return Err(format!("unexpected argument `{a}`"));
    }
    let t0 = Instant::now();
    let path = if dir.join("runs.csv").exists() {
        rvdock_plot::write_mc_report(&dir).map_err(|e| e.to_string())?
    } else {
        let run = rvdock_plot::read_run_dir(&dir).map_err(|e| e.to_string())?;
        rvdock_plot::write_run_report(&dir, &run).map_err(|e| e.to_string())?
    };
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    println!(
        "wrote {} ({bytes} bytes) in {:.3} s",
        path.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
