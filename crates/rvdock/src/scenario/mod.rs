//! Scenarios: the TOML schema of docs/scenarios.md, its validation, and the resolved runtime
//! form.
//!
//! [`Scenario::from_toml_str`] parses with serde (unknown fields rejected, the paper's values as
//! defaults), then [`validate`](Scenario::from_file) turns the file into a [`Scenario`] whose
//! every field is checked: a bad value is a [`ScenarioError::Invalid`] naming the file, the TOML
//! path of the field, the value and the reason. Nothing downstream re-checks.

mod build;
pub mod dispersion;
mod error;
mod exact;
mod faults;
mod guidance;
pub mod navigation;
pub mod schema;
mod validate;

pub use validate::{
    MAX_BODIES, MAX_FILE_BYTES, MAX_HORIZON, MAX_MPC_STEPS, MAX_QP_ENTRIES, MAX_SAMPLES,
    MAX_SUBSTEPS,
};

pub use error::ScenarioError;
pub use faults::{MAX_DELAY_STEPS, MAX_FAULTS};
pub use schema::{
    ActuatorFault, ActuatorKind, ApproachAim, Axis, CaptureSection, CommsFault, ControlKind,
    CorridorSection, DispersionSection, FaultsSection, FdirSection, FilterKind, HoldingFloorKind,
    MotionKind, NavFaultMode, NavigationFault, NavigationSection, ScenarioFile, StopControlFault,
    TruthKind,
};

use nalgebra::{Matrix3, Vector3};
use std::path::{Path, PathBuf};

use crate::control::mpc::NeighbourPredictionKind;
use crate::control::CorridorSettings;
pub use crate::control::Obstacle;
use crate::math::KeplerElements;
use crate::qp::{ActiveSetSettings, SolverKind};
use crate::time::UtcEpoch;

/// The paper scenario (docs/scenarios.md, § The paper scenario), as shipped in
/// `scenarios/paper.toml`.
pub const PAPER_TOML: &str = include_str!("../../../../scenarios/paper.toml");

/// Simulation settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Simulated time (s).
    pub duration_s: f64,
    /// MPC period `Δt` (s).
    pub mpc_dt_s: f64,
    /// Integrator / inner-loop step (s).
    pub integrator_dt_s: f64,
    /// Integrator steps per MPC step (`mpc_dt_s / integrator_dt_s`, an integer).
    pub substeps: usize,
    /// MPC steps in the run (`duration_s / mpc_dt_s`, rounded).
    pub mpc_steps: usize,
    /// Translational truth.
    pub truth: TruthKind,
    /// Controller on or off.
    pub control: ControlKind,
}

/// Target motion as resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetConfig {
    /// Prescribed or torque-free.
    pub motion: MotionKind,
    /// `ω_d(0)` (rad/s, body).
    pub angular_velocity_radps: Vector3<f64>,
    /// `ω̇_d` (rad/s², body), prescribed motion.
    pub angular_acceleration_radps2: Vector3<f64>,
    /// `φ_d(0)` (rad).
    pub initial_rotation_vector_rad: Vector3<f64>,
    /// Target inertia (kg m²), torque-free motion.
    pub inertia_kgm2: Option<Matrix3<f64>>,
}

/// One servicer, with `[servicer_defaults]` applied.
#[derive(Debug, Clone, PartialEq)]
pub struct ServicerConfig {
    /// 1-based id, in file order.
    pub id: usize,
    /// `m` (kg).
    pub mass_kg: f64,
    /// `J` (kg m², body).
    pub inertia_kgm2: Matrix3<f64>,
    /// The paper's constant `L` (kg m²/s, body).
    pub angular_momentum: Vector3<f64>,
    /// `f_max` per body axis (N).
    pub max_force_n: f64,
    /// `τ_max` per body axis (N m).
    pub max_torque_nm: f64,
    /// `φ(0)` (rad).
    pub initial_rotation_vector_rad: Vector3<f64>,
    /// `ω(0)` (rad/s, body).
    pub initial_angular_velocity_radps: Vector3<f64>,
    /// `r(0)` in LVLH (m).
    pub initial_position_m: Vector3<f64>,
    /// `ṙ(0)` in LVLH (m/s).
    pub initial_velocity_mps: Vector3<f64>,
    /// Docking port `p_i` in the target body frame (m).
    pub docking_port_m: Vector3<f64>,
}

