//! One row of `runs.csv`: what a campaign keeps of each run.
//!
//! The CSV is the campaign's record of truth: [`super::stats`] computes `mc_summary.json` from
//! it alone, and `rvdock mc merge` re-reads shards' rows. Floats are written in Rust's shortest
//! round-trip form, so reading a row back gives the same bits and a merged campaign is
//! byte-identical to an unsharded one. Empty fields are "none" (a convergence never reached, no
//! second servicer, no obstacle). Wall-clock times are deliberately absent: a row depends on
//! the scenario and the seed only.
//!
//! Columns, with `{i}` the 1-based servicer id and `{o}` the 1-based obstacle:
//!
//! | column | meaning |
//! |---|---|
//! | `run` | 0-based run index in the campaign |
//! | `seed` | run seed (`rvdock run --seed SEED --dispersed SCENARIO` re-runs it) |
//! | `status` | `ok`, `draw_failed` (no valid initial condition) or `sim_failed` |
//! | `redraws` | rejected initial-condition draws before this one |
//! | `docked_all` | every servicer docked (SPEC §5) |
//! | `t_dock_s` | the last servicer's docking time (s), if all docked |
//! | `initial_distance_m` | largest initial distance of a servicer to its port, `‖r_i(0) − r_d,i(0)‖` (m) |
//! | `min_servicer_separation_m` | smallest servicer–servicer distance (m) |
//! | `min_obstacle_clearance_m` | smallest obstacle clearance, distance to centre − radius (m) |
//! | `min_target_clearance_m` | smallest `‖r‖ − r_hold(t)` (m) |
//! | `min_safety_margin_m` | the smallest of separation − `r_CAS` and the two clearances (m) |
//! | `viol_force` … `viol_obstacle` | violation counts of SPEC §5 |
//! | `max_abs_force_cmd_n`, `max_abs_torque_cmd_nm` | largest commanded body component (N, N m) |
//! | `max_abs_velocity_mps`, `max_abs_angular_velocity_radps` | largest true LVLH velocity / body-rate component |
//! | `mpc_solves`, `mpc_failures`, `soft_slack_events`, `max_slack` | MPC statistics |
//! | `saturated_steps` | integrator steps with a clipped command |
//! | `delta_v_mps` | `Δv` summed over servicers (m/s) |
//! | `s{i}_docked`, `s{i}_t_dock_s`, `s{i}_t_pos_conv_s`, `s{i}_t_vel_conv_s`, `s{i}_t_att_conv_s`, `s{i}_t_angvel_conv_s` | per servicer |
//! | `s{i}_initial_distance_m`, `s{i}_final_pos_err_m`, `s{i}_delta_v_mps` | per servicer |
//! | `obs{o}_min_clearance_m` | per obstacle |
//! | `error` | why a run failed (empty when `ok`) |

use std::collections::HashMap;
use std::fmt::Write as _;

use crate::sim::{RunResult, Violations};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    /// Simulated to the end.
    Ok,
    /// No valid initial condition was drawn.
    DrawFailed,
    /// The simulation could not start.
    SimFailed,
}

impl RunStatus {
    /// The CSV spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::DrawFailed => "draw_failed",
            Self::SimFailed => "sim_failed",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s {
            "ok" => Some(Self::Ok),
            "draw_failed" => Some(Self::DrawFailed),
            "sim_failed" => Some(Self::SimFailed),
            _ => None,
        }
    }
}

/// One servicer's part of a row.
#[derive(Debug, Clone, PartialEq)]
pub struct ServicerRecord {
    /// Docked (SPEC §5).
    pub docked: bool,
    /// Docking time: the latest of the four convergence times, if docked (s).
    pub t_dock_s: Option<f64>,
    /// Convergence time of ‖Δr‖ (s).
    pub t_pos_conv_s: Option<f64>,
    /// Convergence time of ‖Δṙ‖ (s).
    pub t_vel_conv_s: Option<f64>,
    /// Convergence time of ‖Δφ‖ (s).
    pub t_att_conv_s: Option<f64>,
    /// Convergence time of ‖Δω‖ (s).
    pub t_angvel_conv_s: Option<f64>,
    /// `‖r(0) − r_d(0)‖` (m).
    pub initial_distance_m: f64,
    /// Final ‖Δr‖ (m).
    pub final_pos_err_m: f64,
    /// `Δv` (m/s).
    pub delta_v_mps: f64,
}

