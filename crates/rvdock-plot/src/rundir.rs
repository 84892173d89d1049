//! What the viewer and the report pages read of a run ([`RunView`]): its scenario, its
//! summary and its recorded time series, either from a [`RunResult`] in memory or from a
//! finished run directory (`scenario.toml`, `summary.json`, `trajectory.csv`, `target.csv`).
//!
//! The CSV files are read by the core's run-file reader ([`rvdock::runfile::RunFiles`]), and
//! a run in memory goes through the same rows ([`TrajectoryRow`], [`TargetRow`] of its
//! samples), so both give the pages one form. On top of the reader's checks (columns by
//! header name, every cell parses, errors naming the file, the line and the column), the rows
//! must make one time grid ([`RunFiles::servicer_rows`]: every servicer id of the scenario,
//! one sample per target sample at the same time), at increasing times, with unit
//! quaternions.
//!
//! Frames: positions are LVLH (x radial, y along-track, z orbit normal); attitudes are
//! body → ECI (rotation vectors in `trajectory.csv`, quaternions `qw … qz` in `target.csv`);
//! `target.csv` carries `R_OI` (ECI → LVLH) as `r_oi_qw … r_oi_qz`, so that a body's
//! attitude in LVLH is `R_OI · R`.

use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rvdock::runfile::{servicer_rows_of, RunFileError, RunFiles, TargetRow, TrajectoryRow};
use rvdock::scenario::Scenario;
use rvdock::sim::RunResult;
use serde::{Deserialize, Deserializer};

/// Why a run could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// A file could not be read.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// A file's content is not what a run writes.
    #[error("{}: {reason}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line and column where there is one.
        reason: String,
    },
    /// `trajectory.csv` or `target.csv` cannot be read (missing, a missing column, a cell
    /// that does not parse).
    #[error(transparent)]
    Rows(#[from] RunFileError),
    /// `scenario.toml` is not a valid scenario.
    #[error(transparent)]
    Scenario(#[from] rvdock::scenario::ScenarioError),
}

/// A finite-or-NaN number of `summary.json`: `null` (how the run writes NaN and ±∞) reads as
/// NaN.
fn num<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn nums<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
}

/// Violation counts (`summary.json` → `violations`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct ViolationCounts {
    pub force: u64,
    pub torque: u64,
    pub velocity: u64,
    pub angular_velocity: u64,
    pub target: u64,
    pub servicer: u64,
    pub obstacle: u64,
}

impl ViolationCounts {
    /// `(name, count)` in the order of `summary.json`.
    pub fn named(&self) -> [(&'static str, u64); 7] {
        [
            ("force", self.force),
            ("torque", self.torque),
            ("velocity", self.velocity),
            ("angular_velocity", self.angular_velocity),
            ("target", self.target),
            ("servicer", self.servicer),
            ("obstacle", self.obstacle),
        ]
    }

    /// Sum of all counts.
    pub fn total(&self) -> u64 {
        self.named().iter().map(|(_, n)| n).sum()
    }
}

/// One servicer of `summary.json` (units as there: m, m/s, rad, rad/s, N, N m, s).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct ServicerFigures {
    pub id: usize,
    pub docked: bool,
    pub t_pos_conv_s: Option<f64>,
    pub t_vel_conv_s: Option<f64>,
    pub t_att_conv_s: Option<f64>,
    pub t_angvel_conv_s: Option<f64>,
    #[serde(deserialize_with = "num")]
    pub final_pos_err_m: f64,
    #[serde(deserialize_with = "num")]
    pub final_vel_err_mps: f64,
    #[serde(deserialize_with = "num")]
    pub final_att_err_rad: f64,
    #[serde(deserialize_with = "num")]
    pub final_angvel_err_radps: f64,
    #[serde(deserialize_with = "num")]
    pub delta_v_mps: f64,
    #[serde(deserialize_with = "num")]
    pub max_abs_force_n: f64,
    #[serde(deserialize_with = "num")]
    pub max_abs_torque_nm: f64,
    #[serde(deserialize_with = "num")]
    pub max_abs_velocity_mps: f64,
    #[serde(deserialize_with = "num")]
    pub max_abs_angular_velocity_radps: f64,
    pub violations: ViolationCounts,
}

