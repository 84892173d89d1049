//! What the viewer and the report pages read of a run: its scenario, its summary and its
//! recorded time series, either from a [`RunResult`] in memory or from a finished run
//! directory (`trajectory.csv`, `target.csv`, `summary.json`, `scenario.toml`).
//!
//! [`read_run_dir`] is a deliberately small reader of those files, the one place that parses
//! them here: a shared run-file reader in the core library can replace its body without
//! touching the pages. Columns are found by header name (extra columns are ignored); every
//! number must parse; a bad cell is an error naming the file, the line and the column.
//!
//! Frames: positions are LVLH (x radial, y along-track, z orbit normal); attitudes are
//! body → ECI (rotation vectors in `trajectory.csv`, quaternions `qw … qz` in `target.csv`);
//! `target.csv` carries `R_OI` (ECI → LVLH) as `r_oi_qw … r_oi_qz`, so that a body's
//! attitude in LVLH is `R_OI · R`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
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

/// A run's time series on its MPC grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample times (s), shared by the target and every servicer.
    pub t_s: Vec<f64>,
    /// Target attitude `R_d`, body → ECI.
    pub target_attitude: Vec<UnitQuaternion<f64>>,
    /// `R_OI` (ECI → LVLH), when the run recorded it.
    pub r_oi: Option<Vec<UnitQuaternion<f64>>>,
    /// Per servicer, in id order.
    pub servicers: Vec<ServicerSeries>,
}

/// A run: scenario, summary figures and time series.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// The run's scenario.
    pub scenario: Scenario,
    /// Its summary.
    pub summary: SummaryFigures,
    /// Its time series.
    pub recording: Recording,
}

fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl RunFiles {
    /// A run in memory.
    pub fn from_run(sc: &Scenario, run: &RunResult) -> Result<Self, RunDirError> {
        let summary =
            SummaryFigures::from_summary(&run.summary).map_err(|reason| RunDirError::Format {
                path: PathBuf::from("<summary in memory>"),
                reason,
            })?;
        let ns = sc.servicers.len();
        let mut servicers: Vec<ServicerSeries> = (1..=ns)
            .map(|id| ServicerSeries {
                id,
                ..Default::default()
            })
            .collect();
        for s in &run.samples {
            let Some(c) = servicers.get_mut(s.id.wrapping_sub(1)) else {
                return Err(RunDirError::Format {
                    path: PathBuf::from("<run in memory>"),
                    reason: format!("sample of servicer {} in a run of {ns}", s.id),
                });
            };
            c.position_m.push(v3(&s.position_m));
            c.velocity_mps.push(v3(&s.velocity_mps));
            c.rotation_vector_rad.push(v3(&s.rotation_vector_rad));
            c.angular_velocity_radps.push(v3(&s.angular_velocity_radps));
            c.force_n.push(v3(&s.force_n));
            c.torque_nm.push(v3(&s.torque_nm));
            c.pos_err_m.push(s.pos_err_m);
            c.holding_radius_m.push(s.holding_radius_m);
            c.mpc_status.push(s.mpc_status.as_str().to_owned());
            c.nav_status.push(s.nav_status.as_str().to_owned());
            c.fault.push(s.fault.as_str().to_owned());
        }
        let recording = Recording {
            t_s: run.target.iter().map(|t| t.t_s).collect(),
            target_attitude: run.target.iter().map(|t| t.quaternion).collect(),
            r_oi: Some(run.target.iter().map(|t| t.r_oi).collect()),
            servicers,
        };
        check_grid(&recording, Path::new("<run in memory>"))?;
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

/// Every servicer has one sample per target sample, at strictly increasing times.
fn check_grid(rec: &Recording, path: &Path) -> Result<(), RunDirError> {
    let bad = |reason: String| RunDirError::Format {
        path: path.to_path_buf(),
        reason,
    };
    if rec.t_s.is_empty() {
        return Err(bad("no samples".into()));
    }
    if let Some(k) = first_not_increasing(&rec.t_s) {
        return Err(bad(format!(
            "sample times are not increasing: t = {} s after {} s",
            rec.t_s[k],
            rec.t_s[k - 1]
        )));
    }
    for s in &rec.servicers {
        if s.position_m.len() != rec.t_s.len() {
            return Err(bad(format!(
                "servicer {} has {} samples, the target {}",
                s.id,
                s.position_m.len(),
                rec.t_s.len()
            )));
        }
    }
    Ok(())
}

fn read_text(path: &Path) -> Result<String, RunDirError> {
    std::fs::read_to_string(path).map_err(|e| RunDirError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// A comma-separated file with one header row (no quoting, as the run writes it).
struct Csv<'a> {
    path: &'a Path,
    header: Vec<&'a str>,
    /// (1-based line, cells)
    rows: Vec<(usize, Vec<&'a str>)>,
}

impl<'a> Csv<'a> {
    fn parse(path: &'a Path, text: &'a str) -> Result<Self, RunDirError> {
        let bad = |reason: String| RunDirError::Format {
            path: path.to_path_buf(),
            reason,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, head) = lines
            .next()
            .ok_or_else(|| bad("the file is empty (no header row)".into()))?;
        let header: Vec<&str> = head.split(',').map(str::trim).collect();
        let mut rows = Vec::new();
        for (line, l) in lines {
            let cells: Vec<&str> = l.split(',').map(str::trim).collect();
            if cells.len() != header.len() {
                return Err(bad(format!(
                    "line {line} has {} cells, the header has {}",
                    cells.len(),
                    header.len()
                )));
            }
            rows.push((line, cells));
        }
        if rows.is_empty() {
            return Err(bad("the file has a header but no data rows".into()));
        }
        Ok(Self { path, header, rows })
    }

    fn col(&self, name: &str) -> Result<usize, RunDirError> {
        self.header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| RunDirError::Format {
                path: self.path.to_path_buf(),
                reason: format!("missing column `{name}`"),
            })
    }

    fn has(&self, name: &str) -> bool {
        self.header.contains(&name)
    }

    /// Cell `c` of row `r` as a number (`NaN`, `inf` accepted: the run may write them).
    fn num(&self, r: usize, c: usize) -> Result<f64, RunDirError> {
        let (line, cells) = &self.rows[r];
        cells[c].parse::<f64>().map_err(|_| RunDirError::Format {
            path: self.path.to_path_buf(),
            reason: format!(
                "line {line}, column `{}`: `{}` is not a number",
                self.header[c], cells[c]
            ),
        })
    }

    fn nums<const N: usize>(&self, r: usize, cols: &[usize; N]) -> Result<[f64; N], RunDirError> {
        let mut out = [0.0; N];
        for (o, &c) in out.iter_mut().zip(cols) {
            *o = self.num(r, c)?;
        }
        Ok(out)
    }

    fn cols<const N: usize>(&self, names: [&str; N]) -> Result<[usize; N], RunDirError> {
        let mut out = [0; N];
        for (o, n) in out.iter_mut().zip(names) {
            *o = self.col(n)?;
        }
        Ok(out)
    }

    fn line(&self, r: usize) -> usize {
        self.rows[r].0
    }
}

/// A unit quaternion from `[w, x, y, z]` cells, or why not.
fn unit_quaternion(q: [f64; 4], what: impl Fn() -> String) -> Result<UnitQuaternion<f64>, String> {
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    let n = q.norm();
    if !n.is_finite() || (n - 1.0).abs() > 1e-6 {
        return Err(format!("{}: |q| = {n}, not a unit quaternion", what()));
    }
    Ok(UnitQuaternion::new_normalize(q))
}

/// Read the run in `dir`: `scenario.toml`, `summary.json`, `trajectory.csv`, `target.csv`.
///
/// Without the `r_oi_q*` columns in `target.csv`, [`Recording::r_oi`] is `None` (the pages
/// then draw attitudes with `R_OI = I` and say so).
pub fn read_run_dir(dir: &Path) -> Result<RunFiles, RunDirError> {
    let scenario = Scenario::from_file(&dir.join("scenario.toml"))?;
    let sp = dir.join("summary.json");
    let summary: SummaryFigures =
        serde_json::from_str(&read_text(&sp)?).map_err(|e| RunDirError::Format {
            path: sp.clone(),
            reason: e.to_string(),
        })?;

    let tp = dir.join("target.csv");
    let text = read_text(&tp)?;
    let t = Csv::parse(&tp, &text)?;
    let [ct] = t.cols(["t_s"])?;
    let cq = t.cols(["qw", "qx", "qy", "qz"])?;
    let coi = if t.has("r_oi_qw") {
        Some(t.cols(["r_oi_qw", "r_oi_qx", "r_oi_qy", "r_oi_qz"])?)
    } else {
        None
    };
    let fmt = |path: &Path, reason: String| RunDirError::Format {
        path: path.to_path_buf(),
        reason,
    };
    let mut t_s = Vec::with_capacity(t.rows.len());
    let mut target_attitude = Vec::with_capacity(t.rows.len());
    let mut r_oi = coi.map(|_| Vec::with_capacity(t.rows.len()));
    for r in 0..t.rows.len() {
        t_s.push(t.num(r, ct)?);
        let line = t.line(r);
        target_attitude.push(
            unit_quaternion(t.nums(r, &cq)?, || {
                format!("line {line}, columns `qw … qz`")
            })
            .map_err(|e| fmt(&tp, e))?,
        );
        if let (Some(c), Some(v)) = (&coi, r_oi.as_mut()) {
            v.push(
                unit_quaternion(t.nums(r, c)?, || {
                    format!("line {line}, columns `r_oi_qw … r_oi_qz`")
                })
                .map_err(|e| fmt(&tp, e))?,
            );
        }
    }

    let jp = dir.join("trajectory.csv");
    let text = read_text(&jp)?;
    let j = Csv::parse(&jp, &text)?;
    let [cid, cts, cerr, chold, cstat, cnav, cfault] = j.cols([
        "id",
        "t_s",
        "pos_err_m",
        "holding_radius_m",
        "mpc_status",
        "nav_status",
        "fault",
    ])?;
    let cr = j.cols(["x_m", "y_m", "z_m"])?;
    let cv = j.cols(["vx_mps", "vy_mps", "vz_mps"])?;
    let cphi = j.cols(["phi_x_rad", "phi_y_rad", "phi_z_rad"])?;
    let cw = j.cols(["wx_radps", "wy_radps", "wz_radps"])?;
    let cf = j.cols(["fx_n", "fy_n", "fz_n"])?;
    let ctau = j.cols(["tx_nm", "ty_nm", "tz_nm"])?;
    let ns = scenario.servicers.len();
    let mut by_id: BTreeMap<usize, ServicerSeries> = (1..=ns)
        .map(|id| {
            (
                id,
                ServicerSeries {
                    id,
                    ..Default::default()
                },
            )
        })
        .collect();
    for r in 0..j.rows.len() {
        let (line, cells) = &j.rows[r];
        let id = cells[cid]
            .parse::<usize>()
            .ok()
            .filter(|id| (1..=ns).contains(id))
            .ok_or_else(|| {
                fmt(
                    &jp,
                    format!(
                        "line {line}, column `id`: `{}` is not a servicer id of the scenario (1 … {ns})",
                        cells[cid]
                    ),
                )
            })?;
        let s = by_id.get_mut(&id).expect("ids 1..=ns are present");
        let k = s.position_m.len();
        let t_row = j.num(r, cts)?;
        match t_s.get(k) {
            Some(&tk) if (t_row - tk).abs() <= 1e-6 * tk.abs().max(1.0) => {}
            Some(&tk) => {
                return Err(fmt(
                    &jp,
                    format!(
                        "line {line}: servicer {id}'s sample {} is at t = {t_row} s, target.csv's at {tk} s",
                        k + 1
                    ),
                ))
            }
            None => {
                return Err(fmt(
                    &jp,
                    format!(
                        "line {line}: servicer {id} has more samples than target.csv ({})",
                        t_s.len()
                    ),
                ))
            }
        }
        s.position_m.push(j.nums(r, &cr)?);
        s.velocity_mps.push(j.nums(r, &cv)?);
        s.rotation_vector_rad.push(j.nums(r, &cphi)?);
        s.angular_velocity_radps.push(j.nums(r, &cw)?);
        s.force_n.push(j.nums(r, &cf)?);
        s.torque_nm.push(j.nums(r, &ctau)?);
        s.pos_err_m.push(j.num(r, cerr)?);
        s.holding_radius_m.push(j.num(r, chold)?);
        s.mpc_status.push(cells[cstat].to_owned());
        s.nav_status.push(cells[cnav].to_owned());
        s.fault.push(cells[cfault].to_owned());
    }
    let recording = Recording {
        t_s,
        target_attitude,
        r_oi,
        servicers: by_id.into_values().collect(),
    };
    check_grid(&recording, &jp)?;
    if summary.servicers.len() != ns {
        return Err(fmt(
            &sp,
            format!(
                "{} servicers, scenario.toml has {ns}",
                summary.servicers.len()
            ),
        ));
    }
    Ok(RunFiles {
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
        assert!(r.recording.r_oi.is_some());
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

        // Without R_OI the run still reads; the pages say so.
        std::fs::write(
            &p,
            original
                .lines()
                .map(|l| l.rsplitn(5, ',').last().unwrap().to_owned() + "\n")
                .collect::<String>(),
        )
        .unwrap();
        let r = read_run_dir(&dir).unwrap();
        assert!(r.recording.r_oi.is_none());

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
