//! Neighbours as one servicer knows them: aged messages, and the switch from the paper's
//! stabilized prediction to free drift when a neighbour stops converging.
//!
//! The paper predicts neighbour j by its stabilized error model (`U = 0`) toward its docking
//! port. That holds while j controls. A servicer whose controller has stopped moves by free
//! drift, and predicting it toward its port would aim the collision-avoidance rows at a place
//! it never goes. [`NeighbourTracker`] therefore tests every received state of j against free
//! drift from an earlier one (the *anchor*):
//!
//! ```text
//!   x_pred = Φ_CW(t − t_a) x_a,   ε = max(‖ṙ − ṙ_pred‖ / T, 2 ‖r − r_pred‖ / T²),   T = t − t_a
//! ```
//!
//! `ε` is the mean acceleration that free drift leaves unexplained over the window (the CW
//! transition `Φ_CW` is exact for the CW model; the truth's departure from it is ~1e-7 m/s² at
//! these ranges). A controlling servicer thrusts, tracking its rotating port (the paper's
//! docked servicers need `‖w × (w × r_d)‖ ≈ 0.3 m/s²`), so `ε` exceeds [`DriftDetection::accel_tol_mps2`]
//! and the anchor moves to the new state. Once the window has been free drift for
//! [`DriftDetection::detect_s`], j is flagged `drifting` and the MPC predicts it by `Φ_CW` from its last
//! received state; the flag clears at the first state that free drift does not explain.
//! Averaging over the window (not one step) keeps the test usable with noisy navigation.
//!
//! A message is also aged: without a new one the last is reused and the MPC propagates it by
//! its age (the stabilized model from the target view back-predicted to the send time, or free
//! drift). A neighbour that has sent nothing for longer than [`DriftDetection::silence_s`]
//! (its computer or its navigation may have died, or its link) is predicted by free drift from
//! its last message, the passively safe assumption about a vehicle that may no longer control,
//! until it is heard again.

use nalgebra::{Matrix3, Matrix6, Vector6};

use super::NeighbourState;
use crate::control::model::{zoh, Mat12, Mat12x6};

/// The CW free motion (no thrust) of a relative state `[r, ṙ]` over whole MPC periods.
#[derive(Debug, Clone)]
pub struct FreeDrift {
    dt_s: f64,
    /// `Φ(Δt)^k`, k = 0 … `cached`.
    pow: Vec<Matrix6<f64>>,
}

impl FreeDrift {
    /// The CW transition for `r̈ = A_v ṙ + A_r r` and period `dt_s`, with powers cached up to
    /// `cache` periods.
    pub fn new(a_v: &Matrix3<f64>, a_r: &Matrix3<f64>, dt_s: f64, cache: usize) -> Self {
        let mut a = Mat12::zeros();
        a.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(a_r);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(a_v);
        let (ad, _) = zoh(&a, &Mat12x6::zeros(), dt_s);
        let phi: Matrix6<f64> = ad.fixed_view::<6, 6>(0, 0).into_owned();
        let mut pow = Vec::with_capacity(cache + 1);
        pow.push(Matrix6::identity());
        for k in 1..=cache {
            let next = phi * pow[k - 1];
            pow.push(next);
        }
        Self { dt_s, pow }
    }

    /// The period `Δt` (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// `Φ(Δt)^k`.
    pub fn power(&self, k: usize) -> Matrix6<f64> {
        if let Some(p) = self.pow.get(k) {
            return *p;
        }
        // Repeated squaring beyond the cache.
        let mut result = Matrix6::identity();
        let mut base = self.pow[1.min(self.pow.len() - 1)];
        let mut e = k;
        while e > 0 {
            if e & 1 == 1 {
                result *= base;
            }
            base = base * base;
            e >>= 1;
        }
        result
    }

    /// Whole periods in `span_s` (at least 0).
    pub fn steps(&self, span_s: f64) -> usize {
        let s = (span_s / self.dt_s).round();
        if s.is_finite() && s > 0.0 {
            s.min(1.0e9) as usize
        } else {
            0
        }
    }
}

/// When a neighbour counts as drifting: its received states are explained by CW free drift,
/// to a mean acceleration residual `ε ≤ accel_tol_mps2`, over a window of at least
/// `detect_s` (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftDetection {
    /// Free-drift residual threshold (m/s²).
    pub accel_tol_mps2: f64,
    /// How long a neighbour must look like free drift to be predicted by it (s).
    pub detect_s: f64,
    /// How long a neighbour may be silent before it is predicted by free drift (s).
    pub silence_s: f64,
}