/// One row of `runs.csv` (see the module docs for the columns).
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// 0-based index in the campaign.
    pub index: usize,
    /// The run seed.
    pub seed: u64,
    /// How it ended.
    pub status: RunStatus,
    /// Rejected initial draws.
    pub redraws: u32,
    /// Every servicer docked.
    pub docked_all: bool,
    /// The last docking time, if all docked (s).
    pub t_dock_s: Option<f64>,
    /// Largest initial distance to a port (m).
    pub initial_distance_m: f64,
    /// Smallest servicer–servicer distance (m).
    pub min_servicer_separation_m: Option<f64>,
    /// Smallest obstacle clearance (m).
    pub min_obstacle_clearance_m: Option<f64>,
    /// Smallest target clearance (m).
    pub min_target_clearance_m: f64,
    /// Smallest safety margin (m).
    pub min_safety_margin_m: f64,
    /// Violation counts.
    pub violations: Violations,
    /// Largest commanded body-force component (N).
    pub max_abs_force_cmd_n: f64,
    /// Largest commanded body-torque component (N m).
    pub max_abs_torque_cmd_nm: f64,
    /// Largest LVLH velocity component (m/s).
    pub max_abs_velocity_mps: f64,
    /// Largest body-rate component (rad/s).
    pub max_abs_angular_velocity_radps: f64,
    /// QP solves.
    pub mpc_solves: u64,
    /// Failed solves.
    pub mpc_failures: u64,
    /// Solves with a slack above 1e-6.
    pub soft_slack_events: u64,
    /// Largest slack.
    pub max_slack: f64,
    /// Integrator steps with a clipped command.
    pub saturated_steps: u64,
    /// `Δv` summed over servicers (m/s).
    pub delta_v_mps: f64,
    /// Per servicer.
    pub servicers: Vec<ServicerRecord>,
    /// Per obstacle: minimum clearance (m).
    pub obstacle_clearances_m: Vec<f64>,
    /// Why a run failed; empty when it did not.
    pub error: String,
}

