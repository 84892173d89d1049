//! `summary.json` (docs/outputs.md, § `summary.json`).

use serde::Serialize;

use super::events::FaultReport;
use super::monitor::{is_failure, Metrics, Recorder, ServicerSample};
use crate::control::{MpcOutcome, MpcStatus};
use crate::math::quantile;
use crate::scenario::{CaptureSection, Scenario};

/// Samples beyond a limit by more than 1e-6 (relative), per constraint (docs/outputs.md,
/// § Violation counts). An input sample is one servicer at one integrator step; a state sample
/// is the true state at `t = 0` and after each integrator step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Violations {
    /// Integrator steps of a servicer whose commanded body force (before saturation) has a
    /// component beyond `f_max`.
    pub force: u64,
    /// Integrator steps of a servicer whose commanded body torque has a component beyond
    /// `τ_max`.
    pub torque: u64,
    /// State samples of a servicer with an LVLH velocity component beyond `v_max`.
    pub velocity: u64,
    /// State samples of a servicer with a body-rate component beyond `ω_max`.
    pub angular_velocity: u64,
    /// State samples of a servicer inside its current holding radius (outside its corridor).
    pub target: u64,
    /// State samples of a pair of servicers closer than `r_CAS`: in the run's counts one per
    /// pair and sample; in a servicer's counts, the samples of the pairs it belongs to (a pair
    /// counts for both its servicers, so the servicers' counts sum to twice the run's).
    pub servicer: u64,
    /// State samples of a servicer inside an obstacle, one per obstacle it is inside.
    pub obstacle: u64,
}

impl Violations {
    /// Sum of all counts.
    pub fn total(&self) -> u64 {
        self.force
            + self.torque
            + self.velocity
            + self.angular_velocity
            + self.target
            + self.servicer
            + self.obstacle
    }

