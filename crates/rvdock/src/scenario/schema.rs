//! The scenario file as written (docs/scenarios.md): plain serde data with the paper's defaults.
//!
//! Every table rejects unknown fields. Every scalar and table has the paper's value as its
//! default; `[[servicers]]` is required and `[[obstacles]]` defaults to none. The resolved,
//! validated form is [`super::Scenario`].

use serde::{Deserialize, Deserializer, Serialize};

use crate::time::UtcEpoch;

pub use super::dispersion::DispersionSection;
pub use super::faults::{
    ActuatorFault, ActuatorKind, Axis, CommsFault, FaultsSection, FdirSection, NavFaultMode,
    NavigationFault, StopControlFault,
};
pub use super::guidance::{CaptureSection, CorridorSection};
pub use super::navigation::{FilterKind, KalmanSection, NavigationSection};

pub use crate::agent::{ApproachAim, HoldingFloorKind};
pub use crate::control::mpc::NeighbourPredictionKind;

/// Truth model of the relative translation (docs/design.md, § Relative translation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthKind {
    /// Point-mass gravity (optionally J2) on target and servicers, exact relative motion.
    #[default]
    Nonlinear,
    /// The paper's Clohessy–Wiltshire model, eq. (1).
    Cw,
}

/// Who drives the servicers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlKind {
    /// The dual-loop MPC (docs/design.md, § Controller of one servicer).
    #[default]
    Mpc,
    /// Zero force and torque: free drift.
    None,
}

/// Target attitude motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    /// `ω_d(t) = ω_d0 + ω̇_d t` (the paper).
    #[default]
    Prescribed,
    /// Euler's equations with the target's own inertia.
    TorqueFree,
}

/// An inertia matrix: the diagonal, or the full 3×3 matrix (kg m²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "expected an inertia (kg m²): [Jxx, Jyy, Jzz], the diagonal, or a 3×3 array of three rows of three numbers"
)]
pub enum InertiaSpec {
    /// `[Jxx, Jyy, Jzz]`.
    Diagonal(#[serde(deserialize_with = "super::exact::vec3")] [f64; 3]),
    /// Row-major 3×3.
    Full(#[serde(deserialize_with = "super::exact::mat3")] [[f64; 3]; 3]),
}

/// `[sim]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimSection {
    /// Simulated time (s). Default 40.
    pub duration_s: f64,
    /// MPC sampling period `Δt` (s). Default 0.1.
    pub mpc_dt_s: f64,
    /// Integrator and inner-loop step (s); must divide `mpc_dt_s`. Default 0.01.
    pub integrator_dt_s: f64,
    /// Translational truth model. Default `nonlinear`.
    pub truth: TruthKind,
    /// Controller on or off. Default `mpc`.
    pub control: ControlKind,
}

impl Default for SimSection {
    fn default() -> Self {
        Self {
            duration_s: 40.0,
            mpc_dt_s: 0.1,
            integrator_dt_s: 0.01,
            truth: TruthKind::Nonlinear,
            control: ControlKind::Mpc,
        }
    }
}

/// `[orbit]`: the target's Keplerian elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrbitSection {
    /// `a` (m). Default 7 178 160.
    pub semi_major_axis_m: f64,
    /// `e`. Default 0.002.
    pub eccentricity: f64,
    /// `i` (deg). Default 60.
    pub inclination_deg: f64,
    /// `Ω` (deg). Default 30.
    pub raan_deg: f64,
    /// `ω` (deg). Default 0.
    pub arg_periapsis_deg: f64,
    /// `ν₀` (deg). Default 0.
    pub true_anomaly_deg: f64,
    /// J2 on the truth orbit (nonlinear truth only; refused with `truth = "cw"`). Default false.
    pub j2: bool,
    /// The instant of `t = 0` and of the elements, UTC (`"YYYY-MM-DDThh:mm:ss[.f…]Z"`, or a
    /// TOML offset date-time in UTC). It labels the run's times in the CCSDS exports and never
    /// changes the dynamics. Default `2000-01-01T12:00:00Z`; left out of the TOML written back
    /// when it is the default.
    #[serde(
        deserialize_with = "orbit_epoch",
        skip_serializing_if = "is_default_epoch"
    )]
    pub epoch: UtcEpoch,
}

