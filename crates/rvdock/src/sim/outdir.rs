//! The output directory of a run: never silently mixed with an earlier run, never written
//! outside.
//!
//! [`prepare_output_dir`] decides before a run starts whether its outputs may go to `dir`:
//!
//! - a directory that does not exist is created, an empty one is used;
//! - a non-empty directory is refused unless `force` is given;
//! - with `force`, a directory that holds an earlier rvdock run (one of [`RUN_FILES`]) has those
//!   files, and any temporary file a crashed writer left, removed; files of other origin are
//!   left alone and listed, so that the caller can warn;
//! - with `force`, a non-empty directory that holds no rvdock output is still refused: `--out
//!   ~ --force` must not clobber a home directory;
//! - a path that exists and is not a directory is refused.
//!
//! Only `dir` itself is touched, never a parent or a subdirectory, and the writer
//! ([`super::write_run`]) writes only `dir.join(name)` for the names in [`RUN_FILES`], each
//! through a temporary file in `dir` renamed into place.

use std::path::{Path, PathBuf};

use super::OutputError;

/// Every file a run writes into its directory.
pub const RUN_FILES: &[&str] = &[
    "summary.json",
    "trajectory.csv",
    "target.csv",
    "scenario.toml",
    "animation.gif",
    "dispersion.json",
];

/// The directory a run may write into `dir` (the figures), holding only `.png` and `.svg`
/// files of its own.
pub const RUN_DIRS: &[&str] = &["figures"];

/// Why a directory cannot take a run's outputs.
#[derive(Debug, thiserror::Error)]
pub enum OutputDirError {
    /// The path exists and is not a directory.
    #[error("{0}: exists and is not a directory")]
    NotADirectory(PathBuf),
    /// The directory holds files and `force` was not given.
    #[error("{0}: the output directory exists and is not empty; pass --force to replace the run in it, or choose another --out")]
    NotEmpty(PathBuf),
    /// The directory holds files, none of them an rvdock output.
    #[error("{0}: the directory is not empty and holds no rvdock run (no {files}); refusing to write into it even with --force", files = RUN_FILES.join(", "))]
    Foreign(PathBuf),
    /// An OS error.
    #[error(transparent)]
    Io(#[from] OutputError),
}

/// Make `dir` ready for a run (see the module docs). Returns the entries of `dir` that are not
/// rvdock's and were left in place.
pub fn prepare_output_dir(dir: &Path, force: bool) -> Result<Vec<PathBuf>, OutputDirError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError { path, source }
    };
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
            return Ok(Vec::new());
        }
        Err(e) => return Err(io(dir)(e).into()),
        Ok(m) if !m.is_dir() && !std::fs::metadata(dir).is_ok_and(|m| m.is_dir()) => {
            return Err(OutputDirError::NotADirectory(dir.to_path_buf()));
        }
        Ok(_) => {}
    }
    let mut ours = Vec::new();
    let mut foreign = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let entry = entry.map_err(io(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_tmp = name.starts_with('.')
            && RUN_FILES
                .iter()
                .any(|f| name.starts_with(&format!(".{f}.tmp-")));
        if RUN_FILES.contains(&name.as_str()) || RUN_DIRS.contains(&name.as_str()) || is_tmp {
            ours.push(entry.path());
        } else {
            foreign.push(entry.path());
        }
    }
    if ours.is_empty() && foreign.is_empty() {
        return Ok(Vec::new());
    }
    if !force {
        return Err(OutputDirError::NotEmpty(dir.to_path_buf()));
    }
    if ours.iter().all(|p| {
        p.file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'))
    }) {
        return Err(OutputDirError::Foreign(dir.to_path_buf()));
    }
    for p in &ours {
        // Only regular files (or links) of ours; a directory of that name is left and reported.
        match std::fs::symlink_metadata(p) {
            Ok(m) if m.is_dir() => {
                // A figures directory: remove its images; anything else in it stays, and so
                // does the directory, reported as foreign.
                let is_run_dir = p
                    .file_name()
                    .is_some_and(|n| RUN_DIRS.contains(&n.to_string_lossy().as_ref()));
                if !is_run_dir {
                    foreign.push(p.clone());
                    continue;
                }
                let mut kept = false;
                for e in std::fs::read_dir(p).map_err(io(p))? {
                    let q = e.map_err(io(p))?.path();
                    let image = q.extension().is_some_and(|x| x == "png" || x == "svg")
                        && std::fs::symlink_metadata(&q).is_ok_and(|m| m.is_file());
                    if image {
                        std::fs::remove_file(&q).map_err(io(&q))?;
                    } else {
                        kept = true;
                    }
                }
                if kept {
                    foreign.push(p.clone());
                } else {
                    std::fs::remove_dir(p).map_err(io(p))?;
                }
            }
            _ => std::fs::remove_file(p).map_err(io(p))?,
        }
    }
    foreign.sort();
    Ok(foreign)
}
