//! `[navigation]`: the servicers' sensors, their navigation filter, and their broadcasts.
//!
//! ```toml
//! [navigation]
//! filter = "kalman"              # "none" (default): the complete navigation solution every
//!                                # integrator step, straight to the guard
//! relative_rate_hz = 10.0        # relative navigation: r and ṙ in LVLH
//! relative_latency_s = 0.0       # taken this long before it arrives
//! gyro_rate_hz = 100.0           # own body rate (default: every integrator step)
//! star_tracker_rate_hz = 10.0    # own attitude
//! target_pose_rate_hz = 10.0     # the target's attitude (its rate is not measured)
//! broadcast_rate_hz = 10.0       # neighbour state messages (default: every MPC tick)
//! broadcast_latency_s = 0.0
//!
//! [navigation.kalman]            # the filter's model (defaults below)
//! accel_bias_walk_mps2_per_sqrt_s = 3e-3
//! ```
//!
//! The noise of each raw measurement is `[dispersion] nav_*` (a Monte Carlo run draws it):
//! `nav_position_m` and `nav_velocity_mps` on the relative navigation, `nav_attitude_rad` on
//! the star tracker and the target pose, `nav_angular_velocity_radps` on the gyro, each the
//! 1-σ of one measurement at its sensor's rate. The filter assumes the 1-σ of
//! `[navigation.kalman]` when given, otherwise those `nav_*` values, otherwise (a `nav_*` of
//! 0) the [`DEFAULT_SIGMAS`]; likewise its priors on the mass, inertia and actuator errors
//! default to the `[dispersion]` ones. Orbit knowledge (the LVLH frame) is exact, every tick.
//!
//! The sensor rates and latencies act with `filter = "kalman"` only (and are only checked
//! then); the broadcast rate and latency act with either filter. `docs/scenarios.md`,
//! § `[navigation]`, is the reference of every field.

use serde::{Deserialize, Serialize};
use std::path::Path;

use super::schema::{DispersionSection, MotionKind};
use super::{Scenario, ScenarioError, SimConfig};
use crate::agent::filter::{
    AttitudeTuning, FilterSettings, NavSigmas, NavigationSettings, SensorTiming, SensorTimings,
    TargetTuning, TranslationTuning,
};

/// The longest sensor latency (s): the filter keeps this much of its past.
pub const MAX_LATENCY_S: f64 = 2.0;
/// The most integrator steps a latency may span.
pub const MAX_LATENCY_STEPS: usize = 10_000;

/// The sensor 1-σ the filter assumes when neither `[navigation.kalman]` nor `[dispersion]`
/// gives one: the paper-mc sensors (relative position m, velocity m/s, star tracker rad,
/// gyro rad/s, target pose rad).
pub const DEFAULT_SIGMAS: [f64; 5] = [0.01, 0.001, 0.001, 0.0005, 0.001];

/// Which navigation the servicers run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterKind {
    /// The complete navigation solution every integrator step, through the guard.
    #[default]
    None,
    /// Raw sensors at their rates through the Kalman filter.
    Kalman,
}

/// `[navigation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavigationSection {
    /// `"none"` or `"kalman"`. Default `"none"`.
    pub filter: FilterKind,
    /// Relative navigation (`r`, `ṙ` in LVLH) rate (Hz); must divide the integrator rate.
    /// Default 10.
    pub relative_rate_hz: f64,
    /// Relative navigation latency (s), a whole number of integrator steps. Default 0.
    pub relative_latency_s: f64,
    /// Gyro rate (Hz); must divide the integrator rate. Default: the integrator rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_rate_hz: Option<f64>,
    /// Gyro latency (s). Default 0.
    pub gyro_latency_s: f64,
    /// Star tracker rate (Hz). Default 10.
    pub star_tracker_rate_hz: f64,
    /// Star tracker latency (s). Default 0.
    pub star_tracker_latency_s: f64,
    /// Target pose sensor rate (Hz). Default 10.
    pub target_pose_rate_hz: f64,
    /// Target pose sensor latency (s). Default 0.
    pub target_pose_latency_s: f64,
    /// Neighbour broadcast rate (Hz); its period must be a whole number of MPC periods.
    /// Default: every MPC tick.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub broadcast_rate_hz: Option<f64>,
    /// Neighbour broadcast latency (s); a message is read at the first MPC tick at or after
    /// its arrival. Default 0.
    pub broadcast_latency_s: f64,
    /// `[navigation.kalman]`: the filter's model. Left out of the TOML written back when at
    /// its defaults.
    #[serde(skip_serializing_if = "KalmanSection::is_default")]
    pub kalman: KalmanSection,
}