fn is_default_epoch(e: &UtcEpoch) -> bool {
    *e == UtcEpoch::default()
}

/// `orbit.epoch`: a string or a TOML date-time, read with [`UtcEpoch::parse`]; the error names
/// the field (the TOML parser adds the line).
fn orbit_epoch<'de, D: Deserializer<'de>>(d: D) -> Result<UtcEpoch, D::Error> {
    struct V;
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = UtcEpoch;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a UTC epoch such as \"2026-01-01T00:00:00Z\" for `orbit.epoch`")
        }
        fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<UtcEpoch, E> {
            UtcEpoch::parse(s).map_err(|e| E::custom(format!("field `orbit.epoch`: {e}")))
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<UtcEpoch, A::Error> {
            // A TOML date-time literal (`epoch = 2026-01-01T00:00:00Z`) arrives as a map.
            let dt = toml::value::Datetime::deserialize(
                serde::de::value::MapAccessDeserializer::new(map),
            )?;
            self.visit_str(&dt.to_string())
        }
    }
    d.deserialize_any(V)
}

impl Default for OrbitSection {
    fn default() -> Self {
        Self {
            semi_major_axis_m: 7_178_160.0,
            eccentricity: 0.002,
            inclination_deg: 60.0,
            raan_deg: 30.0,
            arg_periapsis_deg: 0.0,
            true_anomaly_deg: 0.0,
            j2: false,
            epoch: UtcEpoch::default(),
        }
    }
}

/// `[target]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetSection {
    /// Attitude motion. Default `prescribed`.
    pub motion: MotionKind,
    /// Initial body rate `ω_d` (rad/s, target body). Default `[0.4, 0.3, 0.2]`.
    #[serde(deserialize_with = "super::exact::vec3")]
    pub angular_velocity_radps: [f64; 3],
    /// `ω̇_d` for `prescribed` (rad/s², body). Default 0.
    #[serde(deserialize_with = "super::exact::vec3")]
    pub angular_acceleration_radps2: [f64; 3],
    /// `φ_d,0` with `R_d = exp(φ^×)` w.r.t. ECI (rad). Default `[2.3, −2, 0]`.
    #[serde(deserialize_with = "super::exact::vec3")]
    pub initial_rotation_vector_rad: [f64; 3],
    /// Target inertia (kg m²), required for `torque_free`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_kgm2: Option<InertiaSpec>,
}

impl Default for TargetSection {
    fn default() -> Self {
        Self {
            motion: MotionKind::Prescribed,
            angular_velocity_radps: [0.4, 0.3, 0.2],
            angular_acceleration_radps2: [0.0; 3],
            initial_rotation_vector_rad: [2.3, -2.0, 0.0],
            inertia_kgm2: None,
        }
    }
}

/// `[servicer_defaults]`: values each `[[servicers]]` entry inherits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServicerDefaults {
    /// `m` (kg). Default 150.
    pub mass_kg: f64,
    /// `J` (kg m²). Default `diag(85, 94, 92)`.
    pub inertia_kgm2: InertiaSpec,
    /// The paper's constant `L` (kg m²/s, body). Default `[34, 28.2, 0]`.
    #[serde(deserialize_with = "super::exact::vec3")]
    pub angular_momentum: [f64; 3],
    /// `f_max` per body axis (N). Default 120.
    pub max_force_n: f64,
    /// `τ_max` per body axis (N m). Default 40.
    pub max_torque_nm: f64,
}

impl Default for ServicerDefaults {
    fn default() -> Self {
        Self {
            mass_kg: 150.0,
            inertia_kgm2: InertiaSpec::Diagonal([85.0, 94.0, 92.0]),
            angular_momentum: [34.0, 28.2, 0.0],
            max_force_n: 120.0,
            max_torque_nm: 40.0,
        }
    }
}