impl ServicerFigures {
    /// Docking time: the latest of the four convergence times, when docked (s).
    pub fn t_dock_s(&self) -> Option<f64> {
        if !self.docked {
            return None;
        }
        [
            self.t_pos_conv_s,
            self.t_vel_conv_s,
            self.t_att_conv_s,
            self.t_angvel_conv_s,
        ]
        .into_iter()
        .try_fold(f64::NEG_INFINITY, |a, t| t.map(|t| a.max(t)))
    }
}

/// The closest approach of one pair (`summary.json` → `servicer_pairs`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct PairFigures {
    pub ids: [usize; 2],
    #[serde(deserialize_with = "num")]
    pub min_separation_m: f64,
    #[serde(deserialize_with = "num")]
    pub t_s: f64,
    pub violations: u64,
}

/// One fault event (`summary.json` → `faults.events`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct FaultEventView {
    #[serde(deserialize_with = "num")]
    pub t_s: f64,
    pub servicer: usize,
    pub kind: String,
    pub detail: String,
}

/// `summary.json` → `faults` (the parts the pages show).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct FaultFigures {
    pub injected: bool,
    pub events: Vec<FaultEventView>,
    pub events_dropped: u64,
    pub actuator_clipped_steps: u64,
    pub nonfinite_commands_blocked: u64,
    pub drift_detections: u64,
}

/// `summary.json` → `mpc`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct MpcFigures {
    pub solves: u64,
    pub failures: u64,
    pub backend_failures: u64,
    pub reference_solves: u64,
    pub fallback_shifted: u64,
    pub fallback_zero: u64,
    #[serde(deserialize_with = "num")]
    pub solve_us_median: f64,
    #[serde(deserialize_with = "num")]
    pub solve_us_p99: f64,
    #[serde(deserialize_with = "num")]
    pub solve_us_max: f64,
    #[serde(deserialize_with = "num")]
    pub iterations_median: f64,
    pub soft_slack_events: u64,
    #[serde(deserialize_with = "num")]
    pub max_slack: f64,
    pub solver: String,
}

/// The parts of `summary.json` the pages show (the file's schema: [`rvdock::sim::Summary`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct SummaryFigures {
    pub scenario: String,
    pub truth: String,
    pub docked_all: bool,
    #[serde(deserialize_with = "num")]
    pub wall_s: f64,
    pub servicers: Vec<ServicerFigures>,
    pub min_servicer_separation_m: Option<f64>,
    #[serde(deserialize_with = "nums")]
    pub min_obstacle_clearance_m: Vec<f64>,
    #[serde(deserialize_with = "num")]
    pub min_target_clearance_m: f64,
    pub violations: ViolationCounts,
    pub saturated_steps: u64,
    pub mpc: MpcFigures,
    pub servicer_pairs: Vec<PairFigures>,
    pub faults: FaultFigures,
}

impl SummaryFigures {
    /// The figures of an in-memory summary, through its own JSON form (so that a run in
    /// memory and the same run read from disk go through one reader).
    pub fn from_summary(s: &rvdock::sim::Summary) -> Result<Self, String> {
        let v = serde_json::to_value(s).map_err(|e| e.to_string())?;
        serde_json::from_value(v).map_err(|e| e.to_string())
    }
}

/// One servicer's recorded time series, one sample per MPC step (see the module docs for the
/// frames).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ServicerSeries {
    /// 1-based id.
    pub id: usize,
    /// `r` (m, LVLH).
    pub position_m: Vec<[f64; 3]>,
    /// `ṙ` (m/s, LVLH).
    pub velocity_mps: Vec<[f64; 3]>,
    /// Rotation vector of body → ECI (rad).
    pub rotation_vector_rad: Vec<[f64; 3]>,
    /// `ω` (rad/s, body).
    pub angular_velocity_radps: Vec<[f64; 3]>,
    /// Applied body force (N).
    pub force_n: Vec<[f64; 3]>,
    /// Applied body torque (N m).
    pub torque_nm: Vec<[f64; 3]>,
    /// `‖r − r_d‖`, the distance to the docking reference (the port) (m).
    pub pos_err_m: Vec<f64>,
    /// `r_hold` (m).
    pub holding_radius_m: Vec<f64>,
    /// MPC outcome.
    pub mpc_status: Vec<String>,
    /// Navigation guard status.
    pub nav_status: Vec<String>,
    /// Fault acting on the servicer.
    pub fault: Vec<String>,
}

