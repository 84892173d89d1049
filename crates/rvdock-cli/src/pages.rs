//! The pages and the CCSDS messages of a run: `viewer.html` and `report.html` (written by
//! every `rvdock run` and by `rvdock view DIR`), `mc_report.html` (by `rvdock mc` and
//! `rvdock mc merge`), and the OEM/AEM files (`rvdock run --ccsds`, `rvdock export ccsds`).
//!
//! The pages are written after the data and the figures: a page that cannot be written is a
//! warning of `rvdock run` and `rvdock mc`, whose data are already on disk, and an error of
//! `rvdock view`, whose only job it is.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rvdock::scenario::{Scenario, MAX_BODIES};
use rvdock::sim::{prepare_output_dir_for, RunResult};
use rvdock::time::UtcEpoch;
use rvdock_ccsds::{ExportOptions, RunEphemeris};
use rvdock_plot::{RunView, ViewerData, ViewerOptions};

use crate::console::{count, duration};

/// A file's size for people: `812 kB`, `2.4 MB`.
pub fn size(path: &Path) -> String {
    let b = std::fs::metadata(path).map_or(0, |m| m.len()) as f64;
    if b < 1e6 {
        format!("{:.0} kB", b / 1e3)
    } else {
        format!("{:.1} MB", b / 1e6)
    }
}

/// Write `viewer.html` and `report.html` of `run` into `dir` (whose `figures/` the report
/// embeds); returns their paths, or the first page's error.
fn write_pages(dir: &Path, run: &RunView) -> Result<[PathBuf; 2], String> {
    let data = ViewerData::from_view(run, &ViewerOptions::default())
        .map_err(|e| format!("viewer.html: {e}"))?;
    let viewer = rvdock_plot::write_viewer(dir, &data).map_err(|e| e.to_string())?;
    let report = rvdock_plot::write_run_report(dir, run).map_err(|e| e.to_string())?;
    Ok([viewer, report])
}

/// The pages of a run just made (after its data and figures are written); a failure is a
/// warning.
pub fn run_pages(dir: &Path, sc: &Scenario, run: &RunResult) {
    let t0 = Instant::now();
    let written = RunView::from_run(sc, run)
        .map_err(|e| e.to_string())
        .and_then(|view| write_pages(dir, &view));
    match written {
        Ok([viewer, report]) => say!(
            "pages: viewer.html ({}), report.html ({}) in {}",
            size(&viewer),
            size(&report),
            duration(t0.elapsed().as_secs_f64())
        ),
        Err(e) => eprintln!("warning: pages not written ({e}); the run's data are written"),
    }
}

/// `rvdock view DIR`: (re)write the pages of the finished run in `dir` and print their paths.
pub fn cmd_view(dir: &Path) -> Result<(), String> {
    let view = rvdock_plot::read_run_dir(dir).map_err(|e| e.to_string())?;
    for p in write_pages(dir, &view)? {
        say!("wrote {} ({})", p.display(), size(&p));
    }
    Ok(())
}

/// The campaign page of the campaign in `dir` (after its files and figures are written); a
/// failure is a warning.
pub fn campaign_page(dir: &Path) {
    match rvdock_plot::write_mc_report(dir) {
        Ok(p) => say!("page: {} ({})", p.display(), size(&p)),
        Err(e) => {
            eprintln!("warning: mc_report.html not written ({e}); the campaign's data are written")
        }
    }
}

/// Every message file an export may write (any servicer count the scenario allows), for
/// replacing an earlier export in the same directory.
fn message_names() -> Vec<String> {
    let mut v = vec!["target.oem".to_owned(), "target.aem".to_owned()];
    for i in 1..=MAX_BODIES {
        v.push(format!("servicer_{i}.oem"));
        v.push(format!("servicer_{i}.aem"));
        v.push(format!("servicer_{i}_lvlh.oem"));
    }
    v
}

/// What an export wrote.
pub struct Exported {
    /// The files, in order.
    pub files: Vec<PathBuf>,
    /// Their total size (bytes).
    pub bytes: u64,
    /// The scenario epoch (`t = 0`).
    pub epoch: UtcEpoch,
    /// Wall time (s).
    pub wall_s: f64,
}

/// Write the CCSDS messages of the finished run in `run_dir` into `out`, replacing an earlier
/// export there (only message files are removed; a non-empty directory without any is
/// refused).
pub fn export_ccsds(
    run_dir: &Path,
    out: &Path,
    relative: bool,
    creation_date: UtcEpoch,
) -> Result<Exported, String> {
    let t0 = Instant::now();
    let (sc, eph): (Scenario, RunEphemeris) =
        rvdock_ccsds::read_run(run_dir).map_err(|e| e.to_string())?;
    let names = message_names();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let kept = prepare_output_dir_for(out, true, &names, &[]).map_err(|e| e.to_string())?;
    for p in &kept {
        eprintln!(
            "warning: {} is not a CCSDS message of rvdock and was left in {}",
            p.display(),
            out.display()
        );
    }
    let mut opts = ExportOptions::new(creation_date);
    opts.relative = relative;
    opts.run_comment = Some(format!("Scenario {}", sc.name));
    let files = rvdock_ccsds::write_dir(out, &eph, &opts).map_err(|e| e.to_string())?;
    let bytes = files
        .iter()
        .map(|p| std::fs::metadata(p).map_or(0, |m| m.len()))
        .sum();
    Ok(Exported {
        files,
        bytes,
        epoch: eph.epoch,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The console line of an export.
pub fn exported_line(e: &Exported, out: &Path) -> String {
    let kb = e.bytes as f64 / 1e3;
    format!(
        "ccsds: {} in {} ({}), t = 0 at {} UTC, in {}",
        count(e.files.len() as u64, "message", "messages"),
        out.display(),
        if kb < 1e3 {
            format!("{kb:.0} kB")
        } else {
            format!("{:.1} MB", kb / 1e3)
        },
        e.epoch,
        duration(e.wall_s)
    )
}

/// `rvdock export ccsds DIR [--out DIR2] [--relative] [--creation-date UTC]`.
pub fn cmd_export_ccsds(
    dir: &Path,
    out: Option<&Path>,
    relative: bool,
    creation_date: Option<UtcEpoch>,
) -> Result<(), String> {
    let out = out.map_or_else(|| dir.join("ccsds"), Path::to_path_buf);
    let creation_date = match creation_date {
        Some(c) => c,
        None => UtcEpoch::now().map_err(|e| format!("the system clock: {e}"))?,
    };
    let e = export_ccsds(dir, &out, relative, creation_date)?;
    say!("{}", exported_line(&e, &out));
    for f in &e.files {
        say!("  {}", f.display());
    }
    Ok(())
}
