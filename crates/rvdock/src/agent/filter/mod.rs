//! The on-board navigation filter: raw sensors in, the estimate the controller uses out.
//!
//! With `[navigation] filter = "kalman"` a servicer's sensors deliver raw measurements at
//! their own rates (the relative navigation, the gyro, the star tracker and the target pose
//! sensor; [`crate::agent::Measurements`]), each taken `latency` before it arrives, and the
//! agent runs three filters at the control rate (`docs/robust-gnc.md`, § Navigation filter):
//!
//! - [`translation`]: a Kalman filter of the relative position and velocity on the
//!   controller's CW model, driven by the commanded acceleration (the saturated body force
//!   the actuators report, over the nominal mass, rotated by the estimated attitude), with a
//!   body-frame acceleration bias and per-axis scale factors (mass and thrust-scale errors);
//! - [`attitude`]: a multiplicative EKF of the own attitude and rate (star tracker and gyro)
//!   on the nominal vehicle's Euler equation and the applied torque, with an
//!   angular-acceleration bias and per-axis scale factors (inertia and torque-scale errors);
//! - [`target`]: a multiplicative EKF of the target's attitude, rate and rate derivative
//!   from the pose sensor alone, initialized from its first two fixes.
//!
//! The orbit knowledge (the LVLH frame) is taken as it comes (exact, every tick in rvdock's
//! plant); between two frames it is predicted at constant `ω̇_O`.
//!
//! # Latency
//!
//! A measurement taken at `t − latency` that arrives at `t` updates the state of `t −
//! latency`, and the filter is propagated again to `t` with the inputs it stored
//! ([`history`]: a bounded ring of past states, inputs and measurements; nothing allocates
//! after set-up). A measurement's age is [`crate::agent::Measurements::relative_age_s`] and
//! its siblings, or, when it does not say, its sensor's configured latency.
//!
//! # Status
//!
//! - [`NavStatus::Lost`] until every filter has its first state (the target's needs two
//!   pose fixes), and when the relative navigation has been overdue for longer than
//!   `[fdir] max_dead_reckon_s`: no estimate, zero command, MPC idle.
//! - [`NavStatus::Rejected`] at a tick where a measurement held a NaN or an infinity: it is
//!   discarded (the others of the tick are used).
//! - [`NavStatus::DeadReckoned`] while some sensor is overdue: a measurement it should have
//!   delivered by now has not come; the filter propagates without it.
//! - [`NavStatus::Measured`] otherwise (between two fixes of a healthy sensor the filter
//!   propagates, which is its normal operation).
//!
//! A sensor is overdue by `t_since − (T − h)`, with `t_since` the time since its last valid
//! measurement arrived, `T` its period and `h` the control step: `h` at the tick a fix was
//! due and did not come. For a sensor read at every tick this is the dead-reckoning time of
//! the [guard](crate::agent::NavGuard).

pub mod attitude;
pub mod history;
mod linalg;
pub mod target;
pub mod translation;

use nalgebra::{Matrix3, Rotation3, Vector3};

pub use attitude::{AttitudeInput, AttitudeMeas, AttitudeModel, AttitudeState, AttitudeTuning};
pub use history::Innovation;
pub use target::{TargetModel, TargetState, TargetTuning};
pub use translation::{
    RelativeFix, TranslationInput, TranslationModel, TranslationState, TranslationTuning,
};

use history::Delayed;
use linalg::sigma_max;

use super::nav::{Measurement, Measurements, NavStatus};
use crate::control::{InnerLoop, OwnState, TargetView};
use crate::math::{so3, LvlhFrame};

/// One of the servicer's sensors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    /// Relative navigation: `r`, `ṙ` in LVLH.
    Relative,
    /// Gyro: `ω`.
    Gyro,
    /// Star tracker: `R`.
    StarTracker,
    /// Target pose sensor: `R_d`.
    TargetPose,
}

impl Sensor {
    /// Every sensor, in the order of [`SensorTimings::get`].
    pub const ALL: [Sensor; 4] = [
        Sensor::Relative,
        Sensor::Gyro,
        Sensor::StarTracker,
        Sensor::TargetPose,
    ];