/// What changed in a tracker's judgement at one update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackerEvent {
    /// The neighbour's states are free drift: it is now predicted by free drift.
    DriftDetected,
    /// The neighbour thrusts again: back to its stabilized model.
    DriftCleared,
    /// Nothing heard from the neighbour for `silence_s`: it is predicted by free drift.
    Silent,
    /// A message from a silent neighbour arrived.
    Heard,
}

/// What changed at one tracker update: at most a silence change and a drift change.
pub type TrackerEvents = [Option<TrackerEvent>; 2];

/// One neighbour slot of one servicer.
#[derive(Debug, Clone, Default)]
pub struct NeighbourTracker {
    /// Last accepted message and its send time (s).
    last: Option<(NeighbourState, f64)>,
    /// Start of the current free-drift window: `[r, ṙ]` and its send time.
    anchor: Option<(Vector6<f64>, f64)>,
    drifting: bool,
    silent: bool,
    /// Messages dropped because a number in them was not finite.
    pub rejected: u64,
}

fn finite(m: &NeighbourState) -> bool {
    m.position_m.iter().all(|v| v.is_finite())
        && m.velocity_mps.iter().all(|v| v.is_finite())
        && m.docking_port_m.iter().all(|v| v.is_finite())
        && m.aim_m.iter().all(|v| v.is_finite())
        && m.age_s.is_finite()
        && m.age_s >= 0.0
}

impl NeighbourTracker {
    /// Take this step's message (`None`: none arrived) at time `now_s`, and return the state
    /// the MPC should use: the newest message, aged to `now_s`, flagged `drifting` if it is
    /// drifting or silent; and what changed.
    pub fn update(
        &mut self,
        now_s: f64,
        msg: Option<&NeighbourState>,
        drift: &FreeDrift,
        detect: &DriftDetection,
    ) -> (Option<NeighbourState>, TrackerEvents) {
        let mut event = None;
        if let Some(m) = msg {
            if !finite(m) {
                self.rejected += 1;
            } else {
                let sent = now_s - m.age_s;
                let newer = self.last.is_none_or(|(_, t)| sent > t + 1e-9);
                if newer {
                    self.last = Some((*m, sent));
                    event = self.check_drift(m, sent, drift, detect);
                }
            }
        }
        let mut heard = None;
        if let Some((_, sent)) = self.last {
            let silent = now_s - sent > detect.silence_s + 1e-9;
            if silent != self.silent {
                self.silent = silent;
                heard = Some(if silent {
                    TrackerEvent::Silent
                } else {
                    TrackerEvent::Heard
                });
            }
        }
        let out = self.last.map(|(m, sent)| NeighbourState {
            age_s: (now_s - sent).max(0.0),
            drifting: self.drifting || self.silent,
            ..m
        });
        (out, [heard, event])
    }

    /// Whether nothing has been heard from the neighbour for longer than `silence_s`.
    pub fn silent(&self) -> bool {
        self.silent
    }

    /// Whether the neighbour is now predicted by free drift.
    pub fn drifting(&self) -> bool {
        self.drifting
    }

    fn check_drift(
        &mut self,
        m: &NeighbourState,
        sent: f64,
        drift: &FreeDrift,
        detect: &DriftDetection,
    ) -> Option<TrackerEvent> {
        let mut x = Vector6::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&m.position_m);
        x.fixed_rows_mut::<3>(3).copy_from(&m.velocity_mps);
        let Some((xa, ta)) = self.anchor else {
            self.anchor = Some((x, sent));
            return None;
        };
        let span = sent - ta;
        let steps = drift.steps(span);
        if steps == 0 {
            return None;
        }
        let t = steps as f64 * drift.dt_s();
        let e = x - drift.power(steps) * xa;
        let resid =
            (e.fixed_rows::<3>(3).norm() / t).max(2.0 * e.fixed_rows::<3>(0).norm() / (t * t));
        if resid <= detect.accel_tol_mps2 {
            if !self.drifting && t >= detect.detect_s - 1e-9 {
                self.drifting = true;
                return Some(TrackerEvent::DriftDetected);
            }
            None
        } else {
            self.anchor = Some((x, sent));
            if self.drifting {
                self.drifting = false;
                return Some(TrackerEvent::DriftCleared);
            }
            None
        }
    }
}
