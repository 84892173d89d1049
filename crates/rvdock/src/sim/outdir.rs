//! The output directory of a run or a campaign: never silently mixed with earlier outputs,
//! never written outside.
//!
//! [`prepare_output_dir`] decides before a run starts whether its outputs may go to `dir`
//! ([`prepare_output_dir_for`] does the same for any set of output names, e.g. a Monte Carlo
//! campaign's):
//!
//! - a directory that does not exist is created, an empty one is used;
//! - a non-empty directory is refused unless `force` is given;
//! - with `force`, a directory that holds earlier outputs (one of the output names, by
//!   default [`RUN_FILES`]) has those files, and any temporary file a crashed writer left,
//!   removed; files of other origin are left alone and listed, so that the caller can warn;
//! - with `force`, a non-empty directory that holds no rvdock output is still refused: `--out
//!   ~ --force` must not clobber a home directory;
//! - a path that exists and is not a directory is refused.
//!
//! Only `dir` itself is touched, never a parent or a subdirectory other than the output
//! subdirectories ([`RUN_DIRS`]: in them only files with an extension of
//! [`RUN_DIR_EXTENSIONS`] are removed), and the writers write only `dir.join(name)` for the
//! names in [`RUN_FILES`] and files inside [`RUN_DIRS`], each through a temporary file in the
//! same directory renamed into place.
//!
//! Every error names the path and what was being done to it (creating, reading or clearing
//! the directory), so that `--out /no/such/place` says more than the OS error alone.

use std::path::{Path, PathBuf};

/// Every file a run writes into its directory: the data ([`super::write_run`]), and what the
/// command-line tool adds (the animation, the pages, the draws of a dispersed run).
pub const RUN_FILES: &[&str] = &[
    "summary.json",
    "trajectory.csv",
    "target.csv",
    "scenario.toml",
    "animation.gif",
    "dispersion.json",
    "viewer.html",
    "report.html",
];

/// The subdirectories a run may write into `dir`: `figures` (`.png`, `.svg`) and `ccsds`
/// (the CCSDS messages, `.oem`, `.aem`).
pub const RUN_DIRS: &[&str] = &["figures", "ccsds"];

/// The extensions of the files rvdock writes in [`RUN_DIRS`]; `force` removes those only.
pub const RUN_DIR_EXTENSIONS: &[&str] = &["png", "svg", "oem", "aem"];

/// What was being done to the output directory when the OS refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirOp {
    /// Creating the directory (and its parents).
    Create,
    /// Looking at what the path is.
    Inspect,
    /// Listing the directory.
    Read,
    /// Removing an earlier output (`force`).
    Remove,
}

impl std::fmt::Display for DirOp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Create => "cannot create the output directory",
            Self::Inspect => "cannot inspect the output directory",
            Self::Read => "cannot list the output directory",
            Self::Remove => "cannot remove the earlier output",
        })
    }
}

