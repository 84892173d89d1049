//! A run's [`RunEphemeris`] from its recorded files: `scenario.toml` (the epoch `orbit.epoch`,
//! the truth model), `target.csv` (the target's ECI state, attitude and `R_OI` per MPC step)
//! and `trajectory.csv` (each servicer's LVLH state and attitude), read with the core's
//! run-file reader ([`rvdock::runfile`]). Nothing is re-propagated: the messages hold what the
//! simulator recorded.
//!
//! A run in memory goes through the same rows ([`RunEphemeris::from_run`]), so a run exported
//! as it finishes and the same run exported later from its directory give the same messages
//! up to the rounding of the files (`{:.6}` m and `{:.9}` m/s for the target's ECI state,
//! ten significant digits for the LVLH states).

use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion};
use rvdock::math::so3;
use rvdock::runfile::{RunFileError, RunFiles, TargetRow, TrajectoryRow};
use rvdock::scenario::{Scenario, ScenarioError, TruthKind};
use rvdock::sim::RunResult;

use crate::export::{RunEphemeris, ServicerSample, TargetSample};

/// Why a run's files do not give an ephemeris.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// `scenario.toml` cannot be read or is not valid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// `trajectory.csv` or `target.csv` cannot be read.
    #[error(transparent)]
    Rows(#[from] RunFileError),
    /// A row that the messages cannot be made from.
    #[error("{}: {}{reason}", path.display(), line.map_or(String::new(), |l| format!("line {l}: ")))]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line, when one row is at fault.
        line: Option<usize>,
        /// What is wrong.
        reason: String,
    },
}

/// The file line of data row `k` (after the header).
fn line(k: usize) -> Option<usize> {
    Some(k + 2)
}

fn unit(q: Quaternion<f64>) -> Option<UnitQuaternion<f64>> {
    let n = q.norm();
    (n.is_finite() && (n - 1.0).abs() <= 1e-6).then(|| UnitQuaternion::new_normalize(q))
}

impl RunEphemeris {
    /// The ephemeris of the rows `files` of a run of `sc`; `dir` names the files in errors.
    ///
    /// The epoch is `sc.epoch`; the LVLH frame rate has its J2 part when the truth is the
    /// nonlinear model with J2. Every target row must carry the ECI state (a `target.csv`
    /// from before those columns does not), and every servicer of `sc` one row per target
    /// row, at the same time ([`RunFiles::servicer_rows`]).
    pub fn from_rows(sc: &Scenario, files: &RunFiles, dir: &Path) -> Result<Self, RunError> {
        let tp = dir.join("target.csv");
        let bad = |path: &Path, line: Option<usize>, reason: String| RunError::Format {
            path: path.to_path_buf(),
            line,
            reason,
        };
        let mut target = Vec::with_capacity(files.target.len());
        for (k, r) in files.target.iter().enumerate() {
            let (position_eci_m, velocity_eci_mps) = r.eci_state().ok_or_else(|| {
                bad(
                    &tp,
                    line(k),
                    "no ECI state of the target (columns eci_x_m … eci_vz_mps): the run was \
                     written by an rvdock without them; run it again to export it"
                        .into(),
                )
            })?;
            let quat = |q: Quaternion<f64>, cols: &str| {
                unit(q).ok_or_else(|| {
                    bad(
                        &tp,
                        line(k),
                        format!(
                            "columns `{cols}` are not a unit quaternion (|q| = {})",
                            q.norm()
                        ),
                    )
                })
            };
            target.push(TargetSample {
                t_s: r.t_s,
                position_eci_m,
                velocity_eci_mps,
                q_body_to_eci: quat(Quaternion::new(r.qw, r.qx, r.qy, r.qz), "qw … qz")?,
                q_eci_to_lvlh: quat(
                    Quaternion::new(r.r_oi_qw, r.r_oi_qx, r.r_oi_qy, r.r_oi_qz),
                    "r_oi_qw … r_oi_qz",
                )?,
            });
        }
        let servicers = files
            .servicer_rows(sc.servicers.len(), dir)?
            .into_iter()
            .map(|rows| {
                rows.into_iter()
                    .map(|r| ServicerSample {
                        position_lvlh_m: r.position_m(),
                        velocity_lvlh_mps: r.velocity_mps(),
                        q_body_to_eci: UnitQuaternion::from_rotation_matrix(&so3::exp(
                            &r.rotation_vector_rad(),
                        )),
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            epoch: sc.epoch,
            j2: sc.sim.truth == TruthKind::Nonlinear && sc.j2,
            target,
            servicers,
        })
    }

    /// The ephemeris of a run of `sc` in memory, through the rows its files hold.
    pub fn from_run(sc: &Scenario, run: &RunResult) -> Result<Self, RunError> {
        let files = RunFiles {
            trajectory: run.samples.iter().map(TrajectoryRow::from).collect(),
            target: run.target.iter().map(TargetRow::from).collect(),
        };
        Self::from_rows(sc, &files, Path::new("<run in memory>"))
    }
}

/// The scenario and the ephemeris of the finished run in `dir` (`scenario.toml`,
/// `target.csv`, `trajectory.csv`).
pub fn read_run(dir: &Path) -> Result<(Scenario, RunEphemeris), RunError> {
    let sc = Scenario::from_file(&dir.join("scenario.toml"))?;
    let files = RunFiles::read(dir)?;
    let eph = RunEphemeris::from_rows(&sc, &files, dir)?;
    Ok((sc, eph))
}