    /// The non-zero counts in words (`velocity 12, obstacle 3 (samples beyond the limit)`),
    /// or `none`: what the CLI's report and the node's console print.
    pub fn phrase(&self) -> String {
        let parts: Vec<String> = [
            ("force", self.force),
            ("torque", self.torque),
            ("velocity", self.velocity),
            ("angular velocity", self.angular_velocity),
            ("target keep-out", self.target),
            ("servicer keep-out", self.servicer),
            ("obstacle", self.obstacle),
        ]
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(name, n)| format!("{name} {n}"))
        .collect();
        if parts.is_empty() {
            "none".to_owned()
        } else {
            format!("{} (samples beyond the limit)", parts.join(", "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn violations_name_only_what_happened() {
        let mut v = Violations::default();
        assert_eq!(v.phrase(), "none");
        v.velocity = 12;
        v.obstacle = 3;
        assert_eq!(
            v.phrase(),
            "velocity 12, obstacle 3 (samples beyond the limit)"
        );
    }
}

/// One servicer's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServicerSummary {
    /// 1-based id.
    pub id: usize,
    /// All four final errors within tolerance, and held for at least the last 2 s.
    pub docked: bool,
    /// The capture envelope (`[capture]`) held for its dwell time at some point.
    pub captured: bool,
    /// When the envelope had first held for the dwell time: the instant a capture mechanism
    /// would close (s), `null` if never.
    pub t_capture_s: Option<f64>,
    /// Convergence time of ‖Δr‖ (s), `null` if never.
    pub t_pos_conv_s: Option<f64>,
    /// Convergence time of ‖Δṙ‖ (s).
    pub t_vel_conv_s: Option<f64>,
    /// Convergence time of ‖Δφ‖ (s).
    pub t_att_conv_s: Option<f64>,
    /// Convergence time of ‖Δω‖ (s).
    pub t_angvel_conv_s: Option<f64>,
    /// Final ‖Δr‖ (m).
    pub final_pos_err_m: f64,
    /// Final ‖Δṙ‖ (m/s).
    pub final_vel_err_mps: f64,
    /// Final ‖Δφ‖ (rad).
    pub final_att_err_rad: f64,
    /// Final ‖Δω‖ (rad/s).
    pub final_angvel_err_radps: f64,
    /// `∫ ‖f‖/m dt` of the applied force (m/s).
    pub delta_v_mps: f64,
    /// Largest commanded body-force component (N).
    pub max_abs_force_n: f64,
    /// Largest commanded body-torque component (N m).
    pub max_abs_torque_nm: f64,
    /// Largest LVLH velocity component (m/s).
    pub max_abs_velocity_mps: f64,
    /// Largest body-rate component (rad/s).
    pub max_abs_angular_velocity_radps: f64,
    /// The violations this servicer took part in (a pair counts for both).
    pub violations: Violations,
}

/// The closest approach of one pair of servicers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairSummary {
    /// The two 1-based ids.
    pub ids: [usize; 2],
    /// Smallest distance (m).
    pub min_separation_m: f64,
    /// When (s).
    pub t_s: f64,
    /// Where each was then (m, LVLH).
    pub positions_m: [[f64; 3]; 2],
    /// Integrator steps closer than `r_CAS`.
    pub violations: u64,
}

/// MPC statistics over all servicers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MpcStats {
    /// QP solves attempted.
    pub solves: u64,
    /// MPC steps whose correction came from no solved QP (a fallback to the shifted plan or to
    /// `U = 0`).
    pub failures: u64,
    /// Steps where the configured backend failed (including those the reference solver then
    /// solved).
    pub backend_failures: u64,
    /// Steps the reference solver rescued.
    pub reference_solves: u64,
    /// Fallbacks to the shifted previous plan.
    pub fallback_shifted: u64,
    /// Fallbacks to `U = 0`.
    pub fallback_zero: u64,
    /// Median backend time (µs).
    pub solve_us_median: f64,
    /// 99th percentile backend time (µs).
    pub solve_us_p99: f64,
    /// Largest backend time (µs).
    pub solve_us_max: f64,
    /// Median QP assembly time (µs).
    pub assembly_us_median: f64,
    /// Median iterations.
    pub iterations_median: f64,
    /// Solves whose solution needed a soft-constraint slack above 1e-6.
    pub soft_slack_events: u64,
    /// The largest slack any solution needed, in its row's unit (N, N m, m/s, rad/s or m).
    pub max_slack: f64,
    /// The backend.
    pub solver: &'static str,
}

/// The whole `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Truth model (`nonlinear` / `cw`).
    pub truth: String,
    /// Every servicer docked.
    pub docked_all: bool,
    /// Every servicer was captured.
    pub captured_all: bool,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
    /// Per servicer.
    pub servicers: Vec<ServicerSummary>,
    /// Smallest distance between any two servicers (m); `null` with one servicer.
    pub min_servicer_separation_m: Option<f64>,
    /// Per obstacle: smallest distance to its centre minus its radius (m).
    pub min_obstacle_clearance_m: Vec<f64>,
    /// Smallest `‖r‖ − r_hold(t)` over servicers and time (m).
    pub min_target_clearance_m: f64,
    /// Violation counts.
    pub violations: Violations,
    /// Integrator steps where some command was clipped by the actuator.
    pub saturated_steps: u64,
    /// MPC statistics.
    pub mpc: MpcStats,
    /// Closest approach of every pair of servicers: when and where.
    pub servicer_pairs: Vec<PairSummary>,
    /// Injected faults and what the servicers made of them.
    pub faults: FaultReport,
}

#[derive(Debug, Clone, Default)]
struct MpcAccum {
    solve_us: Vec<f64>,
    assembly_us: Vec<f64>,
    iterations: Vec<f64>,
    failures: u64,
    backend_failures: u64,
    reference: u64,
    shifted: u64,
    zero: u64,
    slack_events: u64,
    max_slack: f64,
}

