//! The actuator chain of one servicer: what becomes of a command on its way to the plant.
//!
//! A body-frame force and torque command passes, in order:
//!
//! 1. **the non-finite guard**: a command holding a NaN or an infinity is replaced by zero
//!    (and counted): nothing non-finite reaches the plant;
//! 2. **saturation** per body axis at the rated `f_max`, `τ_max`. The saturated command is what
//!    the actuator interface reports back to the servicer, and what the violation counts judge
//!    (they count the command *before* saturation);
//! 3. **actuator faults** (the scenario's `[[faults.actuator]]`): from its onset, one body axis
//!    is limited to `|u_axis| ≤ limit` (0: stuck). The servicer is not told;
//! 4. **actuator errors** (Monte Carlo): the actuator delivers `E sat(u)` with
//!    `E = exp(θ^×) diag(1 + s₁, 1 + s₂, 1 + s₃)`, a per-axis scale-factor error `s` and a
//!    misalignment rotation `θ`. The delivered force may therefore exceed `f_max` by the scale
//!    error, as a real thruster stronger than its rating would.
//!
//! The recorded applied force and torque, and `Δv`, are the delivered ones.

use nalgebra::{Matrix3, Vector3};

use crate::scenario::{ActuatorFault, ActuatorKind};
use crate::sim::{EventKind, EventLog};

/// Clip each component of `v` to `±limit`; also report whether any was clipped.
pub fn saturate(v: &Vector3<f64>, limit: f64) -> (Vector3<f64>, bool) {
    let c = v.map(|x| x.clamp(-limit, limit));
    let clipped = c != *v;
    (c, clipped)
}

/// One command through the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// The command after the non-finite guard (N, body).
    pub force_cmd_n: Vector3<f64>,
    /// The torque command after the non-finite guard (N m, body).
    pub torque_cmd_nm: Vector3<f64>,
    /// The command held a non-finite number and was replaced by zero.
    pub blocked: bool,
    /// After saturation: what the actuators report back (N, body).
    pub force_saturated_n: Vector3<f64>,
    /// After saturation (N m, body).
    pub torque_saturated_nm: Vector3<f64>,
    /// Saturation clipped some axis.
    pub saturated: bool,
    /// An actuator fault clipped some axis.
    pub fault_clipped: bool,
    /// What the plant receives (N, body).
    pub force_n: Vector3<f64>,
    /// What the plant receives (N m, body).
    pub torque_nm: Vector3<f64>,
}

/// The actuators of one servicer.
#[derive(Debug, Clone)]
pub struct Actuator {
    servicer: usize,
    max_force_n: f64,
    max_torque_nm: f64,
    faults: Vec<ActuatorFault>,
    fault_logged: Vec<bool>,
    force_error: Option<Matrix3<f64>>,
    torque_error: Option<Matrix3<f64>>,
    blocked_was: bool,
}

impl Actuator {
    /// Exact actuators of servicer `id` (1-based) rated `f_max`, `τ_max`, with the scenario's
    /// actuator faults (those of other servicers are ignored).
    pub fn new(id: usize, max_force_n: f64, max_torque_nm: f64, faults: &[ActuatorFault]) -> Self {
        let faults: Vec<ActuatorFault> = faults
            .iter()
            .filter(|a| a.servicer == id)
            .cloned()
            .collect();
        Self {
            servicer: id,
            max_force_n,
            max_torque_nm,
            fault_logged: vec![false; faults.len()],
            faults,
            force_error: None,
            torque_error: None,
            blocked_was: false,
        }
    }

    /// Deliver `E_f` times the force and `E_τ` times the torque (`None`: exact).
    pub fn with_errors(
        mut self,
        force: Option<Matrix3<f64>>,
        torque: Option<Matrix3<f64>>,
    ) -> Self {
        self.force_error = force;
        self.torque_error = torque;
        self
    }

    /// Whether an actuator fault of this servicer has begun by `t_s`.
    pub fn faulty(&self, t_s: f64) -> bool {
        self.faults.iter().any(|a| t_s >= a.start_s - 1e-9)
    }

    /// The command `(force, torque)` through the chain at `t_s`. With a `log`, the command is
    /// applied: fault onsets, clipped steps and blocked commands are recorded there; without
    /// one it is only evaluated.
    pub fn actuate(
        &mut self,
        t_s: f64,
        force_cmd_n: &Vector3<f64>,
        torque_cmd_nm: &Vector3<f64>,
        log: Option<&mut EventLog>,
    ) -> Actuation {
        let finite = force_cmd_n
            .iter()
            .chain(torque_cmd_nm.iter())
            .all(|v| v.is_finite());
        let (f_cmd, t_cmd) = if finite {
            (*force_cmd_n, *torque_cmd_nm)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let (f_sat, cf) = saturate(&f_cmd, self.max_force_n);
        let (t_sat, ct) = saturate(&t_cmd, self.max_torque_nm);
        let (mut f, mut tq) = (f_sat, t_sat);
        let mut clipped = false;
        for a in &self.faults {
            if t_s < a.start_s - 1e-9 {
                continue;
            }
            let u = match a.actuator {
                ActuatorKind::Force => &mut f,
                ActuatorKind::Torque => &mut tq,
            };
            let ax = a.axis.index();
            let c = u[ax].clamp(-a.limit, a.limit);
            if c != u[ax] {
                clipped = true;
                u[ax] = c;
            }
        }
        let f = self.force_error.map_or(f, |e| e * f);
        let tq = self.torque_error.map_or(tq, |e| e * tq);
        let out = Actuation {
            force_cmd_n: f_cmd,
            torque_cmd_nm: t_cmd,
            blocked: !finite,
            force_saturated_n: f_sat,
            torque_saturated_nm: t_sat,
            saturated: cf || ct,
            fault_clipped: clipped,
            force_n: f,
            torque_nm: tq,
        };
        if let Some(log) = log {
            self.record(t_s, &out, log);
        }
        out
    }

    fn record(&mut self, t_s: f64, out: &Actuation, log: &mut EventLog) {
        let id = self.servicer;
        if out.blocked {
            log.counts.nonfinite_commands_blocked += 1;
            if !self.blocked_was {
                log.push(
                    t_s,
                    id,
                    EventKind::NonfiniteCommandBlocked,
                    "a command with a non-finite number was replaced by zero before the plant"
                        .to_owned(),
                );
            }
        }
        self.blocked_was = out.blocked;
        for (k, a) in self.faults.iter().enumerate() {
            if t_s < a.start_s - 1e-9 || self.fault_logged[k] {
                continue;
            }
            self.fault_logged[k] = true;
            let (what, unit) = match a.actuator {
                ActuatorKind::Force => ("force", "N"),
                ActuatorKind::Torque => ("torque", "N m"),
            };
            let axis = ["x", "y", "z"][a.axis.index()];
            let detail = if a.limit == 0.0 {
                format!("body {what} axis {axis} stuck at zero")
            } else {
                format!("body {what} axis {axis} limited to {} {unit}", a.limit)
            };
            log.push(t_s, id, EventKind::ActuatorFault, detail);
        }
        if out.fault_clipped {
            log.counts.actuator_clipped_steps += 1;
        }
    }
}