/// A `runs.csv` row that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("line {line}: {reason}")]
pub struct RecordParseError {
    /// 1-based line in the file.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

impl RunRecord {
    /// The row of a simulated run. `r_cas` is the servicer safety distance.
    pub fn from_run(index: usize, seed: u64, redraws: u32, r_cas: f64, run: &RunResult) -> Self {
        let s = &run.summary;
        let ns = s.servicers.len();
        let initial: Vec<f64> = run.samples.iter().take(ns).map(|x| x.pos_err_m).collect();
        let servicers: Vec<ServicerRecord> = s
            .servicers
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let t_dock = if v.docked {
                    [
                        v.t_pos_conv_s,
                        v.t_vel_conv_s,
                        v.t_att_conv_s,
                        v.t_angvel_conv_s,
                    ]
                    .iter()
                    .flatten()
                    .copied()
                    .reduce(f64::max)
                } else {
                    None
                };
                ServicerRecord {
                    docked: v.docked,
                    t_dock_s: t_dock,
                    t_pos_conv_s: v.t_pos_conv_s,
                    t_vel_conv_s: v.t_vel_conv_s,
                    t_att_conv_s: v.t_att_conv_s,
                    t_angvel_conv_s: v.t_angvel_conv_s,
                    initial_distance_m: initial.get(i).copied().unwrap_or(f64::NAN),
                    final_pos_err_m: v.final_pos_err_m,
                    delta_v_mps: v.delta_v_mps,
                }
            })
            .collect();
        let fmax = |f: fn(&crate::sim::ServicerSummary) -> f64| {
            s.servicers.iter().map(f).fold(0.0, f64::max)
        };
        let min_obstacle = s.min_obstacle_clearance_m.iter().copied().reduce(f64::min);
        let mut margin = s.min_target_clearance_m;
        if let Some(d) = s.min_servicer_separation_m {
            margin = margin.min(d - r_cas);
        }
        if let Some(c) = min_obstacle {
            margin = margin.min(c);
        }
        let t_dock_s = if s.docked_all {
            servicers.iter().filter_map(|v| v.t_dock_s).reduce(f64::max)
        } else {
            None
        };
        Self {
            index,
            seed,
            status: RunStatus::Ok,
            redraws,
            docked_all: s.docked_all,
            t_dock_s,
            initial_distance_m: initial.iter().copied().fold(0.0, f64::max),
            min_servicer_separation_m: s.min_servicer_separation_m,
            min_obstacle_clearance_m: min_obstacle,
            min_target_clearance_m: s.min_target_clearance_m,
            min_safety_margin_m: margin,
            violations: s.violations,
            max_abs_force_cmd_n: fmax(|v| v.max_abs_force_n),
            max_abs_torque_cmd_nm: fmax(|v| v.max_abs_torque_nm),
            max_abs_velocity_mps: fmax(|v| v.max_abs_velocity_mps),
            max_abs_angular_velocity_radps: fmax(|v| v.max_abs_angular_velocity_radps),
            mpc_solves: s.mpc.solves,
            mpc_failures: s.mpc.failures,
            soft_slack_events: s.mpc.soft_slack_events,
            max_slack: s.mpc.max_slack,
            saturated_steps: s.saturated_steps,
            delta_v_mps: servicers.iter().map(|v| v.delta_v_mps).sum(),
            servicers,
            obstacle_clearances_m: s.min_obstacle_clearance_m.clone(),
            error: String::new(),
        }
    }

    /// The row of a run that could not be simulated.
    pub fn failed(
        index: usize,
        seed: u64,
        status: RunStatus,
        servicers: usize,
        obstacles: usize,
        error: String,
    ) -> Self {
        let nan = f64::NAN;
        Self {
            index,
            seed,
            status,
            redraws: 0,
            docked_all: false,
            t_dock_s: None,
            initial_distance_m: nan,
            min_servicer_separation_m: None,
            min_obstacle_clearance_m: None,
            min_target_clearance_m: nan,
            min_safety_margin_m: nan,
            violations: Violations::default(),
            max_abs_force_cmd_n: nan,
            max_abs_torque_cmd_nm: nan,
            max_abs_velocity_mps: nan,
            max_abs_angular_velocity_radps: nan,
            mpc_solves: 0,
            mpc_failures: 0,
            soft_slack_events: 0,
            max_slack: nan,
            saturated_steps: 0,
            delta_v_mps: nan,
            servicers: (0..servicers)
                .map(|_| ServicerRecord {
                    docked: false,
                    t_dock_s: None,
                    t_pos_conv_s: None,
                    t_vel_conv_s: None,
                    t_att_conv_s: None,
                    t_angvel_conv_s: None,
                    initial_distance_m: nan,
                    final_pos_err_m: nan,
                    delta_v_mps: nan,
                })
                .collect(),
            obstacle_clearances_m: vec![nan; obstacles],
            error,
        }
    }

    /// Any keep-out violation: servicer–servicer, obstacle or target.
    pub fn collided(&self) -> bool {
        let v = &self.violations;
        v.servicer + v.obstacle + v.target > 0
    }

    /// Any violation of SPEC §5.
    pub fn violated(&self) -> bool {
        self.violations.total() > 0
    }

    /// How bad a run is, for picking the worst: larger is worse. The class is 4 for a run that
    /// could not be simulated, 3 for a collision, 2 for a run that did not dock, 1 for another
    /// violation or an MPC failure, 0 otherwise; within a class the smaller safety margin, then
    /// the later docking time, is worse.
    pub fn severity(&self) -> (u8, f64, f64) {
        let class = if self.status != RunStatus::Ok {
            4
        } else if self.collided() {
            3
        } else if !self.docked_all {
            2
        } else if self.violated() || self.mpc_failures > 0 {
            1
        } else {
            0
        };
        let margin = if self.min_safety_margin_m.is_nan() {
            f64::INFINITY
        } else {
            -self.min_safety_margin_m
        };
        (class, margin, self.t_dock_s.unwrap_or(f64::INFINITY))
    }

    /// Why the run counts as a failure, or `None` when it docked without any violation.
    pub fn failure_reasons(&self) -> Option<String> {
        let mut r = Vec::new();
        if self.status != RunStatus::Ok {
            r.push(format!("{}: {}", self.status.as_str(), self.error));
        } else {
            if !self.docked_all {
                let ids: Vec<String> = self
                    .servicers
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| !s.docked)
                    .map(|(i, _)| (i + 1).to_string())
                    .collect();
                r.push(format!("not docked: servicer {}", ids.join(", ")));
            }
            let v = &self.violations;
            for (name, n) in [
                ("force", v.force),
                ("torque", v.torque),
                ("velocity", v.velocity),
                ("angular_velocity", v.angular_velocity),
                ("target", v.target),
                ("servicer", v.servicer),
                ("obstacle", v.obstacle),
            ] {
                if n > 0 {
                    r.push(format!("{name} violated ({n} samples)"));
                }
            }
            if self.mpc_failures > 0 {
                r.push(format!("{} MPC failures", self.mpc_failures));
            }
        }
        (!r.is_empty()).then(|| r.join("; "))
    }

    /// The `runs.csv` header for `servicers` servicers and `obstacles` obstacles.
    pub fn csv_header(servicers: usize, obstacles: usize) -> String {
        let mut h: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
        for i in 1..=servicers {
            for c in PER_SERVICER {
                h.push(format!("s{i}_{c}"));
            }
        }
        for o in 1..=obstacles {
            h.push(format!("obs{o}_min_clearance_m"));
        }
        h.push("error".into());
        h.join(",")
    }

    /// This run as a `runs.csv` line (no newline).
    pub fn csv_row(&self) -> String {
        let mut s = String::with_capacity(512);
        let v = &self.violations;
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.index,
            self.seed,
            self.status.as_str(),
            self.redraws,
            self.docked_all,
            opt(self.t_dock_s),
            self.initial_distance_m,
            opt(self.min_servicer_separation_m),
            opt(self.min_obstacle_clearance_m),
            self.min_target_clearance_m,
            self.min_safety_margin_m,
            v.force,
            v.torque,
            v.velocity,
            v.angular_velocity,
            v.target,
            v.servicer,
            v.obstacle,
            self.max_abs_force_cmd_n,
            self.max_abs_torque_cmd_nm,
            self.max_abs_velocity_mps,
            self.max_abs_angular_velocity_radps,
            self.mpc_solves,
            self.mpc_failures,
            self.soft_slack_events,
            self.max_slack,
            self.saturated_steps,
            self.delta_v_mps,
        );
        for r in &self.servicers {
            let _ = write!(
                s,
                ",{},{},{},{},{},{},{},{},{}",
                r.docked,
                opt(r.t_dock_s),
                opt(r.t_pos_conv_s),
                opt(r.t_vel_conv_s),
                opt(r.t_att_conv_s),
                opt(r.t_angvel_conv_s),
                r.initial_distance_m,
                r.final_pos_err_m,
                r.delta_v_mps
            );
        }
        for c in &self.obstacle_clearances_m {
            let _ = write!(s, ",{c}");
        }
        s.push(',');
        s.push_str(&sanitize(&self.error));
        s
    }

    /// Read a row written by [`csv_row`](Self::csv_row) under `header`. `line` (1-based) names it
    /// in errors.
    pub fn parse_csv(header: &str, row: &str, line: usize) -> Result<Self, RecordParseError> {
        let names: Vec<&str> = header.split(',').collect();
        let values: Vec<&str> = row.split(',').collect();
        let err = |reason: String| RecordParseError { line, reason };
        if names.len() != values.len() {
            return Err(err(format!(
                "{} fields, the header has {}",
                values.len(),
                names.len()
            )));
        }
        let map: HashMap<&str, &str> = names.iter().copied().zip(values).collect();
        let f = Fields { map: &map, line };
        let ns = names
            .iter()
            .filter(|n| n.starts_with('s') && n.ends_with("_docked"))
            .count();
        let no = names
            .iter()
            .filter(|n| n.starts_with("obs") && n.ends_with("_min_clearance_m"))
            .count();
        let status = f.str("status")?;
        let status = RunStatus::parse(status).ok_or_else(|| {
            err(format!(
                "`status` = {status:?} is not ok/draw_failed/sim_failed"
            ))
        })?;
        let mut servicers = Vec::with_capacity(ns);
        for i in 1..=ns {
            let k = |c: &str| format!("s{i}_{c}");
            servicers.push(ServicerRecord {
                docked: f.bool(&k("docked"))?,
                t_dock_s: f.opt(&k("t_dock_s"))?,
                t_pos_conv_s: f.opt(&k("t_pos_conv_s"))?,
                t_vel_conv_s: f.opt(&k("t_vel_conv_s"))?,
                t_att_conv_s: f.opt(&k("t_att_conv_s"))?,
                t_angvel_conv_s: f.opt(&k("t_angvel_conv_s"))?,
                initial_distance_m: f.f64(&k("initial_distance_m"))?,
                final_pos_err_m: f.f64(&k("final_pos_err_m"))?,
                delta_v_mps: f.f64(&k("delta_v_mps"))?,
            });
        }
        let mut obstacle_clearances_m = Vec::with_capacity(no);
        for o in 1..=no {
            obstacle_clearances_m.push(f.f64(&format!("obs{o}_min_clearance_m"))?);
        }
        Ok(Self {
            index: f.parse("run")?,
            seed: f.parse("seed")?,
            status,
            redraws: f.parse("redraws")?,
            docked_all: f.bool("docked_all")?,
            t_dock_s: f.opt("t_dock_s")?,
            initial_distance_m: f.f64("initial_distance_m")?,
            min_servicer_separation_m: f.opt("min_servicer_separation_m")?,
            min_obstacle_clearance_m: f.opt("min_obstacle_clearance_m")?,
            min_target_clearance_m: f.f64("min_target_clearance_m")?,
            min_safety_margin_m: f.f64("min_safety_margin_m")?,
            violations: Violations {
                force: f.parse("viol_force")?,
                torque: f.parse("viol_torque")?,
                velocity: f.parse("viol_velocity")?,
                angular_velocity: f.parse("viol_angular_velocity")?,
                target: f.parse("viol_target")?,
                servicer: f.parse("viol_servicer")?,
                obstacle: f.parse("viol_obstacle")?,
            },
            max_abs_force_cmd_n: f.f64("max_abs_force_cmd_n")?,
            max_abs_torque_cmd_nm: f.f64("max_abs_torque_cmd_nm")?,
            max_abs_velocity_mps: f.f64("max_abs_velocity_mps")?,
            max_abs_angular_velocity_radps: f.f64("max_abs_angular_velocity_radps")?,
            mpc_solves: f.parse("mpc_solves")?,
            mpc_failures: f.parse("mpc_failures")?,
            soft_slack_events: f.parse("soft_slack_events")?,
            max_slack: f.f64("max_slack")?,
            saturated_steps: f.parse("saturated_steps")?,
            delta_v_mps: f.f64("delta_v_mps")?,
            servicers,
            obstacle_clearances_m,
            error: f.str("error")?.to_owned(),
        })
    }
}