impl MpcAccum {
    fn add(&mut self, o: &MpcOutcome) {
        self.solve_us.push(o.solve_us);
        self.assembly_us.push(o.assembly_us);
        self.iterations.push(o.qp.iterations as f64);
        if is_failure(o.status) {
            self.failures += 1;
        }
        if o.status != MpcStatus::Solved {
            self.backend_failures += 1;
        }
        match o.status {
            MpcStatus::SolvedReference => self.reference += 1,
            MpcStatus::FallbackShifted => self.shifted += 1,
            MpcStatus::FallbackZero => self.zero += 1,
            MpcStatus::Solved => {
                if o.max_slack > 1e-6 {
                    self.slack_events += 1;
                }
                self.max_slack = self.max_slack.max(o.max_slack);
            }
        }
    }
}

/// Earliest sample time after which `err` stays within `tol` to the end (`None` if the last
/// sample is outside).
fn convergence_time(times: &[f64], err: &[f64], tol: f64) -> Option<f64> {
    let mut t = None;
    for k in (0..err.len()).rev() {
        if err[k].is_finite() && err[k] <= tol {
            t = Some((times[k] * 1e9).round() / 1e9); // k Δt, without the float noise of the product
        } else {
            break;
        }
    }
    t
}

/// Whether one sample lies in the capture envelope, in the port's frame: with `n̂ = r_d/‖r_d‖`
/// the port's axis in LVLH, `e = r − r_d` and `ė = ṙ − ṙ_d`, `|n̂ᵀe| ≤ axial`,
/// `‖e − (n̂ᵀe) n̂‖ ≤ lateral`, the closing speed `−n̂ᵀė ≤ closing`, `‖Δφ‖`, `‖Δω‖` within theirs.
pub fn in_capture_envelope(s: &ServicerSample, c: &CaptureSection) -> bool {
    let rd = s.ref_position_m;
    let n = rd / rd.norm().max(f64::MIN_POSITIVE);
    let e = s.position_m - rd;
    let de = s.velocity_mps - s.ref_velocity_mps;
    let axial = n.dot(&e);
    let lateral = (e - axial * n).norm();
    axial.abs() <= c.axial_m
        && lateral <= c.lateral_m
        && -n.dot(&de) <= c.closing_speed_mps
        && s.att_err_rad <= c.attitude_deg.to_radians()
        && s.angvel_err_radps <= c.rate_radps
}

/// The time of the first sample at which the envelope has held for `dwell_s` (from the first
/// sample of the run of samples inside it), rounded to the MPC grid.
fn capture_time(rows: &[&ServicerSample], c: &CaptureSection) -> Option<f64> {
    let mut since: Option<f64> = None;
    for s in rows {
        if in_capture_envelope(s, c) {
            let t0 = *since.get_or_insert(s.t_s);
            if s.t_s - t0 >= c.dwell_s - 1e-9 {
                return Some((s.t_s * 1e9).round() / 1e9);
            }
        } else {
            since = None;
        }
    }
    None
}

