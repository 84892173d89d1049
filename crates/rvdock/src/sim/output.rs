//! Writing a run to disk (docs/outputs.md, § A run directory): `summary.json`,
//! `trajectory.csv`, `target.csv` (rows of [`crate::runfile`]), and the resolved
//! `scenario.toml`. Each file is written to a temporary name in the same directory and renamed
//! into place, so a reader never sees half a file.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

use super::RunResult;
use crate::runfile::{column_names, write_csv, TargetRow, TrajectoryRow};
use crate::scenario::Scenario;

/// The header of `trajectory.csv`: the columns of [`TrajectoryRow`], comma-separated.
pub static TRAJECTORY_CSV_HEADER: LazyLock<String> =
    LazyLock::new(|| column_names::<TrajectoryRow>().join(","));

/// The header of `target.csv`: the columns of [`TargetRow`], comma-separated.
pub static TARGET_CSV_HEADER: LazyLock<String> =
    LazyLock::new(|| column_names::<TargetRow>().join(","));

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct OutputError {
    /// The file or directory.
    pub path: PathBuf,
    /// The OS error.
    pub source: std::io::Error,
}

/// Write `text` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, text: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |f| f.write_all(text))
}

/// [`write_atomic`] of what `write` writes, through a buffer.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let err = |source| OutputError {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = (|| {
        // A fresh file, never one that exists (nor a link planted under the temporary name).
        let _ = std::fs::remove_file(&tmp);
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        let mut f = std::io::BufWriter::new(f);
        write(&mut f)?;
        let f = f.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        // Leave no half-written temporary behind.
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(err)
}

/// Write every output of `run` into `dir` (created if needed).
pub fn write_run(dir: &Path, sc: &Scenario, run: &RunResult) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError {
        path: dir.to_path_buf(),
        source,
    })?;
    let json = serde_json::to_string_pretty(&run.summary).map_err(|e| OutputError {
        path: dir.join("summary.json"),
        source: std::io::Error::other(e),
    })?;
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    write_atomic_with(&dir.join("trajectory.csv"), |f| {
        let rows = run.samples.iter().map(TrajectoryRow::from);
        write_csv(f, column_names::<TrajectoryRow>(), rows)
    })?;
    write_atomic_with(&dir.join("target.csv"), |f| {
        let rows = run.target.iter().map(TargetRow::from);
        write_csv(f, column_names::<TargetRow>(), rows)
    })?;
    let toml = sc.try_to_toml().map_err(|e| OutputError {
        path: dir.join("scenario.toml"),
        source: std::io::Error::other(e.to_string()),
    })?;
    write_atomic(&dir.join("scenario.toml"), toml.as_bytes())?;
    Ok(())
}