/// Why a directory cannot take a run's outputs.
#[derive(Debug, thiserror::Error)]
pub enum OutputDirError {
    /// The path exists and is not a directory.
    #[error("{}: exists and is not a directory; choose another --out", .0.display())]
    NotADirectory(PathBuf),
    /// The directory holds files and `force` was not given.
    #[error("{}: the output directory exists and is not empty; pass --force to replace the earlier outputs in it, or choose another --out", .0.display())]
    NotEmpty(PathBuf),
    /// The directory holds files, none of them an rvdock output.
    #[error("{}: the directory is not empty and holds no rvdock output (none of {files}); refusing to write into it even with --force", .path.display(), files = .names.join(", "))]
    Foreign {
        /// The directory.
        path: PathBuf,
        /// The output names looked for.
        names: Vec<String>,
    },
    /// An OS error while `op` on `path`.
    #[error("{op} {}: {source}", .path.display())]
    Io {
        /// What was being done.
        op: DirOp,
        /// The directory or file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Make `dir` ready for a run (see the module docs): [`prepare_output_dir_for`] with
/// [`RUN_FILES`] and [`RUN_DIRS`]. Returns the entries of `dir` that are not rvdock's and were
/// left in place.
pub fn prepare_output_dir(dir: &Path, force: bool) -> Result<Vec<PathBuf>, OutputDirError> {
    prepare_output_dir_for(dir, force, RUN_FILES, RUN_DIRS)
}

/// Make `dir` ready for outputs named `files` (regular files) and `dirs` (subdirectories of
/// files with an extension of [`RUN_DIR_EXTENSIONS`]); see the module docs. Returns the entries of `dir` that are not
/// rvdock's and were left in place.
pub fn prepare_output_dir_for(
    dir: &Path,
    force: bool,
    files: &[&str],
    dirs: &[&str],
) -> Result<Vec<PathBuf>, OutputDirError> {
    let io = |op: DirOp, path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputDirError::Io { op, path, source }
    };
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(dir).map_err(io(DirOp::Create, dir))?;
            return Ok(Vec::new());
        }
        Err(e) => return Err(io(DirOp::Inspect, dir)(e)),
        Ok(m) if !m.is_dir() && !std::fs::metadata(dir).is_ok_and(|m| m.is_dir()) => {
            return Err(OutputDirError::NotADirectory(dir.to_path_buf()));
        }
        Ok(_) => {}
    }
    let mut ours = Vec::new();
    let mut foreign = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(DirOp::Read, dir))? {
        let entry = entry.map_err(io(DirOp::Read, dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_tmp = name.starts_with('.')
            && files
                .iter()
                .any(|f| name.starts_with(&format!(".{f}.tmp-")));
        if files.contains(&name.as_str()) || dirs.contains(&name.as_str()) || is_tmp {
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
        return Err(OutputDirError::Foreign {
            path: dir.to_path_buf(),
            names: files.iter().map(|f| f.to_string()).collect(),
        });
    }
    for p in &ours {
        // Only regular files (or links) of ours; a directory of that name is left and reported.
        match std::fs::symlink_metadata(p) {
            Ok(m) if m.is_dir() => {
                // A figures or messages directory: remove its files of ours (and temporaries
                // a crashed writer left); anything else in it stays, and so does the
                // directory, reported as foreign.
                let is_run_dir = p
                    .file_name()
                    .is_some_and(|n| dirs.contains(&n.to_string_lossy().as_ref()));
                if !is_run_dir {
                    foreign.push(p.clone());
                    continue;
                }
                let mut kept = false;
                for e in std::fs::read_dir(p).map_err(io(DirOp::Read, p))? {
                    let q = e.map_err(io(DirOp::Read, p))?.path();
                    let ours = is_subdir_output(&q)
                        && std::fs::symlink_metadata(&q).is_ok_and(|m| m.is_file());
                    if ours {
                        std::fs::remove_file(&q).map_err(io(DirOp::Remove, &q))?;
                    } else {
                        kept = true;
                    }
                }
                if kept {
                    foreign.push(p.clone());
                } else {
                    std::fs::remove_dir(p).map_err(io(DirOp::Remove, p))?;
                }
            }
            _ => std::fs::remove_file(p).map_err(io(DirOp::Remove, p))?,
        }
    }
    foreign.sort();
    Ok(foreign)
}

/// A file of ours in an output subdirectory: `NAME.EXT`, or the temporary `.NAME.EXT.tmp-PID`
/// of its writer, with `EXT` in [`RUN_DIR_EXTENSIONS`].
fn is_subdir_output(p: &Path) -> bool {
    let Some(name) = p.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return false;
    };
    let name = match name.strip_prefix('.') {
        Some(rest) => match rest.rsplit_once(".tmp-") {
            Some((file, pid)) if !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) => {
                file.to_owned()
            }
            _ => return false,
        },
        None => name,
    };
    Path::new(&name)
        .extension()
        .is_some_and(|x| RUN_DIR_EXTENSIONS.iter().any(|e| x == *e))
}