impl Default for NavigationSection {
    fn default() -> Self {
        Self {
            filter: FilterKind::None,
            relative_rate_hz: 10.0,
            relative_latency_s: 0.0,
            gyro_rate_hz: None,
            gyro_latency_s: 0.0,
            star_tracker_rate_hz: 10.0,
            star_tracker_latency_s: 0.0,
            target_pose_rate_hz: 10.0,
            target_pose_latency_s: 0.0,
            broadcast_rate_hz: None,
            broadcast_latency_s: 0.0,
            kalman: KalmanSection::default(),
        }
    }
}

impl NavigationSection {
    /// Every field at its default (the section is left out of the TOML written back).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// `[navigation.kalman]`: the model of the navigation filter (`agent::filter`).
///
/// The densities are of white noises: a density `q` adds `q² h` to the variance of the
/// integrated quantity over a step `h` (a random walk of `q` per √s). The fields marked
/// "default: `dispersion.…`" are what the servicers know of their sensors and actuators
/// before the run: by default the Monte Carlo's own dispersions, so that the filter's model
/// is the campaign's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KalmanSection {
    /// 1-σ of a relative position fix, per axis (m). Default: `dispersion.nav_position_m`
    /// (0.01 when that is 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_position_sigma_m: Option<f64>,
    /// 1-σ of a relative velocity fix (m/s). Default: `dispersion.nav_velocity_mps` (0.001).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_velocity_sigma_mps: Option<f64>,
    /// 1-σ of the star tracker (rad). Default: `dispersion.nav_attitude_rad` (0.001).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub star_tracker_sigma_rad: Option<f64>,
    /// 1-σ of the gyro (rad/s). Default: `dispersion.nav_angular_velocity_radps` (0.0005).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_sigma_radps: Option<f64>,
    /// 1-σ of the target pose sensor (rad). Default: `dispersion.nav_attitude_rad` (0.001).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_pose_sigma_rad: Option<f64>,
    /// Prior 1-σ of the mass error, a fraction (1). Default: `dispersion.mass_fraction`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_prior: Option<f64>,
    /// Prior 1-σ of the per-axis force scale errors (1). Default:
    /// `dispersion.actuator_force_scale`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_scale_prior: Option<f64>,
    /// Prior 1-σ of the inertia errors, per principal axis (1). Default:
    /// `dispersion.inertia_fraction`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_prior: Option<f64>,
    /// Prior 1-σ of the per-axis torque scale errors (1). Default:
    /// `dispersion.actuator_torque_scale`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_scale_prior: Option<f64>,
    /// Prior 1-σ per axis of the force and of the torque misalignment (rad). Default:
    /// `dispersion.actuator_misalignment_rad / 3` (the per-axis 1-σ of a rotation of random
    /// axis and an angle uniform in `[0, a]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub misalignment_prior_rad: Option<f64>,
    /// White acceleration noise density, per LVLH axis (m/s² per √Hz): what the model
    /// leaves out (the truth's departure from CW, the attitude error inside `R_OC`). Default
    /// 3e-5.
    pub accel_noise_mps2_per_sqrt_hz: f64,
    /// Random walk of the body-frame acceleration bias (m/s² per √s). Default 0: a constant.
    pub accel_bias_walk_mps2_per_sqrt_s: f64,
    /// Prior 1-σ of the acceleration bias (m/s²). Default 1e-3.
    pub accel_bias_prior_mps2: f64,
    /// White angular-acceleration noise density (rad/s² per √Hz). Default 3e-6.
    pub angular_accel_noise_radps2_per_sqrt_hz: f64,
    /// Random walk of the angular-acceleration bias (rad/s² per √s). Default 0: a constant.
    pub angular_accel_bias_walk_radps2_per_sqrt_s: f64,
    /// Prior 1-σ of the angular-acceleration bias (rad/s²). Default 1e-3.
    pub angular_accel_bias_prior_radps2: f64,
    /// Random walk of every scale factor (mass, force, inertia, torque; 1 per √s). Default 0:
    /// they are constants.
    pub scale_walk_per_sqrt_s: f64,
    /// Random walk of the misalignments (rad per √s). Default 0.
    pub misalignment_walk_rad_per_sqrt_s: f64,
    /// Prior 1-σ of the own body rate before the first gyro measurement (rad/s). Default 1.
    pub angular_velocity_prior_radps: f64,
    /// White angular-acceleration noise density of the target (rad/s² per √Hz). Default 0.
    pub target_rate_noise_radps2_per_sqrt_hz: f64,
    /// Random walk of the target's rate derivative `ω̇_d` (rad/s³ per √Hz). Default: 0 for
    /// a `prescribed` target (its `ω̇_d` is a constant), 1e-2 for a `torque_free` one (its body
    /// rate turns with the nutation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_jerk_noise_radps3_per_sqrt_hz: Option<f64>,
    /// Prior 1-σ of the target's `ω̇_d` (rad/s²). Default: 1e-3 for a `prescribed` target,
    /// 0.05 for a `torque_free` one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_angular_accel_prior_radps2: Option<f64>,
    /// The handover prior of the target's body rate `ω̄_d` (rad/s, target body): what the
    /// phase before the final approach measured of the tumble. Given, the target filter starts
    /// at the first pose fix and the servicer plans from its first tick; left out, the filter
    /// waits for two fixes. Never taken from `[target]` (a Monte Carlo run disperses that).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_rate_prior_radps: Option<[f64; 3]>,
    /// 1-σ per axis of the handover prior (rad/s). Default:
    /// `dispersion.target_angular_velocity_radps`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_rate_prior_sigma_radps: Option<f64>,
}