impl ServicerSeries {
    /// An empty series of servicer `id` with room for `n` samples.
    fn with_capacity(id: usize, n: usize) -> Self {
        Self {
            id,
            position_m: Vec::with_capacity(n),
            velocity_mps: Vec::with_capacity(n),
            rotation_vector_rad: Vec::with_capacity(n),
            angular_velocity_radps: Vec::with_capacity(n),
            force_n: Vec::with_capacity(n),
            torque_nm: Vec::with_capacity(n),
            pos_err_m: Vec::with_capacity(n),
            holding_radius_m: Vec::with_capacity(n),
            mpc_status: Vec::with_capacity(n),
            nav_status: Vec::with_capacity(n),
            fault: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, r: &TrajectoryRow) {
        let v3 = |v: Vector3<f64>| [v.x, v.y, v.z];
        self.position_m.push(v3(r.position_m()));
        self.velocity_mps.push(v3(r.velocity_mps()));
        self.rotation_vector_rad.push(v3(r.rotation_vector_rad()));
        self.angular_velocity_radps
            .push(v3(r.angular_velocity_radps()));
        self.force_n.push(v3(r.force_n()));
        self.torque_nm.push(v3(r.torque_nm()));
        self.pos_err_m.push(r.pos_err_m);
        self.holding_radius_m.push(r.holding_radius_m);
        self.mpc_status.push(r.mpc_status.to_string());
        self.nav_status.push(r.nav_status.to_string());
        self.fault.push(r.fault.to_string());
    }
}

/// A run's time series on its MPC grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample times (s), shared by the target and every servicer.
    pub t_s: Vec<f64>,
    /// Target attitude `R_d`, body → ECI.
    pub target_attitude: Vec<UnitQuaternion<f64>>,
    /// `R_OI` (ECI → LVLH).
    pub r_oi: Vec<UnitQuaternion<f64>>,
    /// Per servicer, in id order.
    pub servicers: Vec<ServicerSeries>,
}

/// A run as the pages read it: scenario, summary figures and time series.
#[derive(Debug, Clone)]
pub struct RunView {
    /// The run's scenario.
    pub scenario: Scenario,
    /// Its summary.
    pub summary: SummaryFigures,
    /// Its time series.
    pub recording: Recording,
}

impl RunView {
    /// A run in memory, through the rows its files would hold.
    pub fn from_run(sc: &Scenario, run: &RunResult) -> Result<Self, RunDirError> {
        let summary =
            SummaryFigures::from_summary(&run.summary).map_err(|reason| RunDirError::Format {
                path: PathBuf::from("<summary in memory>"),
                reason,
            })?;
        // The trajectory's rows one at a time, not as a table (a paper run's is 1.2 MB).
        let target: Vec<TargetRow> = run.target.iter().map(TargetRow::from).collect();
        let recording = Recording::from_parts(
            &target,
            run.samples.iter().map(TrajectoryRow::from),
            sc.servicers.len(),
            Path::new("<run in memory>"),
        )?;
        Ok(Self {
            scenario: sc.clone(),
            summary,
            recording,
        })
    }
}

/// The first `k` with `v[k]` not above `v[k − 1]` (NaN included), if any.
pub(crate) fn first_not_increasing(v: &[f64]) -> Option<usize> {
    (1..v.len()).find(|&k| v[k].partial_cmp(&v[k - 1]) != Some(std::cmp::Ordering::Greater))
}

/// The file line of data row `k` (after the header).
fn line(k: usize) -> usize {
    k + 2
}

