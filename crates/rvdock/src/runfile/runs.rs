//! `runs.csv`: one row per campaign run ([`RunRecord`]).
//!
//! The fixed columns are the fields of [`RunColumns`]; then, for servicer `i` (1-based), the
//! fields of [`ServicerRecord`] prefixed `s{i}_`; for obstacle `o`,
//! `obs{o}_`[`OBSTACLE_COLUMN`]; last, [`ERROR_COLUMN`]. The reader counts servicers and
//! obstacles from the header.

use std::path::Path;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::columns::{column_names, exact, exact_opt};
use super::{cell_error, csv_error, into_string, reader, require_columns, writer, RunFileError};
use crate::mc::{RunRecord, RunStatus, ServicerRecord};
use crate::sim::Violations;

/// The per-obstacle column, after `obs{o}_`: the smallest clearance to obstacle `o` (m).
const OBSTACLE_COLUMN: &str = "min_clearance_m";
/// The last column: why a run failed (empty when it did not; commas and line breaks replaced).
const ERROR_COLUMN: &str = "error";

/// The fixed columns of one `runs.csv` row, before the per-servicer and per-obstacle ones. Floats
/// in the shortest round-trip form; an empty cell is "none".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunColumns {
    /// 0-based run index in the campaign.
    pub run: usize,
    /// Run seed (`rvdock run --seed SEED --dispersed SCENARIO` re-runs it).
    pub seed: u64,
    /// `ok`, `draw_failed` (no valid initial condition) or `sim_failed`.
    #[serde(serialize_with = "status_out", deserialize_with = "status_in")]
    pub status: RunStatus,
    /// Rejected initial-condition draws before this one.
    pub redraws: u32,
    /// Every servicer docked (docs/outputs.md, § Convergence and docking).
    pub docked_all: bool,
    /// Every servicer was captured (the `[capture]` envelope held for its dwell time).
    pub captured_all: bool,
    /// The last servicer's docking time, if all docked (s).
    #[serde(serialize_with = "exact_opt")]
    pub t_dock_s: Option<f64>,
    /// Largest initial distance of a servicer to its port, `‖r_i(0) − r_d,i(0)‖` (m).
    #[serde(serialize_with = "exact")]
    pub initial_distance_m: f64,
    /// Smallest servicer–servicer distance (m); none with one servicer.
    #[serde(serialize_with = "exact_opt")]
    pub min_servicer_separation_m: Option<f64>,
    /// Smallest obstacle clearance, distance to centre − radius (m); none without obstacles.
    #[serde(serialize_with = "exact_opt")]
    pub min_obstacle_clearance_m: Option<f64>,
    /// Smallest `‖r‖ − r_hold(t)` (m).
    #[serde(serialize_with = "exact")]
    pub min_target_clearance_m: f64,
    /// The smallest of separation − `r_CAS` and the two clearances (m).
    #[serde(serialize_with = "exact")]
    pub min_safety_margin_m: f64,
    /// Violation count of the force limit (docs/outputs.md, § Violation counts).
    pub viol_force: u64,
    /// Violation count of the torque limit.
    pub viol_torque: u64,
    /// Violation count of the velocity limit.
    pub viol_velocity: u64,
    /// Violation count of the body-rate limit.
    pub viol_angular_velocity: u64,
    /// Violation count of the holding radius.
    pub viol_target: u64,
    /// Violation count of `r_CAS`.
    pub viol_servicer: u64,
    /// Violation count of the obstacles.
    pub viol_obstacle: u64,
    /// Largest commanded body-force component (N).
    #[serde(serialize_with = "exact")]
    pub max_abs_force_cmd_n: f64,
    /// Largest commanded body-torque component (N m).
    #[serde(serialize_with = "exact")]
    pub max_abs_torque_cmd_nm: f64,
    /// Largest true LVLH velocity component (m/s).
    #[serde(serialize_with = "exact")]
    pub max_abs_velocity_mps: f64,
    /// Largest true body-rate component (rad/s).
    #[serde(serialize_with = "exact")]
    pub max_abs_angular_velocity_radps: f64,
    /// QP solves.
    pub mpc_solves: u64,
    /// Failed solves.
    pub mpc_failures: u64,
    /// Solves with a slack above 1e-6.
    pub soft_slack_events: u64,
    /// Largest slack, in its row's unit (N, N m, m/s, rad/s or m).
    #[serde(serialize_with = "exact")]
    pub max_slack: f64,
    /// Integrator steps with a clipped command.
    pub saturated_steps: u64,
    /// `Δv` summed over servicers (m/s).
    #[serde(serialize_with = "exact")]
    pub delta_v_mps: f64,
}