impl Default for KalmanSection {
    fn default() -> Self {
        Self {
            relative_position_sigma_m: None,
            relative_velocity_sigma_mps: None,
            star_tracker_sigma_rad: None,
            gyro_sigma_radps: None,
            target_pose_sigma_rad: None,
            mass_prior: None,
            force_scale_prior: None,
            inertia_prior: None,
            torque_scale_prior: None,
            misalignment_prior_rad: None,
            accel_noise_mps2_per_sqrt_hz: 3e-5,
            accel_bias_walk_mps2_per_sqrt_s: 0.0,
            accel_bias_prior_mps2: 1e-3,
            angular_accel_noise_radps2_per_sqrt_hz: 3e-6,
            angular_accel_bias_walk_radps2_per_sqrt_s: 0.0,
            angular_accel_bias_prior_radps2: 1e-3,
            scale_walk_per_sqrt_s: 0.0,
            misalignment_walk_rad_per_sqrt_s: 0.0,
            angular_velocity_prior_radps: 1.0,
            target_rate_noise_radps2_per_sqrt_hz: 0.0,
            target_jerk_noise_radps3_per_sqrt_hz: None,
            target_angular_accel_prior_radps2: None,
            target_rate_prior_radps: None,
            target_rate_prior_sigma_radps: None,
        }
    }
}