/// Controller settings shared by every servicer (`[controller]`; docs/scenarios.md, docs/design.md
/// § Controller of one servicer).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// `N_p`.
    pub horizon: usize,
    /// `k_p` (1/s²).
    pub kp: f64,
    /// `k_v` (1/s).
    pub kv: f64,
    /// `k_c` (1/s²).
    pub kc: f64,
    /// `k_w` (1/s).
    pub kw: f64,
    /// Diagonal weights of `Q` for `[Δr, Δṙ, Δφ, Δω]`.
    pub q_weights: [f64; 4],
    /// Diagonal weights of `R` for `[Δα, Δβ]`.
    pub r_weights: [f64; 2],
    /// `v_max` (m/s).
    pub max_velocity_mps: f64,
    /// `ω_max` (rad/s).
    pub max_angular_velocity_radps: f64,
    /// `r_CAS` (m).
    pub servicer_safety_distance_m: f64,
    /// `r_hold,0` (m).
    pub holding_radius_initial_m: f64,
    /// `r_hold,min` (m).
    pub holding_radius_min_m: f64,
    /// `γ`.
    pub holding_radius_scale: f64,
    /// `η` (m).
    pub holding_radius_eval_distance_m: f64,
    /// Where `r_hold` may come down to `r_hold,min`.
    pub holding_radius_floor: HoldingFloorKind,
    /// The point tracked on the approach.
    pub approach_aim: ApproachAim,
    /// QP backend.
    pub solver: SolverKind,
    /// Settings of the active-set backend.
    pub active_set: ActiveSetSettings,
    /// Relative tightening of the input and rate limits inside the MPC.
    pub constraint_margin: f64,
    /// Added keep-out distance inside the MPC (m).
    pub keep_out_margin_m: f64,
    /// Re-solve with the reference solver when the backend fails.
    pub reference_fallback: bool,
    /// `ρ₁`.
    pub soft_penalty_l1: f64,
    /// `ρ₂`.
    pub soft_penalty_l2: f64,
    /// The braking deceleration of the end-of-horizon braking rows (m/s²), if on.
    pub braking_deceleration_mps2: Option<f64>,
    /// `k` of the navigation margins (0: none).
    pub nav_sigma_margin: f64,
    /// Weight `c` of the servicer's own soft rows against the neighbour rows (1: none).
    pub soft_priority: f64,
    /// How the neighbours are predicted along the horizon.
    pub neighbour_prediction: NeighbourPredictionKind,
}

/// Docking tolerances (`[success]`; docs/outputs.md, § Convergence and docking).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuccessConfig {
    /// ‖Δr‖ (m).
    pub position_tol_m: f64,
    /// ‖Δṙ‖ (m/s).
    pub velocity_tol_mps: f64,
    /// ‖Δφ‖ (rad).
    pub attitude_tol_rad: f64,
    /// ‖Δω‖ (rad/s).
    pub angular_velocity_tol_radps: f64,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Where it came from (`<embedded paper scenario>` for the default).
    pub source: PathBuf,
    /// The file as parsed, for writing back out.
    pub file: ScenarioFile,
    /// `[sim]`.
    pub sim: SimConfig,
    /// `[orbit]`, in radians.
    pub orbit: KeplerElements,
    /// `orbit.epoch`: the UTC instant of `t = 0` (labels times only; see [`crate::time`]).
    pub epoch: UtcEpoch,
    /// J2 on the truth orbit.
    pub j2: bool,
    /// `[target]`.
    pub target: TargetConfig,
    /// `[[servicers]]`.
    pub servicers: Vec<ServicerConfig>,
    /// `[controller]`.
    pub controller: ControllerConfig,
    /// `[[obstacles]]`.
    pub obstacles: Vec<Obstacle>,
    /// `[success]`.
    pub success: SuccessConfig,
    /// `[faults]`, validated (ids, times, probabilities).
    pub faults: FaultsSection,
    /// `[fdir]`, validated.
    pub fdir: FdirSection,
    /// `[corridor]`, when present.
    pub corridor: Option<CorridorSettings>,
    /// `[capture]`.
    pub capture: CaptureSection,
    /// `[navigation]`, resolved.
    pub navigation: navigation::NavigationConfig,
}

impl Scenario {
    /// The embedded paper scenario.
    pub fn paper() -> Self {
        Self::from_toml_str(PAPER_TOML, Path::new("<embedded paper scenario>"))
            .expect("the embedded paper scenario is valid (checked by a test)")
    }

    /// Read and validate a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let io = |source| ScenarioError::Io {
            file: path.to_path_buf(),
            source,
        };
        // Read at most MAX_FILE_BYTES + 1: a huge file (or /dev/zero) must not exhaust memory.
        let mut bytes = Vec::new();
        {
            use std::io::Read as _;
            let f = std::fs::File::open(path).map_err(io)?;
            f.take(validate::MAX_FILE_BYTES + 1)
                .read_to_end(&mut bytes)
                .map_err(io)?;
        }
        if bytes.len() as u64 > validate::MAX_FILE_BYTES {
            return Err(ScenarioError::Parse {
                file: path.to_path_buf(),
                message: format!(
                    "the file is larger than {} bytes; a scenario is a few kilobytes",
                    validate::MAX_FILE_BYTES
                ),
            });
        }
        let text = String::from_utf8(bytes).map_err(|e| ScenarioError::Parse {
            file: path.to_path_buf(),
            message: format!(
                "not UTF-8 text (invalid byte at offset {}): a scenario is a TOML file",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parse and validate TOML text; `source` names it in errors.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: source.to_path_buf(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        validate::resolve(file, source)
    }

    /// Validate an already parsed file (e.g. one built or modified in code).
    pub fn from_parsed(file: ScenarioFile, source: &Path) -> Result<Self, ScenarioError> {
        validate::resolve(file, source)
    }

    /// The scenario as TOML (all defaults written out).
    ///
    /// Serializing a validated scenario cannot fail (the fuzz test checks that every accepted
    /// input writes and reads back); [`Scenario::try_to_toml`] is the checked form.
    pub fn to_toml(&self) -> String {
        self.try_to_toml()
            .unwrap_or_else(|e| format!("# the scenario could not be written as TOML: {e}\n"))
    }

    /// The scenario as TOML, or why it cannot be written.
    pub fn try_to_toml(&self) -> Result<String, ScenarioError> {
        toml::to_string(&self.file).map_err(|e| ScenarioError::Parse {
            file: self.source.clone(),
            message: format!("cannot be written as TOML: {e}"),
        })
    }
}