fn status_out<S: Serializer>(v: &RunStatus, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.as_str())
}

fn status_in<'de, D: Deserializer<'de>>(d: D) -> Result<RunStatus, D::Error> {
    let s = String::deserialize(d)?;
    RunStatus::parse(&s).ok_or_else(|| serde::de::Error::custom(not_a_status(&s)))
}

fn not_a_status(s: &str) -> String {
    let all = [RunStatus::Ok, RunStatus::DrawFailed, RunStatus::SimFailed].map(RunStatus::as_str);
    format!("{s:?} is not {}", all.join("/"))
}

impl RunColumns {
    fn of(r: &RunRecord) -> Self {
        let v = &r.violations;
        Self {
            run: r.index,
            seed: r.seed,
            status: r.status,
            redraws: r.redraws,
            docked_all: r.docked_all,
            captured_all: r.captured_all,
            t_dock_s: r.t_dock_s,
            initial_distance_m: r.initial_distance_m,
            min_servicer_separation_m: r.min_servicer_separation_m,
            min_obstacle_clearance_m: r.min_obstacle_clearance_m,
            min_target_clearance_m: r.min_target_clearance_m,
            min_safety_margin_m: r.min_safety_margin_m,
            viol_force: v.force,
            viol_torque: v.torque,
            viol_velocity: v.velocity,
            viol_angular_velocity: v.angular_velocity,
            viol_target: v.target,
            viol_servicer: v.servicer,
            viol_obstacle: v.obstacle,
            max_abs_force_cmd_n: r.max_abs_force_cmd_n,
            max_abs_torque_cmd_nm: r.max_abs_torque_cmd_nm,
            max_abs_velocity_mps: r.max_abs_velocity_mps,
            max_abs_angular_velocity_radps: r.max_abs_angular_velocity_radps,
            mpc_solves: r.mpc_solves,
            mpc_failures: r.mpc_failures,
            soft_slack_events: r.soft_slack_events,
            max_slack: r.max_slack,
            saturated_steps: r.saturated_steps,
            delta_v_mps: r.delta_v_mps,
        }
    }

    fn into_record(
        self,
        servicers: Vec<ServicerRecord>,
        obstacle_clearances_m: Vec<f64>,
        error: String,
    ) -> RunRecord {
        RunRecord {
            index: self.run,
            seed: self.seed,
            status: self.status,
            redraws: self.redraws,
            docked_all: self.docked_all,
            captured_all: self.captured_all,
            t_dock_s: self.t_dock_s,
            initial_distance_m: self.initial_distance_m,
            min_servicer_separation_m: self.min_servicer_separation_m,
            min_obstacle_clearance_m: self.min_obstacle_clearance_m,
            min_target_clearance_m: self.min_target_clearance_m,
            min_safety_margin_m: self.min_safety_margin_m,
            violations: Violations {
                force: self.viol_force,
                torque: self.viol_torque,
                velocity: self.viol_velocity,
                angular_velocity: self.viol_angular_velocity,
                target: self.viol_target,
                servicer: self.viol_servicer,
                obstacle: self.viol_obstacle,
            },
            max_abs_force_cmd_n: self.max_abs_force_cmd_n,
            max_abs_torque_cmd_nm: self.max_abs_torque_cmd_nm,
            max_abs_velocity_mps: self.max_abs_velocity_mps,
            max_abs_angular_velocity_radps: self.max_abs_angular_velocity_radps,
            mpc_solves: self.mpc_solves,
            mpc_failures: self.mpc_failures,
            soft_slack_events: self.soft_slack_events,
            max_slack: self.max_slack,
            saturated_steps: self.saturated_steps,
            delta_v_mps: self.delta_v_mps,
            servicers,
            obstacle_clearances_m,
            error,
        }
    }
}