/// One `[[servicers]]` entry. Physical fields left out inherit `[servicer_defaults]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServicerEntry {
    /// `φ₀` w.r.t. ECI (rad). Default 0.
    #[serde(default, deserialize_with = "super::exact::vec3")]
    pub initial_rotation_vector_rad: [f64; 3],
    /// Initial body rate (rad/s). Default 0 (the paper).
    #[serde(default, deserialize_with = "super::exact::vec3")]
    pub initial_angular_velocity_radps: [f64; 3],
    /// `r₀` in LVLH (m). Required.
    #[serde(deserialize_with = "super::exact::vec3")]
    pub initial_position_m: [f64; 3],
    /// `ṙ₀` in LVLH, rotating-frame derivative (m/s). Default 0.
    #[serde(default, deserialize_with = "super::exact::vec3")]
    pub initial_velocity_mps: [f64; 3],
    /// Docking port `p_i` in the target body frame (m). Required.
    #[serde(deserialize_with = "super::exact::vec3")]
    pub docking_port_m: [f64; 3],
    /// Override of `servicer_defaults.mass_kg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Override of `servicer_defaults.inertia_kgm2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kgm2: Option<InertiaSpec>,
    /// Override of `servicer_defaults.angular_momentum`.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_vec3",
        skip_serializing_if = "Option::is_none"
    )]
    pub angular_momentum: Option<[f64; 3]>,
    /// Override of `servicer_defaults.max_force_n`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_force_n: Option<f64>,
    /// Override of `servicer_defaults.max_torque_nm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_torque_nm: Option<f64>,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSection {
    /// Prediction horizon `N_p` (steps). Default 11.
    pub horizon: usize,
    /// `k_p` (1/s²). Default 0.55.
    pub kp: f64,
    /// `k_v` (1/s). Default `sqrt(4 k_p)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kv: Option<f64>,
    /// `k_c` (1/s²). Default 0.36.
    pub kc: f64,
    /// `k_w` (1/s). Default `sqrt(4 k_c)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kw: Option<f64>,
    /// Weight on `Δr` in `Q`. Default 10.
    pub q_position: f64,
    /// Weight on `Δṙ` in `Q`. Default 1.
    pub q_velocity: f64,
    /// Weight on `Δφ` in `Q`. Default 10.
    pub q_attitude: f64,
    /// Weight on `Δω` in `Q`. Default 1.
    pub q_angular_velocity: f64,
    /// Weight on `Δα` in `R`. Default 100.
    pub r_force: f64,
    /// Weight on `Δβ` in `R`. Default 100.
    pub r_torque: f64,
    /// `v_max` per LVLH axis (m/s). Default 1.
    pub max_velocity_mps: f64,
    /// `ω_max` per body axis (rad/s). Default 0.5.
    pub max_angular_velocity_radps: f64,
    /// `r_CAS` (m). Default 1.
    pub servicer_safety_distance_m: f64,
    /// `r_hold,0` (m). Default 3.
    pub holding_radius_initial_m: f64,
    /// `r_hold,min` (m). Default 1.
    pub holding_radius_min_m: f64,
    /// `γ`. Default 0.95.
    pub holding_radius_scale: f64,
    /// `η` (m). Default `sqrt(0.5)`.
    pub holding_radius_eval_distance_m: f64,
    /// Where the holding radius may come down to `r_hold,min`: `"none"` (everywhere, the
    /// paper's schedule), `"own_cell"` (below `r_hold,min + r_CAS` only over the servicer's
    /// own cell of the port sphere: where its direction from the target centre is at least as
    /// close in angle to its own port as to every neighbour's, the ports of the neighbours'
    /// messages) or `"port_clearance"` (not below the radius that clears a servicer docked at
    /// every neighbour's port by `r_CAS`). The radius never grows: one already lower is held.
    /// Default `"none"`.
    #[serde(skip_serializing_if = "HoldingFloorKind::is_none")]
    pub holding_radius_floor: HoldingFloorKind,
    /// The point the servicer tracks on its approach: `"port"` (its port, or the corridor
    /// waypoint above it, as it is now: the paper's) or `"intercept"` (the point of the target
    /// body that is now where that point will be when the servicer can reach it at `v_max`:
    /// it flies to where its port is going instead of chasing it). Default `"port"`.
    #[serde(skip_serializing_if = "ApproachAim::is_port")]
    pub approach_aim: ApproachAim,
    /// QP backend, `active_set` (rvdock's own) or `clarabel` (the reference). Default
    /// `active_set`.
    pub solver: crate::qp::SolverKind,
    /// `[controller.active_set]`: settings of the active-set backend (iteration cap,
    /// tolerances, warm start). Defaults: [`crate::qp::ActiveSetSettings::default`]. Left out of
    /// the TOML written back when at their defaults.
    #[serde(skip_serializing_if = "is_default_active_set")]
    pub active_set: crate::qp::ActiveSetSettings,
    /// Relative tightening of the force, torque, velocity and angular-velocity limits inside the
    /// MPC (the checks use the true limits). It covers the digital inner loop's departure from
    /// the continuous one the model assumes, and the truth's departure from CW. Default 2e-3.
    pub constraint_margin: f64,
    /// Distance added to every keep-out radius inside the MPC (m). Default 0.005.
    pub keep_out_margin_m: f64,
    /// When the backend fails, re-solve once with the reference solver (Clarabel) before
    /// falling back to the previous plan. Default true.
    pub reference_fallback: bool,
    /// Exact (L1) penalty weight `ρ₁` on soft-constraint slack, per unit of the row's own
    /// unit (N, N m, m/s, rad/s, m). Default 1e5.
    pub soft_penalty_l1: f64,
    /// Quadratic penalty weight `ρ₂` on soft-constraint slack. Default 1e3.
    pub soft_penalty_l2: f64,
    /// Braking rows at the end of the horizon: the point where the servicer would stop,
    /// decelerating at this rate against its closing speed, stays out of every obstacle's
    /// keep-out (m/s²). Default: none (the paper's formulation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub braking_deceleration_mps2: Option<f64>,
    /// `k` of the navigation margins: every keep-out grows by `k` times the navigation's 1-σ
    /// position uncertainty (`k √2 σ` toward a neighbour) and the velocity and rate limits
    /// shrink by `k σ_v`, `k σ_ω` (1). Default 0 (the paper's formulation).
    #[serde(skip_serializing_if = "is_zero")]
    pub nav_sigma_margin: f64,
    /// Weight of the soft rows that are the servicer's own against the neighbour keep-out
    /// rows: the velocity and body-rate limits, the target keep-out, the corridor, the
    /// obstacles and the braking rows have their slack penalized `c ρ₁ s + ½ c² ρ₂ s²` (the
    /// row scaled by `c`); a conflict with a neighbour is shared by two servicers that both
    /// avoid it, and its prediction is a bound, so it gives way first (1). Default 1 (the
    /// paper's formulation: one `ρ` for every soft row).
    #[serde(skip_serializing_if = "is_one")]
    pub soft_priority: f64,
    /// How a servicer predicts its neighbours along the horizon: `"stabilized"` (the paper's
    /// stabilized error model toward their ports), `"limited"` (the same, kept within what
    /// the velocity limit and the thrust allow from the broadcast state) or `"saturated"`
    /// (their inner loop flown from the broadcast state with the thrust and velocity
    /// limits). Default `"stabilized"`.
    #[serde(skip_serializing_if = "NeighbourPredictionKind::is_stabilized")]
    pub neighbour_prediction: NeighbourPredictionKind,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            horizon: 11,
            kp: 0.55,
            kv: None,
            kc: 0.36,
            kw: None,
            q_position: 10.0,
            q_velocity: 1.0,
            q_attitude: 10.0,
            q_angular_velocity: 1.0,
            r_force: 100.0,
            r_torque: 100.0,
            max_velocity_mps: 1.0,
            max_angular_velocity_radps: 0.5,
            servicer_safety_distance_m: 1.0,
            holding_radius_initial_m: 3.0,
            holding_radius_min_m: 1.0,
            holding_radius_scale: 0.95,
            holding_radius_eval_distance_m: std::f64::consts::FRAC_1_SQRT_2,
            holding_radius_floor: HoldingFloorKind::None,
            approach_aim: ApproachAim::Port,
            solver: crate::qp::SolverKind::default(),
            active_set: crate::qp::ActiveSetSettings::default(),
            constraint_margin: 2.0e-3,
            keep_out_margin_m: 0.005,
            reference_fallback: true,
            soft_penalty_l1: 1.0e5,
            soft_penalty_l2: 1.0e3,
            braking_deceleration_mps2: None,
            nav_sigma_margin: 0.0,
            soft_priority: 1.0,
            neighbour_prediction: NeighbourPredictionKind::Stabilized,
        }
    }
}