    fn index(self) -> usize {
        self as usize
    }
}

/// When one sensor delivers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorTiming {
    /// Time between two measurements (s).
    pub period_s: f64,
    /// Time from taking a measurement to its arrival (s).
    pub latency_s: f64,
}

/// The timing of every sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorTimings {
    /// Relative navigation.
    pub relative: SensorTiming,
    /// Gyro.
    pub gyro: SensorTiming,
    /// Star tracker.
    pub star_tracker: SensorTiming,
    /// Target pose sensor.
    pub target_pose: SensorTiming,
}

impl SensorTimings {
    /// The timing of `s`.
    pub fn get(&self, s: Sensor) -> &SensorTiming {
        match s {
            Sensor::Relative => &self.relative,
            Sensor::Gyro => &self.gyro,
            Sensor::StarTracker => &self.star_tracker,
            Sensor::TargetPose => &self.target_pose,
        }
    }
}

/// Everything the filter is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterSettings {
    /// The control step `h` (s): the agent is driven at it.
    pub dt_s: f64,
    /// When each sensor delivers.
    pub timing: SensorTimings,
    /// The translation filter.
    pub translation: TranslationTuning,
    /// The own-attitude filter.
    pub attitude: AttitudeTuning,
    /// The target filter (its `dt_s` is set from [`FilterSettings::dt_s`]).
    pub target: TargetTuning,
}

/// The 1-σ of the navigation estimate, each along the worst direction of its 3×3 covariance
/// block (`sqrt(λ_max)`: a sphere of radius `k σ` holds the `k`-σ ellipsoid).
///
/// With `filter = "none"` these are the configured 1-σ of the raw sensors (the guard passes
/// the measurement through), and the biases are 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct NavSigmas {
    /// Relative position (m).
    pub position_m: f64,
    /// Relative velocity (m/s).
    pub velocity_mps: f64,
    /// Own attitude (rad).
    pub attitude_rad: f64,
    /// Own body rate (rad/s).
    pub angular_velocity_radps: f64,
    /// Target attitude (rad).
    pub target_attitude_rad: f64,
    /// Target body rate (rad/s).
    pub target_angular_velocity_radps: f64,
    /// Body-frame acceleration bias (m/s²).
    pub acceleration_bias_mps2: f64,
    /// Angular-acceleration bias (rad/s²).
    pub angular_acceleration_bias_radps2: f64,
}

/// The three filters of one servicer and the bookkeeping of its sensors.
#[derive(Debug, Clone)]
pub struct NavFilter {
    settings: FilterSettings,
    mass_kg: f64,
    max_dead_reckon_s: f64,
    translation: Delayed<TranslationModel>,
    attitude: Delayed<AttitudeModel>,
    target: Delayed<TargetModel>,
    lvlh: Option<LvlhFrame>,
    /// Per sensor, the time since its last valid measurement arrived (s).
    since_valid_s: [f64; 4],
    estimate: Option<Measurement>,
    status: NavStatus,
}

