//! The servicer's navigation: what its sensors deliver ([`Measurements`]), and the guard that
//! keeps any missing or non-finite measurement from reaching the controller.
//!
//! Every measurement of the own state and of the target passes through [`NavGuard::update`]
//! before the inner loop or the MPC sees it:
//!
//! - a finite measurement is used as it is ([`NavStatus::Measured`]) and becomes the estimate;
//! - a missing one ([`NavStatus::DeadReckoned`]) or one holding a NaN or an infinity
//!   ([`NavStatus::Rejected`]) is replaced by the estimate, dead-reckoned from the last valid
//!   measurement with the servicer's own model and the inputs it commanded
//!   ([`NavGuard::propagate`]): translation by the CW equations `r̈ = A_v ṙ + A_r r + R_OI R f/m`,
//!   attitude by `Ṙ = R ω^×`, `J ω̇ = τ − ω × L` (its nominal `J`, `L`), and the target and LVLH
//!   frame by [`TargetView::predict`] (constant rates, as along the MPC horizon);
//! - once the estimate is older than `max_dead_reckon_s`, there is none
//!   ([`NavStatus::Lost`]): the servicer then commands zero force and torque (it drifts, which
//!   is passively safe against a wrong command) and its MPC stays idle until a valid
//!   measurement returns.
//!
//! In rvdock's plant, dead reckoning is nearly exact (no disturbance, the controller knows its
//! own mass properties); on a real vehicle its error grows with the dropout, which is what
//! `max_dead_reckon_s` bounds.

use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::{InnerLoop, OwnState, TargetView};
use crate::math::{so3, LvlhFrame};

/// What one servicer's sensors deliver at one control tick. A field is `None` when that
/// sensor delivered nothing at this tick.
///
/// The fields are the relative navigation of the servicer (its position and velocity in the
/// target's LVLH frame, which is the relative state of the target seen from the servicer),
/// its own attitude and body rate, the target's attitude and rate as seen by its pose
/// sensor, and its orbit knowledge (the LVLH frame). Attitudes are body → ECI, rates in the
/// own body frame.
///
/// With `[navigation] filter = "none"` a tick delivers the complete navigation solution or
/// nothing. With `filter = "kalman"` each sensor delivers at its own rate: the relative
/// navigation `position_m` and `velocity_mps`, the gyro `angular_velocity_radps`, the star
/// tracker `attitude`, the pose sensor `target_attitude` (the target's rate and its derivative
/// are not measured), each with its age; the LVLH frame every tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Measurements {
    /// `r` in LVLH (m).
    pub position_m: Option<Vector3<f64>>,
    /// `ṙ` in LVLH, rotating-frame derivative (m/s).
    pub velocity_mps: Option<Vector3<f64>>,
    /// `R`: own body → ECI.
    pub attitude: Option<Rotation3<f64>>,
    /// `ω` (rad/s, own body).
    pub angular_velocity_radps: Option<Vector3<f64>>,
    /// `R_d`: target body → ECI.
    pub target_attitude: Option<Rotation3<f64>>,
    /// `ω_d` (rad/s, target body).
    pub target_angular_velocity_radps: Option<Vector3<f64>>,
    /// `ω̇_d` (rad/s², target body).
    pub target_angular_acceleration_radps2: Option<Vector3<f64>>,
    /// The LVLH frame: `R_OI`, `ω_O`, `ω̇_O`.
    pub lvlh: Option<LvlhFrame>,
    /// How long before its arrival the relative navigation took `position_m` and
    /// `velocity_mps` (s). `None`: its configured latency. Used by the navigation filter
    /// ([`crate::agent::filter`]); the guard of `filter = "none"` ignores every age.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_age_s: Option<f64>,
    /// How long before its arrival the gyro took `angular_velocity_radps` (s). `None`: its
    /// configured latency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angular_velocity_age_s: Option<f64>,
    /// How long before its arrival the star tracker took `attitude` (s). `None`: its
    /// configured latency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude_age_s: Option<f64>,
    /// How long before its arrival the pose sensor took `target_attitude` (s). `None`: its
    /// configured latency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_attitude_age_s: Option<f64>,
}

impl Measurements {
    /// A complete measurement of the own state and of the target.
    pub fn complete(own: &OwnState, target: &TargetView) -> Self {
        Self {
            position_m: Some(own.position_m),
            velocity_mps: Some(own.velocity_mps),
            attitude: Some(own.attitude),
            angular_velocity_radps: Some(own.angular_velocity_radps),
            target_attitude: Some(target.attitude),
            target_angular_velocity_radps: Some(target.angular_velocity_radps),
            target_angular_acceleration_radps2: Some(target.angular_acceleration_radps2),
            lvlh: Some(target.lvlh),
            ..Self::default()
        }
    }

    /// No sensor delivered anything.
    pub fn none() -> Self {
        Self::default()
    }

    /// The own state and target view, when every field is present.
    pub fn solution(&self) -> Option<Measurement> {
        Some((
            OwnState {
                position_m: self.position_m?,
                velocity_mps: self.velocity_mps?,
                attitude: self.attitude?,
                angular_velocity_radps: self.angular_velocity_radps?,
            },
            TargetView {
                attitude: self.target_attitude?,
                angular_velocity_radps: self.target_angular_velocity_radps?,
                angular_acceleration_radps2: self.target_angular_acceleration_radps2?,
                lvlh: self.lvlh?,
            },
        ))
    }
}