impl KalmanSection {
    /// Every field at its default.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// `(TOML field name, value)` of every number that must be finite and ≥ 0.
    fn tuning_entries(&self) -> [(&'static str, f64); 10] {
        [
            (
                "accel_noise_mps2_per_sqrt_hz",
                self.accel_noise_mps2_per_sqrt_hz,
            ),
            (
                "accel_bias_walk_mps2_per_sqrt_s",
                self.accel_bias_walk_mps2_per_sqrt_s,
            ),
            ("accel_bias_prior_mps2", self.accel_bias_prior_mps2),
            (
                "angular_accel_noise_radps2_per_sqrt_hz",
                self.angular_accel_noise_radps2_per_sqrt_hz,
            ),
            (
                "angular_accel_bias_walk_radps2_per_sqrt_s",
                self.angular_accel_bias_walk_radps2_per_sqrt_s,
            ),
            (
                "angular_accel_bias_prior_radps2",
                self.angular_accel_bias_prior_radps2,
            ),
            ("scale_walk_per_sqrt_s", self.scale_walk_per_sqrt_s),
            (
                "misalignment_walk_rad_per_sqrt_s",
                self.misalignment_walk_rad_per_sqrt_s,
            ),
            (
                "angular_velocity_prior_radps",
                self.angular_velocity_prior_radps,
            ),
            (
                "target_rate_noise_radps2_per_sqrt_hz",
                self.target_rate_noise_radps2_per_sqrt_hz,
            ),
        ]
    }
}

/// `[navigation]` as resolved: the agents' navigation settings and the plant's schedules.
#[derive(Debug, Clone, PartialEq)]
pub struct NavigationConfig {
    /// Guard or Kalman filter.
    pub filter: FilterKind,
    /// The filter's settings (built with either filter; used with `kalman`).
    pub settings: FilterSettings,
    /// The sensors' 1-σ as the servicers assume them.
    pub sigmas: NavSigmas,
    /// `[navigation.kalman]` with every default resolved (written out).
    pub kalman: KalmanSection,
    /// Per sensor (relative, gyro, star tracker, target pose): `(period, latency)` in
    /// integrator steps.
    pub sensor_steps: [(usize, usize); 4],
    /// Broadcast period in MPC steps.
    pub broadcast_every_steps: usize,
    /// Broadcast latency rounded up to MPC steps.
    pub broadcast_delay_steps: usize,
}

struct Check<'a> {
    file: &'a Path,
}

impl Check<'_> {
    fn err(&self, field: &str, value: impl std::fmt::Debug, reason: String) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_path_buf(),
            field: format!("navigation.{field}"),
            value: format!("{value:?}"),
            reason,
        }
    }

    /// A rate whose period is a whole number (≥ 1) of `step_s`; returns that number.
    fn rate(&self, field: &str, hz: f64, step_s: f64, of: &str) -> Result<usize, ScenarioError> {
        if !(hz.is_finite() && hz > 0.0) {
            return Err(self.err(field, hz, "must be a finite rate > 0 (Hz)".into()));
        }
        let n = 1.0 / (hz * step_s);
        let k = n.round();
        if k < 1.0 || (n - k).abs() > 1e-9 * n || k > 1e7 {
            return Err(self.err(
                field,
                hz,
                format!(
                    "must divide {of} = {} Hz evenly: its period must be a whole number of {} s steps",
                    1.0 / step_s,
                    step_s
                ),
            ));
        }
        Ok(k as usize)
    }

    /// A latency of a whole number of `h` steps, at most [`MAX_LATENCY_S`].
    fn latency(&self, field: &str, s: f64, h: f64) -> Result<usize, ScenarioError> {
        if !(s.is_finite() && (0.0..=MAX_LATENCY_S).contains(&s)) {
            return Err(self.err(
                field,
                s,
                format!("must be a finite time in [0, {MAX_LATENCY_S}] s"),
            ));
        }
        let n = s / h;
        let k = n.round();
        if (n - k).abs() > 1e-9 * n.max(1.0) || k > MAX_LATENCY_STEPS as f64 {
            return Err(self.err(
                field,
                s,
                format!(
                    "must be a whole number (at most {MAX_LATENCY_STEPS}) of sim.integrator_dt_s = {h} s steps"
                ),
            ));
        }
        Ok(k as usize)
    }

    /// An assumed 1-σ: given, else the dispersion's, else the default.
    fn sigma(
        &self,
        field: &str,
        given: Option<f64>,
        dispersed: f64,
        default: f64,
    ) -> Result<f64, ScenarioError> {
        match given {
            Some(v) if v.is_finite() && v > 0.0 => Ok(v),
            Some(v) => Err(self.err(
                &format!("kalman.{field}"),
                v,
                "must be a finite 1-σ > 0 (a filter cannot assume a perfect sensor)".into(),
            )),
            None if dispersed > 0.0 => Ok(dispersed),
            None => Ok(default),
        }
    }
}

