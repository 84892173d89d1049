//! One row of `runs.csv`: what a campaign keeps of each run.
//!
//! The CSV is the campaign's record of truth: [`super::stats`] computes `mc_summary.json` from
//! it alone, and `rvdock mc merge` re-reads shards' rows. Floats are written in Rust's shortest
//! round-trip form, so reading a row back gives the same bits and a merged campaign is
//! byte-identical to an unsharded one. Empty fields are "none" (a convergence never reached, no
//! second servicer, no obstacle). Wall-clock times are deliberately absent: a row depends on
//! the scenario and the seed only.
//!
//! The columns are those of [`RunColumns`](crate::runfile::RunColumns), then per servicer
//! `s{i}_` and the fields of [`ServicerRecord`], per obstacle `obs{o}_min_clearance_m`, then
//! `error` ([`crate::runfile`] writes and reads them).

use serde::{Deserialize, Serialize};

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

    /// The status of its CSV spelling.
    pub(crate) fn parse(s: &str) -> Option<Self> {
        match s {
            "ok" => Some(Self::Ok),
            "draw_failed" => Some(Self::DrawFailed),
            "sim_failed" => Some(Self::SimFailed),
            _ => None,
        }
    }
}

/// One servicer's part of a row. Its field names are the per-servicer columns of `runs.csv`,
/// after the prefix `s{i}_` ([`crate::runfile`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ServicerRecord {
    /// Docked (docs/outputs.md, § Convergence and docking).
    pub docked: bool,
    /// Docking time: the latest of the four convergence times, if docked (s).
    #[serde(serialize_with = "crate::runfile::exact_opt")]
    pub t_dock_s: Option<f64>,
    /// Captured: the `[capture]` envelope held for its dwell time.
    pub captured: bool,
    /// When it was captured (s).
    #[serde(serialize_with = "crate::runfile::exact_opt")]
    pub t_capture_s: Option<f64>,
    /// Convergence time of ‖Δr‖ (s).
    #[serde(serialize_with = "crate::runfile::exact_opt")]
    pub t_pos_conv_s: Option<f64>,
    /// Convergence time of ‖Δṙ‖ (s).
    #[serde(serialize_with = "crate::runfile::exact_opt")]
    pub t_vel_conv_s: Option<f64>,
    /// Convergence time of ‖Δφ‖ (s).
    #[serde(serialize_with = "crate::runfile::exact_opt")]
    pub t_att_conv_s: Option<f64>,
    /// Convergence time of ‖Δω‖ (s).
    #[serde(serialize_with = "crate::runfile::exact_opt")]
    pub t_angvel_conv_s: Option<f64>,
    /// `‖r(0) − r_d(0)‖` (m).
    #[serde(serialize_with = "crate::runfile::exact")]
    pub initial_distance_m: f64,
    /// Final ‖Δr‖ (m).
    #[serde(serialize_with = "crate::runfile::exact")]
    pub final_pos_err_m: f64,
    /// `Δv` (m/s).
    #[serde(serialize_with = "crate::runfile::exact")]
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
    /// Every servicer was captured.
    pub captured_all: bool,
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
    /// Largest slack, in its row's unit (N, N m, m/s, rad/s or m).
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
                    captured: v.captured,
                    t_capture_s: v.t_capture_s,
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
            captured_all: s.captured_all,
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
            captured_all: false,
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
                    captured: false,
                    t_capture_s: None,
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

    /// Any violation of a limit or keep-out (docs/outputs.md, § Violation counts).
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
        } else if !self.docked_all || !self.captured_all {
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
            if !self.captured_all {
                let ids: Vec<String> = self
                    .servicers
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| !s.captured)
                    .map(|(i, _)| (i + 1).to_string())
                    .collect();
                r.push(format!("not captured: servicer {}", ids.join(", ")));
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
}