/// What the guard made of one measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavStatus {
    /// A valid measurement, used as it is.
    Measured,
    /// No measurement: the dead-reckoned estimate is used.
    DeadReckoned,
    /// A measurement with a non-finite number, discarded: the dead-reckoned estimate is used.
    Rejected,
    /// No valid estimate: zero command, MPC idle.
    Lost,
}

impl NavStatus {
    /// The name written to `trajectory.csv` and the event log.
    pub fn as_str(self) -> &'static str {
        match self {
            NavStatus::Measured => "measured",
            NavStatus::DeadReckoned => "dead_reckoned",
            NavStatus::Rejected => "rejected",
            NavStatus::Lost => "lost",
        }
    }
}

/// A navigation solution: the own state and the target view.
pub type Measurement = (OwnState, TargetView);

/// `true` when every number in `m` is finite.
pub fn is_finite(m: &Measurement) -> bool {
    let (own, view) = m;
    let fin = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    let fin_r = |r: &Rotation3<f64>| r.matrix().iter().all(|x| x.is_finite());
    fin(&own.position_m)
        && fin(&own.velocity_mps)
        && fin_r(&own.attitude)
        && fin(&own.angular_velocity_radps)
        && fin_r(&view.attitude)
        && fin(&view.angular_velocity_radps)
        && fin(&view.angular_acceleration_radps2)
        && fin_r(&view.lvlh.r_oi)
        && fin(&view.lvlh.omega_radps)
        && fin(&view.lvlh.omega_dot_radps2)
}

/// The guard of one servicer.
#[derive(Debug, Clone)]
pub struct NavGuard {
    inner: InnerLoop,
    inertia_inv: nalgebra::Matrix3<f64>,
    max_dead_reckon_s: f64,
    estimate: Option<Measurement>,
    /// The step that [`NavGuard::propagate`] was given and that `estimate` has not yet been
    /// advanced over: the body force (N), torque (N m) and step (s). It is applied when the
    /// estimate is next needed, and dropped when a valid measurement replaces the estimate
    /// first (at every tick when the sensors deliver at every tick).
    pending: Option<(Vector3<f64>, Vector3<f64>, f64)>,
    /// Time since the last valid measurement (s).
    since_valid_s: f64,
    status: NavStatus,
}

impl NavGuard {
    /// A guard for a servicer whose nominal vehicle is `inner`.
    pub fn new(inner: InnerLoop, max_dead_reckon_s: f64) -> Self {
        Self {
            inertia_inv: inner
                .inertia_kgm2
                .try_inverse()
                .unwrap_or_else(nalgebra::Matrix3::identity),
            inner,
            max_dead_reckon_s,
            estimate: None,
            pending: None,
            since_valid_s: 0.0,
            status: NavStatus::Lost,
        }
    }

    /// Take this step's measurement (`None`: none came) and return what the controller may
    /// use (`None`: nothing; command zero).
    pub fn update(&mut self, meas: Option<Measurement>) -> (NavStatus, Option<Measurement>) {
        let status = match meas {
            Some(m) if is_finite(&m) => {
                self.pending = None;
                self.estimate = Some(m);
                self.since_valid_s = 0.0;
                NavStatus::Measured
            }
            Some(_) => NavStatus::Rejected,
            None => NavStatus::DeadReckoned,
        };
        if status != NavStatus::Measured {
            self.advance_pending();
        }
        let status = if status != NavStatus::Measured
            && (self.estimate.is_none() || self.since_valid_s > self.max_dead_reckon_s + 1e-9)
        {
            NavStatus::Lost
        } else {
            status
        };
        self.status = status;
        let est = if status == NavStatus::Lost {
            None
        } else {
            self.estimate
        };
        (status, est)
    }

    /// The status of the last update.
    pub fn status(&self) -> NavStatus {
        self.status
    }

    /// Time since the last valid measurement (s).
    pub fn since_valid_s(&self) -> f64 {
        self.since_valid_s
    }

    /// Advance the estimate by `dt_s` under the body force and torque the servicer applied.
    ///
    /// The estimate is advanced when it is next used, by the next [`NavGuard::update`] that
    /// does not bring a valid measurement (the same operations on the same inputs, so the
    /// same estimate): a valid measurement replaces it whole, and the step is then dropped.
    pub fn propagate(
        &mut self,
        force_body_n: &Vector3<f64>,
        torque_body_nm: &Vector3<f64>,
        dt_s: f64,
    ) {
        self.since_valid_s += dt_s;
        self.advance_pending();
        if self.estimate.is_some() {
            self.pending = Some((*force_body_n, *torque_body_nm, dt_s));
        }
    }

    /// Advances the estimate over the pending step, if there is one.
    fn advance_pending(&mut self) {
        let Some((force_body_n, torque_body_nm, dt_s)) = self.pending.take() else {
            return;
        };
        let Some((own, view)) = self.estimate.as_mut() else {
            return;
        };
        let inner = &self.inner;
        // Translation: constant acceleration over the step.
        let a = view.lvlh.r_oi * (own.attitude * force_body_n) / inner.mass_kg
            + inner.a_v * own.velocity_mps
            + inner.a_r * own.position_m;
        own.position_m += own.velocity_mps * dt_s + 0.5 * a * dt_s * dt_s;
        own.velocity_mps += a * dt_s;
        // Attitude: Euler's equations, then the midpoint rate on SO(3).
        let w0 = own.angular_velocity_radps;
        let w_dot = self.inertia_inv * (torque_body_nm - w0.cross(&inner.angular_momentum));
        let w1 = w0 + w_dot * dt_s;
        own.attitude *= so3::exp(&(0.5 * (w0 + w1) * dt_s));
        own.angular_velocity_radps = w1;
        *view = view.predict(dt_s);
    }
}