/// Ticks of `s` seconds at step `dt_s`.
fn ticks(s: f64, dt_s: f64) -> u64 {
    (s / dt_s).round().max(0.0) as u64
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn finite_r(r: &Rotation3<f64>) -> bool {
    r.matrix().iter().all(|x| x.is_finite())
}

/// The LVLH frame `dt_s` later at constant `ω̇_O` (as [`TargetView::predict`]).
fn predict_lvlh(l: &LvlhFrame, dt_s: f64) -> LvlhFrame {
    let th = l.omega_radps * dt_s + 0.5 * l.omega_dot_radps2 * dt_s * dt_s;
    LvlhFrame {
        r_oi: so3::exp(&(-th)) * l.r_oi,
        omega_radps: l.omega_radps + l.omega_dot_radps2 * dt_s,
        omega_dot_radps2: l.omega_dot_radps2,
    }
}

impl NavFilter {
    /// The filter of a servicer whose nominal vehicle and CW model are `inner`.
    pub fn new(settings: FilterSettings, inner: &InnerLoop, max_dead_reckon_s: f64) -> Self {
        let dt = settings.dt_s;
        let cap = |s: &[&SensorTiming]| {
            s.iter().map(|t| ticks(t.latency_s, dt)).max().unwrap_or(0) as usize + 1
        };
        let tm = &settings.timing;
        let mut target = settings.target;
        target.dt_s = dt;
        Self {
            translation: Delayed::new(
                TranslationModel::new(&inner.a_v, &inner.a_r, settings.translation, dt),
                cap(&[&tm.relative]),
            ),
            attitude: Delayed::new(
                AttitudeModel::new(
                    &inner.inertia_kgm2,
                    &inner.angular_momentum,
                    settings.attitude,
                ),
                cap(&[&tm.gyro, &tm.star_tracker]),
            ),
            target: Delayed::new(TargetModel::new(target), cap(&[&tm.target_pose])),
            settings,
            mass_kg: inner.mass_kg,
            max_dead_reckon_s,
            lvlh: None,
            since_valid_s: [0.0; 4],
            estimate: None,
            status: NavStatus::Lost,
        }
    }

    fn age_ticks(&self, age_s: Option<f64>, s: Sensor) -> u64 {
        let age = age_s
            .filter(|a| a.is_finite() && *a >= 0.0)
            .unwrap_or(self.settings.timing.get(s).latency_s);
        ticks(age, self.settings.dt_s)
    }

    /// How long sensor `s` has been overdue (s; ≤ 0: not overdue).
    pub fn overdue_s(&self, s: Sensor) -> f64 {
        let t = self.settings.timing.get(s);
        self.since_valid_s[s.index()] - (t.period_s - self.settings.dt_s)
    }

    /// Take one control tick's measurements and return the status and the estimate the
    /// controller may use (`None`: none).
    pub fn update(&mut self, m: &Measurements) -> (NavStatus, Option<Measurement>) {
        let mut rejected = false;
        if let Some(l) = m.lvlh {
            if finite_r(&l.r_oi) && finite3(&l.omega_radps) && finite3(&l.omega_dot_radps2) {
                self.lvlh = Some(l);
            } else {
                rejected = true;
            }
        }
        if m.position_m.is_some() || m.velocity_mps.is_some() {
            let ok = m.position_m.is_none_or(|v| finite3(&v))
                && m.velocity_mps.is_none_or(|v| finite3(&v));
            if ok {
                let age = self.age_ticks(m.relative_age_s, Sensor::Relative);
                let fix = RelativeFix {
                    position_m: m.position_m,
                    velocity_mps: m.velocity_mps,
                };
                if self.translation.add(fix, age) {
                    self.since_valid_s[Sensor::Relative.index()] = 0.0;
                }
            } else {
                rejected = true;
            }
        }
        if let Some(w) = m.angular_velocity_radps {
            if finite3(&w) {
                let age = self.age_ticks(m.angular_velocity_age_s, Sensor::Gyro);
                if self.attitude.add(AttitudeMeas::Gyro(w), age) {
                    self.since_valid_s[Sensor::Gyro.index()] = 0.0;
                }
            } else {
                rejected = true;
            }
        }
        if let Some(r) = m.attitude {
            if finite_r(&r) {
                let age = self.age_ticks(m.attitude_age_s, Sensor::StarTracker);
                if self.attitude.add(AttitudeMeas::StarTracker(r), age) {
                    self.since_valid_s[Sensor::StarTracker.index()] = 0.0;
                }
            } else {
                rejected = true;
            }
        }
        if let Some(r) = m.target_attitude {
            if finite_r(&r) {
                let age = self.age_ticks(m.target_attitude_age_s, Sensor::TargetPose);
                if self.target.add(r, age) {
                    self.since_valid_s[Sensor::TargetPose.index()] = 0.0;
                }
            } else {
                rejected = true;
            }
        }
        self.translation.resolve();
        self.attitude.resolve();
        self.target.resolve();

        let estimate = self.compose();
        let h = self.settings.dt_s;
        let lost = self.overdue_s(Sensor::Relative) > self.max_dead_reckon_s + 1e-9;
        self.status = if estimate.is_none() || lost {
            NavStatus::Lost
        } else if rejected {
            NavStatus::Rejected
        } else if Sensor::ALL.iter().any(|&s| self.overdue_s(s) > 0.5 * h) {
            NavStatus::DeadReckoned
        } else {
            NavStatus::Measured
        };
        self.estimate = if self.status == NavStatus::Lost {
            None
        } else {
            estimate
        };
        (self.status, self.estimate)
    }

    fn compose(&self) -> Option<Measurement> {
        let tr = self.translation.current()?;
        let at = self.attitude.current()?;
        let tg = self.target.current()?;
        let lvlh = self.lvlh?;
        Some((
            OwnState {
                position_m: tr.position_m(),
                velocity_mps: tr.velocity_mps(),
                attitude: at.attitude,
                angular_velocity_radps: at.angular_velocity_radps,
            },
            TargetView {
                attitude: tg.attitude,
                angular_velocity_radps: tg.angular_velocity_radps,
                angular_acceleration_radps2: tg.angular_acceleration_radps2,
                lvlh,
            },
        ))
    }

    /// Propagate every filter by `dt_s` under the applied (saturated) body force and torque.
    pub fn propagate(
        &mut self,
        force_body_n: &Vector3<f64>,
        torque_body_nm: &Vector3<f64>,
        dt_s: f64,
    ) {
        let r_oi = self.lvlh.map_or_else(Rotation3::identity, |l| l.r_oi);
        let r = self
            .attitude
            .current()
            .map_or_else(Rotation3::identity, |a| a.attitude);
        let r_oc: Matrix3<f64> = (r_oi * r).into_inner();
        self.translation.advance(TranslationInput {
            r_oc,
            u_mps2: force_body_n / self.mass_kg,
            dt_s,
        });
        self.attitude.advance(AttitudeInput {
            torque_nm: *torque_body_nm,
            dt_s,
        });
        self.target.advance(dt_s);
        self.lvlh = self.lvlh.map(|l| predict_lvlh(&l, dt_s));
        for s in self.since_valid_s.iter_mut() {
            *s += dt_s;
        }
    }

    /// The status of the last update.
    pub fn status(&self) -> NavStatus {
        self.status
    }

    /// The translation filter's state at the last update (`None` before its first fix).
    /// Like every state accessor it is the estimate of the tick of the last
    /// [`NavFilter::update`] ([`NavFilter::update_tick`]), which is also the time of
    /// [`crate::agent::Agent::estimate`]: the propagation after it does not change it.
    pub fn translation(&self) -> Option<&TranslationState> {
        self.translation.posterior().map(|(_, x)| x)
    }

    /// The own-attitude filter's state at the last update.
    pub fn attitude(&self) -> Option<&AttitudeState> {
        self.attitude.posterior().map(|(_, x)| x)
    }

    /// The target filter's state at the last update.
    pub fn target(&self) -> Option<&TargetState> {
        self.target.posterior().map(|(_, x)| x)
    }

    /// The translation filter's covariance at the last update, `[r, ṙ, b, s, θ]`.
    pub fn translation_covariance(&self) -> Option<translation::Mat15> {
        self.translation()
            .map(|x| self.translation.model.covariance(x))
    }

    /// The own-attitude filter's covariance at the last update, `[δθ, δω, δb, δs_J, δs_τ,
    /// δθ_τ]`.
    pub fn attitude_covariance(&self) -> Option<attitude::Mat18> {
        self.attitude().map(|x| x.p)
    }

    /// The target filter's covariance at the last update, `[δθ, δω, δα]`.
    pub fn target_covariance(&self) -> Option<target::Mat9> {
        self.target().map(|x| self.target.model.covariance(x))
    }

    /// The tick of the last update (control steps since the start).
    pub fn update_tick(&self) -> Option<u64> {
        self.translation.posterior().map(|(k, _)| k)
    }

    /// The innovations of the measurements first used at the last update: (sensor, NIS).
    pub fn innovations(&self) -> impl Iterator<Item = (Sensor, &Innovation)> {
        let tr = self
            .translation
            .innovations()
            .map(|i| (Sensor::Relative, i));
        let at = self.attitude.innovations().map(|i| {
            let s = if i.slot == 0 {
                Sensor::StarTracker
            } else {
                Sensor::Gyro
            };
            (s, i)
        });
        let tg = self.target.innovations().map(|i| (Sensor::TargetPose, i));
        tr.chain(at).chain(tg)
    }

    /// The current tick: control steps propagated since the start.
    pub fn tick(&self) -> u64 {
        self.translation.now()
    }

    /// Measurements dropped because they were older than the filter keeps its past.
    pub fn too_old(&self) -> u64 {
        self.translation.too_old + self.attitude.too_old + self.target.too_old
    }

    /// The body-frame acceleration bias: the modelled delivered acceleration minus the
    /// commanded `f/m` (m/s²; 0 before the first fix).
    pub fn acceleration_bias_mps2(&self) -> Vector3<f64> {
        self.translation()
            .map_or_else(Vector3::zeros, |t| t.bias_mps2())
    }

    /// The angular-acceleration bias: the modelled `ω̇` minus the nominal `J⁻¹(τ − ω × L)`
    /// (rad/s², body; 0 before the first fix).
    pub fn angular_acceleration_bias_radps2(&self) -> Vector3<f64> {
        self.attitude()
            .map_or_else(Vector3::zeros, |a| self.attitude.model.total_bias_radps2(a))
    }

    /// The covariance of [`NavFilter::acceleration_bias_mps2`] ((m/s²)², body; `None`
    /// before the first fix).
    pub fn acceleration_bias_covariance(&self) -> Option<Matrix3<f64>> {
        self.translation()
            .map(|x| self.translation.model.bias_covariance(x))
    }

    /// The covariance of [`NavFilter::angular_acceleration_bias_radps2`] ((rad/s²)², body;
    /// `None` before the first fix).
    pub fn angular_acceleration_bias_covariance(&self) -> Option<Matrix3<f64>> {
        self.attitude()
            .map(|a| self.attitude.model.total_bias_covariance(a))
    }

    /// The 1-σ of the estimate (infinite for a filter that has no state yet).
    pub fn sigmas(&self) -> NavSigmas {
        let blk = |p: &dyn Fn(usize, usize) -> f64, off: usize| {
            sigma_max(&Matrix3::from_fn(|i, j| p(off + i, off + j)))
        };
        let inf = f64::INFINITY;
        let (pos, vel, ab) = match (self.translation_covariance(), self.translation()) {
            (Some(p), Some(t)) => (
                blk(&|i, j| p[(i, j)], 0),
                blk(&|i, j| p[(i, j)], 3),
                sigma_max(&self.translation.model.bias_covariance(t)),
            ),
            _ => (inf, inf, inf),
        };
        let (att, rate, wb) = match self.attitude() {
            Some(a) => (
                blk(&|i, j| a.p[(i, j)], 0),
                blk(&|i, j| a.p[(i, j)], 3),
                sigma_max(&self.attitude.model.total_bias_covariance(a)),
            ),
            None => (inf, inf, inf),
        };
        let (tatt, trate) = match self.target_covariance() {
            Some(p) => (blk(&|i, j| p[(i, j)], 0), blk(&|i, j| p[(i, j)], 3)),
            None => (inf, inf),
        };
        NavSigmas {
            position_m: pos,
            velocity_mps: vel,
            attitude_rad: att,
            angular_velocity_radps: rate,
            target_attitude_rad: tatt,
            target_angular_velocity_radps: trate,
            acceleration_bias_mps2: ab,
            angular_acceleration_bias_radps2: wb,
        }
    }
}

/// How a servicer navigates ([`crate::agent::AgentConfig::navigation`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavigationSettings {
    /// `None`: the complete navigation solution through the guard (`filter = "none"`);
    /// `Some`: the raw sensors through the Kalman filter.
    pub filter: Option<FilterSettings>,
    /// The configured 1-σ of the raw sensors, per axis (what
    /// [`crate::agent::Agent::nav_sigmas`] reports with the guard; the biases 0).
    pub sensor_sigmas: NavSigmas,
}