/// One `[[obstacles]]` entry: a keep-out sphere fixed in LVLH.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleEntry {
    /// Centre `c_o` in LVLH (m).
    #[serde(deserialize_with = "super::exact::vec3")]
    pub center_m: [f64; 3],
    /// Radius `ρ_o` (m).
    pub radius_m: f64,
}

/// `[success]`: the docking tolerances (docs/outputs.md, § Convergence and docking).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SuccessSection {
    /// ‖Δr‖ (m). Default 0.05.
    pub position_tol_m: f64,
    /// ‖Δṙ‖ (m/s). Default 0.02.
    pub velocity_tol_mps: f64,
    /// ‖Δφ‖ (rad). Default 1°.
    pub attitude_tol_rad: f64,
    /// ‖Δω‖ (rad/s). Default 0.01.
    pub angular_velocity_tol_radps: f64,
}

impl Default for SuccessSection {
    fn default() -> Self {
        Self {
            position_tol_m: 0.05,
            velocity_tol_mps: 0.02,
            attitude_tol_rad: 1f64.to_radians(),
            angular_velocity_tol_radps: 0.01,
        }
    }
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (used for the default output directory). Default `"unnamed"`.
    #[serde(default = "default_name")]
    pub name: String,
    /// `[sim]`.
    #[serde(default)]
    pub sim: SimSection,
    /// `[orbit]`.
    #[serde(default)]
    pub orbit: OrbitSection,
    /// `[target]`.
    #[serde(default)]
    pub target: TargetSection,
    /// `[servicer_defaults]`.
    #[serde(default)]
    pub servicer_defaults: ServicerDefaults,
    /// `[controller]`.
    #[serde(default)]
    pub controller: ControllerSection,
    /// `[[servicers]]`, one or more.
    pub servicers: Vec<ServicerEntry>,
    /// `[[obstacles]]`, none by default.
    #[serde(default)]
    pub obstacles: Vec<ObstacleEntry>,
    /// `[success]`.
    #[serde(default)]
    pub success: SuccessSection,
    /// `[dispersion]`: Monte Carlo uncertainties, all 0 (none) by default. Left out of the
    /// TOML written back when all are 0.
    #[serde(default, skip_serializing_if = "DispersionSection::is_zero")]
    pub dispersion: DispersionSection,
    /// `[faults]`: flight faults to inject; none by default.
    #[serde(default, skip_serializing_if = "FaultsSection::is_empty")]
    pub faults: FaultsSection,
    /// `[fdir]`: the servicers' fault handling.
    #[serde(default)]
    pub fdir: FdirSection,
    /// `[corridor]`: approach corridors about the ports; none unless present.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corridor: Option<CorridorSection>,
    /// `[capture]`: the capture envelope. Left out of the TOML written back at its defaults.
    #[serde(default, skip_serializing_if = "CaptureSection::is_default")]
    pub capture: CaptureSection,
    /// `[navigation]`: sensors, navigation filter, broadcasts. Left out of the TOML written
    /// back when at its defaults.
    #[serde(default, skip_serializing_if = "NavigationSection::is_default")]
    pub navigation: NavigationSection,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

fn is_default_active_set(s: &crate::qp::ActiveSetSettings) -> bool {
    *s == crate::qp::ActiveSetSettings::default()
}

fn default_name() -> String {
    "unnamed".to_owned()
}