/// A unit quaternion, or why not.
fn unit_quaternion(q: Quaternion<f64>) -> Result<UnitQuaternion<f64>, String> {
    let n = q.norm();
    if !n.is_finite() || (n - 1.0).abs() > 1e-6 {
        return Err(format!("|q| = {n}, not a unit quaternion"));
    }
    Ok(UnitQuaternion::new_normalize(q))
}

impl Recording {
    /// The time series of `files`' rows for a run of `servicers` servicers; `dir` names the
    /// files in errors.
    pub fn from_rows(files: &RunFiles, servicers: usize, dir: &Path) -> Result<Self, RunDirError> {
        Self::from_parts(&files.target, &files.trajectory, servicers, dir)
    }

    /// [`Recording::from_rows`] of `target.csv`'s rows and `trajectory.csv`'s, the latter
    /// taken one at a time in file order.
    pub fn from_parts<R: std::borrow::Borrow<TrajectoryRow>>(
        target: &[TargetRow],
        trajectory: impl IntoIterator<Item = R>,
        servicers: usize,
        dir: &Path,
    ) -> Result<Self, RunDirError> {
        let tp = dir.join("target.csv");
        let bad = |path: &Path, reason: String| RunDirError::Format {
            path: path.to_path_buf(),
            reason,
        };
        if target.is_empty() {
            return Err(bad(&tp, "the file has a header but no data rows".into()));
        }
        let mut t_s = Vec::with_capacity(target.len());
        let mut target_attitude = Vec::with_capacity(target.len());
        let mut r_oi = Vec::with_capacity(target.len());
        for (k, r) in target.iter().enumerate() {
            let at = |cols: &str, e: String| {
                bad(&tp, format!("line {}, columns `{cols}`: {e}", line(k)))
            };
            t_s.push(r.t_s);
            target_attitude.push(
                unit_quaternion(Quaternion::new(r.qw, r.qx, r.qy, r.qz))
                    .map_err(|e| at("qw … qz", e))?,
            );
            r_oi.push(
                unit_quaternion(Quaternion::new(r.r_oi_qw, r.r_oi_qx, r.r_oi_qy, r.r_oi_qz))
                    .map_err(|e| at("r_oi_qw … r_oi_qz", e))?,
            );
        }
        if let Some(k) = first_not_increasing(&t_s) {
            return Err(bad(
                &tp,
                format!(
                    "line {}: sample times are not increasing: t = {} s after {} s",
                    line(k),
                    t_s[k],
                    t_s[k - 1]
                ),
            ));
        }
        let mut series: Vec<ServicerSeries> = (0..servicers)
            .map(|i| ServicerSeries::with_capacity(i + 1, target.len()))
            .collect();
        servicer_rows_of(trajectory, target, servicers, dir, |i, r| {
            series[i].push(std::borrow::Borrow::borrow(&r))
        })?;
        Ok(Self {
            t_s,
            target_attitude,
            r_oi,
            servicers: series,
        })
    }
}