pub(super) fn summarize(
    sc: &Scenario,
    rec: &Recorder,
    acc: &Metrics,
    wall_s: f64,
    faults: FaultReport,
) -> Summary {
    let samples = &rec.samples;
    let mut mpc = MpcAccum::default();
    for o in &rec.outcomes {
        mpc.add(o);
    }
    let ns = sc.servicers.len();
    let tol = &sc.success;
    let end = sc.sim.mpc_steps as f64 * sc.sim.mpc_dt_s;
    let mut servicers = Vec::with_capacity(ns);
    for i in 0..ns {
        let rows: Vec<&ServicerSample> = samples.iter().filter(|s| s.id == i + 1).collect();
        let times: Vec<f64> = rows.iter().map(|s| s.t_s).collect();
        let col = |f: fn(&ServicerSample) -> f64| rows.iter().map(|s| f(s)).collect::<Vec<f64>>();
        let tp = convergence_time(&times, &col(|s| s.pos_err_m), tol.position_tol_m);
        let tv = convergence_time(&times, &col(|s| s.vel_err_mps), tol.velocity_tol_mps);
        let ta = convergence_time(&times, &col(|s| s.att_err_rad), tol.attitude_tol_rad);
        let tw = convergence_time(
            &times,
            &col(|s| s.angvel_err_radps),
            tol.angular_velocity_tol_radps,
        );
        let held = |t: Option<f64>| t.is_some_and(|t| t <= end - 2.0 + 1e-9);
        let last = rows.last();
        let t_capture = capture_time(&rows, &sc.capture);
        servicers.push(ServicerSummary {
            id: i + 1,
            docked: held(tp) && held(tv) && held(ta) && held(tw),
            captured: t_capture.is_some(),
            t_capture_s: t_capture,
            t_pos_conv_s: tp,
            t_vel_conv_s: tv,
            t_att_conv_s: ta,
            t_angvel_conv_s: tw,
            final_pos_err_m: last.map_or(f64::NAN, |s| s.pos_err_m),
            final_vel_err_mps: last.map_or(f64::NAN, |s| s.vel_err_mps),
            final_att_err_rad: last.map_or(f64::NAN, |s| s.att_err_rad),
            final_angvel_err_radps: last.map_or(f64::NAN, |s| s.angvel_err_radps),
            delta_v_mps: acc.delta_v[i],
            max_abs_force_n: acc.max_force[i],
            max_abs_torque_nm: acc.max_torque[i],
            max_abs_velocity_mps: acc.max_vel[i],
            max_abs_angular_velocity_radps: acc.max_angvel[i],
            violations: acc.per_servicer[i],
        });
    }
    let mut servicer_pairs = Vec::with_capacity(acc.pairs.len());
    let mut k = 0;
    for i in 0..ns {
        for j in i + 1..ns {
            let (d, t, pi, pj) = acc.pairs[k];
            servicer_pairs.push(PairSummary {
                ids: [i + 1, j + 1],
                min_separation_m: d,
                t_s: t,
                positions_m: [[pi.x, pi.y, pi.z], [pj.x, pj.y, pj.z]],
                violations: acc.pair_violations.get(k).copied().unwrap_or(0),
            });
            k += 1;
        }
    }
    let solver = sc.controller.solver.as_str();
    Summary {
        scenario: sc.name.clone(),
        truth: match sc.sim.truth {
            crate::scenario::TruthKind::Nonlinear => "nonlinear".into(),
            crate::scenario::TruthKind::Cw => "cw".into(),
        },
        docked_all: servicers.iter().all(|s| s.docked),
        captured_all: servicers.iter().all(|s| s.captured),
        wall_s,
        servicers,
        min_servicer_separation_m: acc.min_sep.is_finite().then_some(acc.min_sep),
        min_obstacle_clearance_m: acc.min_obstacle.clone(),
        min_target_clearance_m: acc.min_target,
        violations: acc.violations,
        saturated_steps: acc.saturated_steps,
        mpc: MpcStats {
            solves: mpc.solve_us.len() as u64,
            failures: mpc.failures,
            backend_failures: mpc.backend_failures,
            reference_solves: mpc.reference,
            fallback_shifted: mpc.shifted,
            fallback_zero: mpc.zero,
            solve_us_median: quantile(&mpc.solve_us, 0.5).unwrap_or(0.0),
            solve_us_p99: quantile(&mpc.solve_us, 0.99).unwrap_or(0.0),
            solve_us_max: mpc.solve_us.iter().copied().fold(0.0, f64::max),
            assembly_us_median: quantile(&mpc.assembly_us, 0.5).unwrap_or(0.0),
            iterations_median: quantile(&mpc.iterations, 0.5).unwrap_or(0.0),
            soft_slack_events: mpc.slack_events,
            max_slack: mpc.max_slack,
            solver,
        },
        servicer_pairs,
        faults,
    }
}