impl Check<'_> {
    /// A prior 1-σ: given (finite, ≥ 0), else the dispersion's.
    fn prior(&self, field: &str, given: Option<f64>, dispersed: f64) -> Result<f64, ScenarioError> {
        match given {
            Some(v) if v.is_finite() && v >= 0.0 => Ok(v),
            Some(v) => Err(self.err(
                &format!("kalman.{field}"),
                v,
                "must be a finite 1-σ ≥ 0".into(),
            )),
            None => Ok(dispersed),
        }
    }
}

/// Check `[navigation]` and resolve it for a run with `sim`, the dispersion `d` (the sensors'
/// noise, the actuator errors), the controller's rate limit `max_rate_radps` (which bounds
/// the target's rate) and the kind of the target's motion.
pub(super) fn resolve(
    n: &NavigationSection,
    d: &DispersionSection,
    sim: &SimConfig,
    max_rate_radps: f64,
    motion: MotionKind,
    file: &Path,
) -> Result<NavigationConfig, ScenarioError> {
    let c = Check { file };
    let h = sim.integrator_dt_s;
    let k = &n.kalman;
    let [dr, dv, da, dw, dp] = DEFAULT_SIGMAS;
    let sig_r = c.sigma(
        "relative_position_sigma_m",
        k.relative_position_sigma_m,
        d.nav_position_m,
        dr,
    )?;
    let sig_v = c.sigma(
        "relative_velocity_sigma_mps",
        k.relative_velocity_sigma_mps,
        d.nav_velocity_mps,
        dv,
    )?;
    let sig_a = c.sigma(
        "star_tracker_sigma_rad",
        k.star_tracker_sigma_rad,
        d.nav_attitude_rad,
        da,
    )?;
    let sig_w = c.sigma(
        "gyro_sigma_radps",
        k.gyro_sigma_radps,
        d.nav_angular_velocity_radps,
        dw,
    )?;
    let sig_p = c.sigma(
        "target_pose_sigma_rad",
        k.target_pose_sigma_rad,
        d.nav_attitude_rad,
        dp,
    )?;
    let mass = c.prior("mass_prior", k.mass_prior, d.mass_fraction)?;
    let force_scale = c.prior(
        "force_scale_prior",
        k.force_scale_prior,
        d.actuator_force_scale,
    )?;
    let inertia = c.prior("inertia_prior", k.inertia_prior, d.inertia_fraction)?;
    let torque_scale = c.prior(
        "torque_scale_prior",
        k.torque_scale_prior,
        d.actuator_torque_scale,
    )?;
    let misalignment = c.prior(
        "misalignment_prior_rad",
        k.misalignment_prior_rad,
        d.actuator_misalignment_rad / 3.0,
    )?;
    let free = motion == MotionKind::TorqueFree;
    let jerk = c.prior(
        "target_jerk_noise_radps3_per_sqrt_hz",
        k.target_jerk_noise_radps3_per_sqrt_hz,
        if free { 1e-2 } else { 0.0 },
    )?;
    let accel_prior = c.prior(
        "target_angular_accel_prior_radps2",
        k.target_angular_accel_prior_radps2,
        if free { 0.05 } else { 1e-3 },
    )?;
    let rate_prior = match k.target_rate_prior_radps {
        None => None,
        Some(w) => {
            if !w.iter().all(|x| x.is_finite()) {
                return Err(c.err(
                    "kalman.target_rate_prior_radps",
                    w,
                    "must be three finite rates (rad/s, target body)".into(),
                ));
            }
            let sw = k
                .target_rate_prior_sigma_radps
                .unwrap_or(d.target_angular_velocity_radps);
            if !(sw.is_finite() && sw > 0.0) {
                return Err(c.err(
                    "kalman.target_rate_prior_sigma_radps",
                    sw,
                    "must be a finite 1-σ > 0 (given, or dispersion.target_angular_velocity_radps): a handover prior is never exact".into(),
                ));
            }
            Some((nalgebra::Vector3::from(w), sw))
        }
    };
    for (name, v) in k.tuning_entries() {
        if !(v.is_finite() && v >= 0.0) {
            return Err(c.err(
                &format!("kalman.{name}"),
                v,
                "must be a finite number ≥ 0".into(),
            ));
        }
    }
    if k.angular_velocity_prior_radps <= 0.0 {
        return Err(c.err(
            "kalman.angular_velocity_prior_radps",
            k.angular_velocity_prior_radps,
            "must be > 0: the first rate is unknown until the gyro speaks".into(),
        ));
    }

    let kalman = n.filter == FilterKind::Kalman;
    let gyro_hz = n.gyro_rate_hz.unwrap_or(1.0 / h);
    let mut steps = [(1, 0); 4];
    if kalman {
        let of = "the integrator rate 1/sim.integrator_dt_s";
        steps = [
            (
                c.rate("relative_rate_hz", n.relative_rate_hz, h, of)?,
                c.latency("relative_latency_s", n.relative_latency_s, h)?,
            ),
            (
                c.rate("gyro_rate_hz", gyro_hz, h, of)?,
                c.latency("gyro_latency_s", n.gyro_latency_s, h)?,
            ),
            (
                c.rate("star_tracker_rate_hz", n.star_tracker_rate_hz, h, of)?,
                c.latency("star_tracker_latency_s", n.star_tracker_latency_s, h)?,
            ),
            (
                c.rate("target_pose_rate_hz", n.target_pose_rate_hz, h, of)?,
                c.latency("target_pose_latency_s", n.target_pose_latency_s, h)?,
            ),
        ];
        // The target's rate comes from two pose fixes one period apart: the turn between them
        // must stay well inside the branch of log.
        let turn = 3f64.sqrt() * max_rate_radps * steps[3].0 as f64 * h;
        if turn > std::f64::consts::FRAC_PI_2 {
            return Err(c.err(
                "target_pose_rate_hz",
                n.target_pose_rate_hz,
                format!(
                    "the target may turn {turn:.3} rad between two fixes (√3 controller.max_angular_velocity_radps per period), more than π/2: its rate could not be told from two fixes"
                ),
            ));
        }
    }
    let broadcast_every_steps = match n.broadcast_rate_hz {
        None => 1,
        Some(hz) => c.rate(
            "broadcast_rate_hz",
            hz,
            sim.mpc_dt_s,
            "the MPC rate 1/sim.mpc_dt_s",
        )?,
    };
    let lat = n.broadcast_latency_s;
    let max_lat = crate::scenario::MAX_DELAY_STEPS as f64 * sim.mpc_dt_s;
    if !(lat.is_finite() && (0.0..=max_lat).contains(&lat)) {
        return Err(c.err(
            "broadcast_latency_s",
            lat,
            format!(
                "must be a finite time in [0, {max_lat}] s ({} MPC steps)",
                crate::scenario::MAX_DELAY_STEPS
            ),
        ));
    }
    let broadcast_delay_steps = (lat / sim.mpc_dt_s - 1e-9).ceil().max(0.0) as usize;

    let timing = |(period, latency): (usize, usize)| SensorTiming {
        period_s: period as f64 * h,
        latency_s: latency as f64 * h,
    };
    let settings = FilterSettings {
        dt_s: h,
        timing: SensorTimings {
            relative: timing(steps[0]),
            gyro: timing(steps[1]),
            star_tracker: timing(steps[2]),
            target_pose: timing(steps[3]),
        },
        translation: TranslationTuning {
            position_sigma_m: sig_r,
            velocity_sigma_mps: sig_v,
            accel_noise: k.accel_noise_mps2_per_sqrt_hz,
            bias_walk: k.accel_bias_walk_mps2_per_sqrt_s,
            scale_walk: k.scale_walk_per_sqrt_s,
            misalignment_walk: k.misalignment_walk_rad_per_sqrt_s,
            bias_prior_mps2: k.accel_bias_prior_mps2,
            mass_prior: mass,
            scale_prior: force_scale,
            misalignment_prior_rad: misalignment,
        },
        attitude: AttitudeTuning {
            attitude_sigma_rad: sig_a,
            rate_sigma_radps: sig_w,
            accel_noise: k.angular_accel_noise_radps2_per_sqrt_hz,
            bias_walk: k.angular_accel_bias_walk_radps2_per_sqrt_s,
            scale_walk: k.scale_walk_per_sqrt_s,
            misalignment_walk: k.misalignment_walk_rad_per_sqrt_s,
            bias_prior_radps2: k.angular_accel_bias_prior_radps2,
            inertia_prior: inertia,
            torque_scale_prior: torque_scale,
            misalignment_prior_rad: misalignment,
            rate_prior_radps: k.angular_velocity_prior_radps,
        },
        target: TargetTuning {
            attitude_sigma_rad: sig_p,
            rate_noise: k.target_rate_noise_radps2_per_sqrt_hz,
            jerk_noise: jerk,
            accel_prior_radps2: accel_prior,
            // One missed fix is tolerated between the two that initialize the rate.
            max_init_gap_s: 2.0 * steps[3].0 as f64 * h + 0.5 * h,
            dt_s: h,
            rate_prior,
        },
    };
    Ok(NavigationConfig {
        filter: n.filter,
        settings,
        sigmas: NavSigmas {
            position_m: sig_r,
            velocity_mps: sig_v,
            attitude_rad: sig_a,
            angular_velocity_radps: sig_w,
            target_attitude_rad: sig_p,
            target_angular_velocity_radps: sig_w,
            acceleration_bias_mps2: 0.0,
            angular_acceleration_bias_radps2: 0.0,
        },
        kalman: KalmanSection {
            relative_position_sigma_m: Some(sig_r),
            relative_velocity_sigma_mps: Some(sig_v),
            star_tracker_sigma_rad: Some(sig_a),
            gyro_sigma_radps: Some(sig_w),
            target_pose_sigma_rad: Some(sig_p),
            mass_prior: Some(mass),
            force_scale_prior: Some(force_scale),
            inertia_prior: Some(inertia),
            torque_scale_prior: Some(torque_scale),
            misalignment_prior_rad: Some(misalignment),
            target_jerk_noise_radps3_per_sqrt_hz: Some(jerk),
            target_angular_accel_prior_radps2: Some(accel_prior),
            target_rate_prior_sigma_radps: rate_prior.map(|(_, sw)| sw),
            ..k.clone()
        },
        sensor_steps: steps,
        broadcast_every_steps,
        broadcast_delay_steps,
    })
}

impl Scenario {
    /// The servicers' navigation settings.
    pub fn navigation_settings(&self) -> NavigationSettings {
        NavigationSettings {
            filter: (self.navigation.filter == FilterKind::Kalman)
                .then_some(self.navigation.settings),
            sensor_sigmas: self.navigation.sigmas,
        }
    }

    /// `[navigation]` with every default of `[navigation.kalman]` written out: what the
    /// servicers assume of their sensors and actuators, so that a scenario drawn from this one
    /// (whose `[dispersion]` is cleared) keeps it.
    pub fn navigation_resolved(&self) -> NavigationSection {
        NavigationSection {
            kalman: self.navigation.kalman.clone(),
            ..self.file.navigation.clone()
        }
    }
}