/// An obstacle clearance cell.
#[derive(Serialize)]
struct Clearance(#[serde(serialize_with = "exact")] f64);

/// The header of `runs.csv` for `servicers` servicers and `obstacles` obstacles.
fn header(servicers: usize, obstacles: usize) -> Vec<String> {
    let mut h: Vec<String> = column_names::<RunColumns>()
        .iter()
        .map(|c| c.to_string())
        .collect();
    for i in 1..=servicers {
        h.extend(
            column_names::<ServicerRecord>()
                .iter()
                .map(|c| format!("s{i}_{c}")),
        );
    }
    h.extend((1..=obstacles).map(|o| format!("obs{o}_{OBSTACLE_COLUMN}")));
    h.push(ERROR_COLUMN.into());
    h
}

fn write_row<W: std::io::Write>(w: &mut csv::Writer<W>, r: &RunRecord) {
    let clearances: Vec<Clearance> = r
        .obstacle_clearances_m
        .iter()
        .map(|&c| Clearance(c))
        .collect();
    w.serialize((
        RunColumns::of(r),
        &r.servicers,
        clearances,
        sanitize(&r.error),
    ))
    .expect("a run row serializes to CSV");
}

/// `runs.csv` as text: the header for `servicers` and `obstacles`, then `records` in order.
pub(crate) fn runs_csv(servicers: usize, obstacles: usize, records: &[RunRecord]) -> String {
    let mut w = writer(Vec::new());
    w.write_record(header(servicers, obstacles))
        .expect("writing into memory cannot fail");
    for r in records {
        write_row(&mut w, r);
    }
    into_string(w)
}

impl RunRecord {
    /// The `runs.csv` header for `servicers` servicers and `obstacles` obstacles.
    pub fn csv_header(servicers: usize, obstacles: usize) -> String {
        header(servicers, obstacles).join(",")
    }

    /// This run as a `runs.csv` line (no newline).
    pub fn csv_row(&self) -> String {
        let mut w = writer(Vec::new());
        write_row(&mut w, self);
        let mut s = into_string(w);
        s.pop();
        s
    }
}

/// A free-text field without the CSV's separators, so that a line is a row.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            ',' => ';',
            '\n' | '\r' => ' ',
            c => c,
        })
        .collect()
}

/// The rows of the `runs.csv` file `path`, and its header line.
pub(crate) fn read_runs_csv(path: &Path) -> Result<(String, Vec<RunRecord>), RunFileError> {
    let file = std::fs::File::open(path).map_err(|source| RunFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut r = reader(std::io::BufReader::new(file));
    let headers = r.headers().cloned().map_err(|e| csv_error(path, e))?;
    let index = |name: &str| headers.iter().position(|h| h == name);
    require_columns(path, &headers, column_names::<RunColumns>().iter().copied())?;
    require_columns(path, &headers, [ERROR_COLUMN])?;
    let per_servicer = column_names::<ServicerRecord>();
    // Servicers 1, 2, … while their first column is there; then all of theirs are required.
    let servicers = (1..)
        .take_while(|i| index(&format!("s{i}_{}", per_servicer[0])).is_some())
        .count();
    let mut servicer_cols = Vec::with_capacity(servicers);
    for i in 1..=servicers {
        let names: Vec<String> = per_servicer.iter().map(|c| format!("s{i}_{c}")).collect();
        require_columns(path, &headers, names.iter().map(String::as_str))?;
        let idx: Vec<usize> = names.iter().filter_map(|n| index(n)).collect();
        servicer_cols.push((csv::StringRecord::from(names), idx));
    }
    let obstacle_cols: Vec<(String, usize)> = (1..)
        .map(|o| format!("obs{o}_{OBSTACLE_COLUMN}"))
        .map_while(|n| index(&n).map(|k| (n, k)))
        .collect();
    let error_col = index(ERROR_COLUMN).unwrap_or_default();
    // Checked before deserializing: a custom serde error would not name its column.
    let status_col = index("status").unwrap_or_default();
    let suffixes = csv::StringRecord::from(per_servicer.to_vec());

    let mut records = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| csv_error(path, e))?;
        let line = rec.position().map_or(0, csv::Position::line);
        if RunStatus::parse(&rec[status_col]).is_none() {
            return Err(RunFileError::Format {
                path: path.to_path_buf(),
                line,
                column: Some(headers[status_col].to_owned()),
                reason: not_a_status(&rec[status_col]),
            });
        }
        let fixed: RunColumns = rec
            .deserialize(Some(&headers))
            .map_err(|e| cell_error(path, &headers, &rec, e))?;
        let mut servicers = Vec::with_capacity(servicer_cols.len());
        for (names, idx) in &servicer_cols {
            let mut part: csv::StringRecord = idx.iter().map(|&k| &rec[k]).collect();
            part.set_position(rec.position().cloned());
            servicers.push(
                part.deserialize(Some(&suffixes))
                    .map_err(|e| cell_error(path, names, &part, e))?,
            );
        }
        let mut clearances = Vec::with_capacity(obstacle_cols.len());
        for (name, k) in &obstacle_cols {
            let cell = &rec[*k];
            clearances.push(cell.parse::<f64>().map_err(|_| RunFileError::Format {
                path: path.to_path_buf(),
                line,
                column: Some(name.clone()),
                reason: format!("{cell:?} is not a number"),
            })?);
        }
        records.push(fixed.into_record(servicers, clearances, rec[error_col].to_owned()));
    }
    let header_line = headers.iter().collect::<Vec<_>>().join(",");
    Ok((header_line, records))
}