fn read_text(path: &Path) -> Result<String, RunDirError> {
    std::fs::read_to_string(path).map_err(|e| RunDirError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Read the run in `dir`: `scenario.toml`, `summary.json`, `trajectory.csv`, `target.csv`.
pub fn read_run_dir(dir: &Path) -> Result<RunView, RunDirError> {
    let scenario = Scenario::from_file(&dir.join("scenario.toml"))?;
    let sp = dir.join("summary.json");
    let summary: SummaryFigures =
        serde_json::from_str(&read_text(&sp)?).map_err(|e| RunDirError::Format {
            path: sp.clone(),
            reason: e.to_string(),
        })?;
    let ns = scenario.servicers.len();
    if summary.servicers.len() != ns {
        return Err(RunDirError::Format {
            path: sp,
            reason: format!(
                "{} servicers, scenario.toml has {ns}",
                summary.servicers.len()
            ),
        });
    }
    let files = RunFiles::read(dir)?;
    let recording = Recording::from_rows(&files, ns, dir)?;
    Ok(RunView {
        scenario,
        summary,
        recording,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viewer::tests::{short_paper, temp_dir};

    fn written_run(name: &str) -> PathBuf {
        let sc = short_paper(1.0);
        let run = rvdock::sim::run(&sc).unwrap();
        let dir = temp_dir(name);
        rvdock::sim::write_run(&dir, &sc, &run).unwrap();
        dir
    }

    fn edit(path: &Path, f: impl Fn(&str) -> String) {
        let text = std::fs::read_to_string(path).unwrap();
        std::fs::write(path, f(&text)).unwrap();
    }

    #[test]
    fn reads_back_what_the_run_wrote() {
        let dir = written_run("rundir-ok");
        let r = read_run_dir(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(r.recording.t_s.len(), 11);
        assert_eq!(r.recording.servicers.len(), 3);
        assert_eq!(r.recording.r_oi.len(), 11);
        assert_eq!(r.summary.servicers.len(), 3);
        assert_eq!(r.summary.scenario, "paper");
    }

    #[test]
    fn a_bad_cell_is_named_by_file_line_and_column() {
        let dir = written_run("rundir-cell");
        let p = dir.join("trajectory.csv");
        // Line 3 is the second data row; its third cell is x_m.
        edit(&p, |t| {
            let mut lines: Vec<String> = t.lines().map(str::to_owned).collect();
            let mut cells: Vec<&str> = lines[2].split(',').collect();
            cells[2] = "abc";
            lines[2] = cells.join(",");
            lines.join("\n")
        });
        let e = read_run_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("trajectory.csv")
                && e.contains("line 3")
                && e.contains("`x_m`")
                && e.contains("abc"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_columns_ids_and_samples_are_errors() {
        let dir = written_run("rundir-bad");
        let p = dir.join("target.csv");
        let original = std::fs::read_to_string(&p).unwrap();
        edit(&p, |t| t.replacen("qw,", "q_w,", 1));
        let e = read_run_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("target.csv") && e.contains("missing column `qw`"),
            "{e}"
        );

        // R_OI is required: the pages draw attitudes in LVLH.
        std::fs::write(&p, &original).unwrap();
        edit(&p, |t| t.replacen("r_oi_qx", "r_oi_q1", 1));
        let e = read_run_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("target.csv") && e.contains("missing column `r_oi_qx`"),
            "{e}"
        );

        // A quaternion that is not a unit one, named by line and columns.
        std::fs::write(&p, &original).unwrap();
        edit(&p, |t| {
            let mut lines: Vec<String> = t.lines().map(str::to_owned).collect();
            let header: Vec<&str> = lines[0].split(',').collect();
            let qw = header.iter().position(|h| *h == "qw").unwrap();
            let mut cells: Vec<String> = lines[3].split(',').map(str::to_owned).collect();
            cells[qw] = "2.0".into();
            lines[3] = cells.join(",");
            lines.join("\n")
        });
        let e = read_run_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("target.csv")
                && e.contains("line 4, columns `qw … qz`")
                && e.contains("not a unit quaternion"),
            "{e}"
        );

        // One target sample fewer than the servicers have.
        let short: String = original
            .lines()
            .take(original.lines().count() - 1)
            .map(|l| format!("{l}\n"))
            .collect();
        std::fs::write(&p, short).unwrap();
        let e = read_run_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("trajectory.csv") && e.contains("more samples than target.csv"),
            "{e}"
        );
        std::fs::write(&p, &original).unwrap();

        let tp = dir.join("trajectory.csv");
        edit(&tp, |t| {
            let mut lines: Vec<String> = t.lines().map(str::to_owned).collect();
            lines[1] = lines[1].replacen(",1,", ",7,", 1);
            lines.join("\n")
        });
        let e = read_run_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("`7` is not a servicer id"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_broken_summary_names_the_file() {
        let dir = written_run("rundir-summary");
        edit(&dir.join("summary.json"), |t| {
            t.replacen("\"docked_all\"", "\"docked_everything\"", 1)
        });
        let e = read_run_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("summary.json") && e.contains("docked_all"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