const FIXED: [&str; 28] = [
    "run",
    "seed",
    "status",
    "redraws",
    "docked_all",
    "t_dock_s",
    "initial_distance_m",
    "min_servicer_separation_m",
    "min_obstacle_clearance_m",
    "min_target_clearance_m",
    "min_safety_margin_m",
    "viol_force",
    "viol_torque",
    "viol_velocity",
    "viol_angular_velocity",
    "viol_target",
    "viol_servicer",
    "viol_obstacle",
    "max_abs_force_cmd_n",
    "max_abs_torque_cmd_nm",
    "max_abs_velocity_mps",
    "max_abs_angular_velocity_radps",
    "mpc_solves",
    "mpc_failures",
    "soft_slack_events",
    "max_slack",
    "saturated_steps",
    "delta_v_mps",
];

const PER_SERVICER: [&str; 9] = [
    "docked",
    "t_dock_s",
    "t_pos_conv_s",
    "t_vel_conv_s",
    "t_att_conv_s",
    "t_angvel_conv_s",
    "initial_distance_m",
    "final_pos_err_m",
    "delta_v_mps",
];

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| x.to_string())
}

/// A free-text field without the CSV's separators.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            ',' => ';',
            '\n' | '\r' => ' ',
            c => c,
        })
        .collect()
}

struct Fields<'a> {
    map: &'a HashMap<&'a str, &'a str>,
    line: usize,
}

impl Fields<'_> {
    fn str(&self, k: &str) -> Result<&str, RecordParseError> {
        self.map.get(k).copied().ok_or_else(|| RecordParseError {
            line: self.line,
            reason: format!("no column `{k}`"),
        })
    }

    fn parse<T: std::str::FromStr>(&self, k: &str) -> Result<T, RecordParseError> {
        let v = self.str(k)?;
        v.parse().map_err(|_| RecordParseError {
            line: self.line,
            reason: format!(
                "`{k}` = {v:?} is not a valid {}",
                std::any::type_name::<T>()
            ),
        })
    }

    fn f64(&self, k: &str) -> Result<f64, RecordParseError> {
        self.parse(k)
    }

    fn bool(&self, k: &str) -> Result<bool, RecordParseError> {
        self.parse(k)
    }

    fn opt(&self, k: &str) -> Result<Option<f64>, RecordParseError> {
        if self.str(k)?.is_empty() {
            Ok(None)
        } else {
            self.parse(k).map(Some)
        }
    }
}
