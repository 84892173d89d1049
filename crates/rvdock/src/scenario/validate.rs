//! Validation of a parsed [`ScenarioFile`] into a [`Scenario`].

use nalgebra::{Matrix3, Vector3};
use std::path::{Path, PathBuf};

use super::schema::{
    ControllerSection, InertiaSpec, MotionKind, ObstacleEntry, OrbitSection, ScenarioFile,
    SimSection, SuccessSection, TargetSection, TruthKind,
};
use super::{
    ControllerConfig, Obstacle, Scenario, ScenarioError, ServicerConfig, SimConfig, SuccessConfig,
    TargetConfig,
};
use crate::control::MpcLayout;
use crate::math::orbit::R_EARTH_M;
use crate::math::KeplerElements;

/// The largest horizon accepted: the condensed QP grows as `N_p²`, and a file must not be able
/// to ask for an unbounded allocation.
pub const MAX_HORIZON: usize = 200;
/// The most MPC steps a run may have (`duration_s / mpc_dt_s`).
pub const MAX_MPC_STEPS: usize = 10_000_000;
/// The most integrator steps per MPC step.
pub const MAX_SUBSTEPS: usize = 100_000;
/// The most servicers and obstacles a file may hold.
pub const MAX_BODIES: usize = 256;
/// The most servicer samples a run may record, `(mpc_steps + 1) × servicers` (about 400 bytes
/// each in memory, 500 in `trajectory.csv`).
pub const MAX_SAMPLES: usize = 2_000_000;
/// The most matrix entries the servicers' condensed QPs may hold together (`Γ` and the
/// constraint matrix, each `f64`): 400 MB.
pub const MAX_QP_ENTRIES: usize = 50_000_000;
/// The largest scenario file read (bytes).
pub const MAX_FILE_BYTES: u64 = 4 << 20;
/// The longest scenario name (it names the default output directory).
pub const MAX_NAME_LEN: usize = 64;
/// The proximity-operations envelope: the largest relative distance, port or obstacle offset
/// (m). The controller's CW model is meaningless far beyond it.
pub const MAX_RANGE_M: f64 = 1.0e5;
/// The largest relative speed or `v_max` (m/s).
pub const MAX_SPEED_MPS: f64 = 1.0e3;
/// The largest body rate, target rate or `ω_max` (rad/s).
pub const MAX_RATE_RADPS: f64 = 10.0;
/// The largest semi-major axis (m): Earth's Hill sphere, beyond which a two-body Earth orbit
/// means nothing.
pub const MAX_SEMI_MAJOR_AXIS_M: f64 = 1.5e9;
/// Servicer mass range (kg).
pub const MASS_RANGE_KG: (f64, f64) = (1.0e-3, 1.0e9);
/// The largest inertia entry (kg m²) and angular momentum `|L|` (kg m²/s).
pub const MAX_INERTIA_KGM2: f64 = 1.0e12;
/// The largest translational authority `f_max / m` (m/s²) and rotational authority
/// `τ_max / J_min` (rad/s²).
pub const MAX_AUTHORITY: f64 = 1.0e3;
/// The largest weight in `Q`, `R`, and soft-constraint penalty.
pub const MAX_WEIGHT: f64 = 1.0e12;
/// The largest `h · k_v` (and `h · k_w`, `h² k_p`, `h² k_c`) of the digital inner loop at the
/// integrator step `h`: beyond it the loop departs from the continuous model the MPC predicts
/// with (and near 2 it goes unstable).
pub const MAX_INNER_LOOP_STEP: f64 = 0.5;
/// The longest rotation vector accepted (rad); any rotation needs at most π.
pub const MAX_ROTATION_RAD: f64 = 1.0e3;

struct Checker {
    file: PathBuf,
}

impl Checker {
    fn err(
        &self,
        field: impl Into<String>,
        value: impl std::fmt::Debug,
        reason: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.clone(),
            field: field.into(),
            value: format!("{value:?}"),
            reason: reason.into(),
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, v, "must be a finite number > 0"))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, v, "must be a finite number ≥ 0"))
        }
    }

    fn finite3(&self, field: &str, v: [f64; 3]) -> Result<Vector3<f64>, ScenarioError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vector3::from(v))
        } else {
            Err(self.err(field, v, "every component must be finite"))
        }
    }

    /// A finite value in `[lo, hi]`.
    fn in_range(&self, field: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(
                field,
                v,
                format!("must be a finite number in [{lo:e}, {hi:e}]"),
            ))
        }
    }

    /// A positive value at most `hi`.
    fn positive_max(&self, field: &str, v: f64, hi: f64, what: &str) -> Result<f64, ScenarioError> {
        let v = self.positive(field, v)?;
        if v > hi {
            return Err(self.err(field, v, format!("must be at most {hi:e} {what}")));
        }
        Ok(v)
    }

    /// A finite vector whose norm is at most `hi`.
    fn bounded3(
        &self,
        field: &str,
        v: [f64; 3],
        hi: f64,
        what: &str,
    ) -> Result<Vector3<f64>, ScenarioError> {
        let x = self.finite3(field, v)?;
        // Scale first so that the norm of huge finite components does not overflow.
        let m = x.amax();
        if m > hi || (m > 0.0 && (x / m).norm() * m > hi) {
            return Err(self.err(
                field,
                v,
                format!("its magnitude must be at most {hi:e} {what}"),
            ));
        }
        Ok(x)
    }

    fn finite(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, v, "must be finite"))
        }
    }

    /// A physical inertia: symmetric, positive definite, principal moments obeying the triangle
    /// inequality `J₁ + J₂ ≥ J₃`.
    fn inertia(&self, field: &str, spec: &InertiaSpec) -> Result<Matrix3<f64>, ScenarioError> {
        let j = match spec {
            InertiaSpec::Diagonal(d) => Matrix3::from_diagonal(&Vector3::from(*d)),
            InertiaSpec::Full(rows) => Matrix3::from_fn(|i, k| rows[i][k]),
        };
        if j.iter().any(|x| !x.is_finite()) {
            return Err(self.err(field, spec, "every entry must be finite"));
        }
        // Bounded before the eigen-solver, whose iteration must not meet an overflow.
        if j.amax() > MAX_INERTIA_KGM2 {
            return Err(self.err(
                field,
                spec,
                format!("every entry must be at most {MAX_INERTIA_KGM2:e} kg m² in magnitude"),
            ));
        }
        let scale = j.abs().max().max(f64::MIN_POSITIVE);
        if (j - j.transpose()).abs().max() > 1e-9 * scale {
            return Err(self.err(field, spec, "an inertia matrix must be symmetric"));
        }
        // A bounded iteration (nalgebra's `symmetric_eigenvalues` iterates without limit).
        let Some(eig) = nalgebra::SymmetricEigen::try_new(j, f64::EPSILON, 10_000) else {
            return Err(self.err(field, spec, "its eigenvalues could not be computed"));
        };
        let eig = eig.eigenvalues;
        if eig.iter().any(|&l| l <= 0.0) {
            return Err(self.err(field, spec, "an inertia matrix must be positive definite"));
        }
        let mut p = [eig[0], eig[1], eig[2]];
        p.sort_by(|a, b| a.total_cmp(b));
        if p[0] + p[1] < p[2] * (1.0 - 1e-9) {
            return Err(self.err(
                field,
                spec,
                format!(
                    "principal moments {:.6?} break the triangle inequality J1 + J2 >= J3, which every rigid body obeys",
                    p
                ),
            ));
        }
        Ok(j)
    }
}

pub(super) fn resolve(file: ScenarioFile, source: &Path) -> Result<Scenario, ScenarioError> {
    let c = Checker {
        file: source.to_path_buf(),
    };
    check_name(&c, &file.name)?;
    let sim = sim_section(&c, &file.sim)?;
    let orbit = orbit_section(&c, &file.orbit)?;
    check_j2(&c, &sim, &file.orbit)?;
    let controller = controller_section(&c, &file.controller, sim.integrator_dt_s)?;
    let target = target_section(&c, &file.target, &controller, &sim)?;
    let obstacles = obstacle_entries(&c, &file.obstacles)?;
    let servicers = servicer_entries(&c, &file, &controller, &obstacles)?;
    check_port_sweep(&c, &file, &servicers, &obstacles)?;
    check_memory(&c, &sim, &controller, servicers.len(), obstacles.len())?;
    let success = success_section(&c, &file.success)?;
    super::guidance::check(file.corridor.as_ref(), &file.capture, source)?;
    super::dispersion::check(&file.dispersion, source)?;
    super::faults::validate(
        &file.faults,
        &file.fdir,
        servicers.len(),
        sim.mpc_steps as f64 * sim.mpc_dt_s,
        source,
    )?;
    let navigation = super::navigation::resolve(
        &file.navigation,
        &file.dispersion,
        &sim,
        controller.max_angular_velocity_radps,
        target.motion,
        source,
    )?;
    Ok(Scenario {
        corridor: file.corridor.as_ref().map(|c| c.settings()),
        capture: file.capture.clone(),
        navigation,
        faults: file.faults.clone(),
        fdir: file.fdir.clone(),
        name: file.name.clone(),
        source: source.to_path_buf(),
        sim,
        orbit,
        epoch: file.orbit.epoch,
        j2: file.orbit.j2,
        target,
        servicers,
        controller,
        obstacles,
        success,
        file,
    })
}

/// `[sim]`.
fn sim_section(c: &Checker, s: &SimSection) -> Result<SimConfig, ScenarioError> {
    let duration_s = c.positive("sim.duration_s", s.duration_s)?;
    let mpc_dt_s = c.positive_max("sim.mpc_dt_s", s.mpc_dt_s, 3600.0, "s")?;
    let integrator_dt_s = c.positive("sim.integrator_dt_s", s.integrator_dt_s)?;
    let ratio = mpc_dt_s / integrator_dt_s;
    let substeps = ratio.round();
    if !(1.0..=MAX_SUBSTEPS as f64).contains(&substeps) || (ratio - substeps).abs() > 1e-9 * ratio {
        return Err(c.err(
            "sim.integrator_dt_s",
            integrator_dt_s,
            format!("must divide sim.mpc_dt_s = {mpc_dt_s} into a whole number (1..={MAX_SUBSTEPS}) of steps"),
        ));
    }
    let steps = duration_s / mpc_dt_s;
    if steps.round() > MAX_MPC_STEPS as f64 {
        return Err(c.err(
            "sim.duration_s",
            duration_s,
            format!("more than {MAX_MPC_STEPS} MPC steps"),
        ));
    }
    if steps.round() < 1.0 || (steps - steps.round()).abs() > 1e-9 * steps.max(1.0) {
        return Err(c.err(
            "sim.duration_s",
            duration_s,
            format!("must be a whole number (≥ 1) of sim.mpc_dt_s = {mpc_dt_s} steps"),
        ));
    }
    let mpc_steps = steps.round().max(1.0) as usize;
    Ok(SimConfig {
        duration_s,
        mpc_dt_s,
        integrator_dt_s,
        substeps: substeps as usize,
        mpc_steps,
        truth: s.truth,
        control: s.control,
    })
}

/// `[orbit] j2` acts on the nonlinear truth only: the CW truth has no gravity field to add it
/// to, so a file asking for both would silently run without J2.
fn check_j2(c: &Checker, sim: &SimConfig, o: &OrbitSection) -> Result<(), ScenarioError> {
    if o.j2 && sim.truth == TruthKind::Cw {
        return Err(c.err(
            "orbit.j2",
            o.j2,
            "J2 acts only on the nonlinear truth, not on sim.truth = \"cw\"; \
             set orbit.j2 = false or sim.truth = \"nonlinear\"",
        ));
    }
    Ok(())
}

/// `[orbit]`, in radians.
fn orbit_section(c: &Checker, o: &OrbitSection) -> Result<KeplerElements, ScenarioError> {
    let a = c.positive_max(
        "orbit.semi_major_axis_m",
        o.semi_major_axis_m,
        MAX_SEMI_MAJOR_AXIS_M,
        "m (Earth's Hill sphere)",
    )?;
    let e = c.non_negative("orbit.eccentricity", o.eccentricity)?;
    if e >= 1.0 {
        return Err(c.err("orbit.eccentricity", e, "must be < 1 (an elliptic orbit)"));
    }
    if a * (1.0 - e) <= R_EARTH_M {
        return Err(c.err(
            "orbit.semi_major_axis_m",
            a,
            format!(
                "the perigee radius a(1 − e) = {:.0} m lies inside the Earth (R = {R_EARTH_M} m)",
                a * (1.0 - e)
            ),
        ));
    }
    Ok(KeplerElements {
        semi_major_axis_m: a,
        eccentricity: e,
        inclination_rad: c
            .finite("orbit.inclination_deg", o.inclination_deg)?
            .to_radians(),
        raan_rad: c.finite("orbit.raan_deg", o.raan_deg)?.to_radians(),
        arg_periapsis_rad: c
            .finite("orbit.arg_periapsis_deg", o.arg_periapsis_deg)?
            .to_radians(),
        true_anomaly_rad: c
            .finite("orbit.true_anomaly_deg", o.true_anomaly_deg)?
            .to_radians(),
    })
}

/// `[controller]`; `h` is the integrator step the inner loop runs at (s).
fn controller_section(
    c: &Checker,
    k: &ControllerSection,
    h: f64,
) -> Result<ControllerConfig, ScenarioError> {
    if k.horizon == 0 || k.horizon > MAX_HORIZON {
        return Err(c.err(
            "controller.horizon",
            k.horizon,
            format!("must be in 1..={MAX_HORIZON}"),
        ));
    }
    let kp = c.positive("controller.kp", k.kp)?;
    let kc = c.positive("controller.kc", k.kc)?;
    let kv = match k.kv {
        Some(v) => c.positive("controller.kv", v)?,
        None => (4.0 * kp).sqrt(),
    };
    let kw = match k.kw {
        Some(v) => c.positive("controller.kw", v)?,
        None => (4.0 * kc).sqrt(),
    };
    // The digital inner loop runs at h = integrator_dt_s; its gains must be slow against h.
    for (field, gain, x) in [
        ("controller.kp", kp, h * h * kp),
        ("controller.kv", kv, h * kv),
        ("controller.kc", kc, h * h * kc),
        ("controller.kw", kw, h * kw),
    ] {
        if x > MAX_INNER_LOOP_STEP {
            let form = if field.ends_with("kp") || field.ends_with("kc") {
                "h² k"
            } else {
                "h k"
            };
            return Err(c.err(
                field,
                gain,
                format!(
                    "with sim.integrator_dt_s = h = {h}, {form} = {x:.3} exceeds {MAX_INNER_LOOP_STEP}: the digital inner loop would not follow the continuous model the MPC predicts with"
                ),
            ));
        }
    }
    let q_weights = [
        c.in_range("controller.q_position", k.q_position, 0.0, MAX_WEIGHT)?,
        c.in_range("controller.q_velocity", k.q_velocity, 0.0, MAX_WEIGHT)?,
        c.in_range("controller.q_attitude", k.q_attitude, 0.0, MAX_WEIGHT)?,
        c.in_range(
            "controller.q_angular_velocity",
            k.q_angular_velocity,
            0.0,
            MAX_WEIGHT,
        )?,
    ];
    let r_weights = [
        c.positive_max("controller.r_force", k.r_force, MAX_WEIGHT, "")?,
        c.positive_max("controller.r_torque", k.r_torque, MAX_WEIGHT, "")?,
    ];
    let r_hold0 = c.positive_max(
        "controller.holding_radius_initial_m",
        k.holding_radius_initial_m,
        MAX_RANGE_M,
        "m",
    )?;
    let r_hold_min = c.positive_max(
        "controller.holding_radius_min_m",
        k.holding_radius_min_m,
        MAX_RANGE_M,
        "m",
    )?;
    if r_hold_min > r_hold0 {
        return Err(c.err(
            "controller.holding_radius_min_m",
            r_hold_min,
            format!("must not exceed controller.holding_radius_initial_m = {r_hold0}"),
        ));
    }
    let gamma = c.positive("controller.holding_radius_scale", k.holding_radius_scale)?;
    if gamma >= 1.0 {
        return Err(c.err(
            "controller.holding_radius_scale",
            gamma,
            "must be in (0, 1) so that the radius shrinks",
        ));
    }
    Ok(ControllerConfig {
        horizon: k.horizon,
        kp,
        kv,
        kc,
        kw,
        q_weights,
        r_weights,
        max_velocity_mps: c.positive_max(
            "controller.max_velocity_mps",
            k.max_velocity_mps,
            MAX_SPEED_MPS,
            "m/s",
        )?,
        max_angular_velocity_radps: c.positive_max(
            "controller.max_angular_velocity_radps",
            k.max_angular_velocity_radps,
            MAX_RATE_RADPS,
            "rad/s",
        )?,
        servicer_safety_distance_m: c.positive_max(
            "controller.servicer_safety_distance_m",
            k.servicer_safety_distance_m,
            MAX_RANGE_M,
            "m",
        )?,
        holding_radius_initial_m: r_hold0,
        holding_radius_min_m: r_hold_min,
        holding_radius_scale: gamma,
        holding_radius_eval_distance_m: c.in_range(
            "controller.holding_radius_eval_distance_m",
            k.holding_radius_eval_distance_m,
            0.0,
            MAX_RANGE_M,
        )?,
        holding_radius_floor: k.holding_radius_floor,
        approach_aim: k.approach_aim,
        solver: k.solver,
        active_set: {
            k.active_set
                .validate()
                .map_err(|e| active_set_error(c, &k.active_set, e))?;
            k.active_set
        },
        constraint_margin: {
            let m = c.non_negative("controller.constraint_margin", k.constraint_margin)?;
            if m >= 0.5 {
                return Err(c.err(
                    "controller.constraint_margin",
                    m,
                    "must be below 0.5 (it is a relative tightening)",
                ));
            }
            m
        },
        keep_out_margin_m: c.in_range(
            "controller.keep_out_margin_m",
            k.keep_out_margin_m,
            0.0,
            MAX_RANGE_M,
        )?,
        reference_fallback: k.reference_fallback,
        soft_penalty_l1: c.positive_max(
            "controller.soft_penalty_l1",
            k.soft_penalty_l1,
            MAX_WEIGHT,
            "",
        )?,
        soft_penalty_l2: c.positive_max(
            "controller.soft_penalty_l2",
            k.soft_penalty_l2,
            MAX_WEIGHT,
            "",
        )?,
        braking_deceleration_mps2: match k.braking_deceleration_mps2 {
            Some(a) => Some(c.positive_max(
                "controller.braking_deceleration_mps2",
                a,
                MAX_AUTHORITY,
                "m/s²",
            )?),
            None => None,
        },
        nav_sigma_margin: c.in_range(
            "controller.nav_sigma_margin",
            k.nav_sigma_margin,
            0.0,
            10.0,
        )?,
        soft_priority: c.in_range("controller.soft_priority", k.soft_priority, 1.0, 1e3)?,
        neighbour_prediction: k.neighbour_prediction,
    })
}

/// `[target]`, checked against the controller's rate limit over the run.
fn target_section(
    c: &Checker,
    t: &TargetSection,
    controller: &ControllerConfig,
    sim: &SimConfig,
) -> Result<TargetConfig, ScenarioError> {
    let w_d = c.bounded3(
        "target.angular_velocity_radps",
        t.angular_velocity_radps,
        MAX_RATE_RADPS,
        "rad/s",
    )?;
    let inertia = match (&t.motion, &t.inertia_kgm2) {
        (_, Some(spec)) => Some(c.inertia("target.inertia_kgm2", spec)?),
        (MotionKind::TorqueFree, None) => {
            return Err(c.err(
                "target.inertia_kgm2",
                "missing",
                "is required when target.motion = \"torque_free\"",
            ));
        }
        (MotionKind::Prescribed, None) => None,
    };
    for (axis, w) in w_d.iter().enumerate() {
        if w.abs() > controller.max_angular_velocity_radps {
            return Err(c.err(
                "target.angular_velocity_radps",
                t.angular_velocity_radps,
                format!(
                    "component {axis} exceeds controller.max_angular_velocity_radps = {}: a servicer can never match the tumble, so docking is impossible",
                    controller.max_angular_velocity_radps
                ),
            ));
        }
    }
    let target = TargetConfig {
        motion: t.motion,
        angular_velocity_radps: w_d,
        angular_acceleration_radps2: c.bounded3(
            "target.angular_acceleration_radps2",
            t.angular_acceleration_radps2,
            MAX_RATE_RADPS,
            "rad/s²",
        )?,
        initial_rotation_vector_rad: c.bounded3(
            "target.initial_rotation_vector_rad",
            t.initial_rotation_vector_rad,
            MAX_ROTATION_RAD,
            "rad",
        )?,
        inertia_kgm2: inertia,
    };

    if target.motion == MotionKind::Prescribed {
        // ω_d(t) = ω_d0 + ω̇_d t must stay matchable until the end of the run.
        let end = sim.mpc_steps as f64 * sim.mpc_dt_s;
        let w_end = target.angular_velocity_radps + target.angular_acceleration_radps2 * end;
        for (axis, w) in w_end.iter().enumerate() {
            if w.abs() > controller.max_angular_velocity_radps {
                return Err(c.err(
                    "target.angular_acceleration_radps2",
                    t.angular_acceleration_radps2,
                    format!(
                        "component {axis} of ω_d reaches {w:.4} rad/s by the end of the run (t = {end} s), beyond controller.max_angular_velocity_radps = {}: docking becomes impossible",
                        controller.max_angular_velocity_radps
                    ),
                ));
            }
        }
    }
    Ok(target)
}

/// `[[obstacles]]`.
fn obstacle_entries(
    c: &Checker,
    entries: &[ObstacleEntry],
) -> Result<Vec<Obstacle>, ScenarioError> {
    if entries.len() > MAX_BODIES {
        return Err(c.err(
            "obstacles",
            entries.len(),
            format!("at most {MAX_BODIES} obstacles"),
        ));
    }
    let mut obstacles = Vec::with_capacity(entries.len());
    for (i, ob) in entries.iter().enumerate() {
        obstacles.push(Obstacle {
            center_m: c.bounded3(
                &format!("obstacles[{i}].center_m"),
                ob.center_m,
                MAX_RANGE_M,
                "m",
            )?,
            radius_m: c.positive_max(
                &format!("obstacles[{i}].radius_m"),
                ob.radius_m,
                MAX_RANGE_M,
                "m",
            )?,
        });
    }
    Ok(obstacles)
}

/// `[servicer_defaults]` and `[[servicers]]`, each checked against the keep-out zones and the
/// servicers before it.
fn servicer_entries(
    c: &Checker,
    file: &ScenarioFile,
    controller: &ControllerConfig,
    obstacles: &[Obstacle],
) -> Result<Vec<ServicerConfig>, ScenarioError> {
    let h = file.sim.integrator_dt_s;
    if file.servicers.is_empty() {
        return Err(c.err(
            "servicers",
            "[]",
            "at least one [[servicers]] entry is required",
        ));
    }
    if file.servicers.len() > MAX_BODIES {
        return Err(c.err(
            "servicers",
            file.servicers.len(),
            format!("at most {MAX_BODIES} servicers"),
        ));
    }
    let d = &file.servicer_defaults;
    let mut servicers = Vec::with_capacity(file.servicers.len());
    for (i, s) in file.servicers.iter().enumerate() {
        let f = |name: &str| format!("servicers[{i}].{name}");
        let (mass_field, mass) = match s.mass_kg {
            Some(m) => (f("mass_kg"), m),
            None => ("servicer_defaults.mass_kg".to_owned(), d.mass_kg),
        };
        let (inertia_field, inertia_spec) = match &s.inertia_kgm2 {
            Some(j) => (f("inertia_kgm2"), j),
            None => ("servicer_defaults.inertia_kgm2".to_owned(), &d.inertia_kgm2),
        };
        let (lf, l) = match s.angular_momentum {
            Some(l) => (f("angular_momentum"), l),
            None => (
                "servicer_defaults.angular_momentum".to_owned(),
                d.angular_momentum,
            ),
        };
        let (ff, fmax) = match s.max_force_n {
            Some(v) => (f("max_force_n"), v),
            None => ("servicer_defaults.max_force_n".to_owned(), d.max_force_n),
        };
        let (tf, tmax) = match s.max_torque_nm {
            Some(v) => (f("max_torque_nm"), v),
            None => (
                "servicer_defaults.max_torque_nm".to_owned(),
                d.max_torque_nm,
            ),
        };
        let mass_kg = c.in_range(&mass_field, mass, MASS_RANGE_KG.0, MASS_RANGE_KG.1)?;
        let inertia_kgm2 = c.inertia(&inertia_field, inertia_spec)?;
        let max_force_n = c.positive(&ff, fmax)?;
        if max_force_n / mass_kg > MAX_AUTHORITY {
            return Err(c.err(
                &ff,
                fmax,
                format!(
                    "f_max / m = {:.4e} m/s² (with m = {mass_kg} kg) exceeds {MAX_AUTHORITY:e} m/s²",
                    max_force_n / mass_kg
                ),
            ));
        }
        let max_torque_nm = c.positive(&tf, tmax)?;
        let j_min = inertia_kgm2.diagonal().min();
        if max_torque_nm / j_min > MAX_AUTHORITY {
            return Err(c.err(
                &tf,
                tmax,
                format!(
                    "τ_max / J_min = {:.4e} rad/s² (with J_min = {j_min} kg m²) exceeds {MAX_AUTHORITY:e} rad/s²",
                    max_torque_nm / j_min
                ),
            ));
        }
        let cfg = ServicerConfig {
            id: i + 1,
            mass_kg,
            inertia_kgm2,
            angular_momentum: {
                let l_vec = c.bounded3(&lf, l, MAX_INERTIA_KGM2, "kg m²/s")?;
                // The term ω × L of the attitude dynamics turns the body rate at |L| / J; the
                // integrator must resolve it.
                let j_min = inertia_kgm2.diagonal().min();
                let rate = l_vec.norm() / j_min;
                if h * rate > MAX_INNER_LOOP_STEP {
                    return Err(c.err(
                        &lf,
                        l,
                        format!(
                            "|L| / J_min = {rate:.4e} rad/s (with J_min = {j_min} kg m²) is too fast for sim.integrator_dt_s = {h}: h |L| / J_min = {:.3} exceeds {MAX_INNER_LOOP_STEP}",
                            h * rate
                        ),
                    ));
                }
                l_vec
            },
            max_force_n,
            max_torque_nm,
            initial_rotation_vector_rad: c.bounded3(
                &f("initial_rotation_vector_rad"),
                s.initial_rotation_vector_rad,
                MAX_ROTATION_RAD,
                "rad",
            )?,
            initial_angular_velocity_radps: c.bounded3(
                &f("initial_angular_velocity_radps"),
                s.initial_angular_velocity_radps,
                MAX_RATE_RADPS,
                "rad/s",
            )?,
            initial_position_m: c.bounded3(
                &f("initial_position_m"),
                s.initial_position_m,
                MAX_RANGE_M,
                "m",
            )?,
            initial_velocity_mps: c.bounded3(
                &f("initial_velocity_mps"),
                s.initial_velocity_mps,
                MAX_SPEED_MPS,
                "m/s",
            )?,
            docking_port_m: c.bounded3(&f("docking_port_m"), s.docking_port_m, MAX_RANGE_M, "m")?,
        };
        // Geometry of this servicer against the keep-out zones.
        let port = cfg.docking_port_m.norm();
        if let Some(cs) = &file.corridor {
            // The port may lie inside the minimum holding radius when its corridor reaches
            // out of that sphere, the only way in.
            let corridor = crate::control::Corridor::new(cfg.docking_port_m, None, cs.settings());
            let mouth = (corridor.port_m + cs.length_m * corridor.axis).norm();
            if mouth < controller.holding_radius_min_m + 0.05 {
                return Err(c.err(
                    "corridor.length_m",
                    cs.length_m,
                    format!(
                        "the corridor of servicers[{i}] ends {mouth:.3} m from the target centre, not out of the minimum holding sphere (controller.holding_radius_min_m = {}) by 0.05 m: the port could not be reached",
                        controller.holding_radius_min_m
                    ),
                ));
            }
            if cs.apex_offset_m >= port {
                return Err(c.err(
                    "corridor.apex_offset_m",
                    cs.apex_offset_m,
                    format!("must be less than the port's distance from the target centre ({port:.3} m of servicers[{i}])"),
                ));
            }
        } else if port < controller.holding_radius_min_m * (1.0 - 1e-9) {
            return Err(c.err(
                f("docking_port_m"),
                s.docking_port_m,
                format!(
                    "the port lies {port:.6} m from the target centre, inside controller.holding_radius_min_m = {}: it can never be reached",
                    controller.holding_radius_min_m
                ),
            ));
        }
        let r0 = cfg.initial_position_m.norm();
        if r0 < controller.holding_radius_initial_m {
            return Err(c.err(
                f("initial_position_m"),
                s.initial_position_m,
                format!(
                    "starts {r0:.3} m from the target, inside the initial holding radius controller.holding_radius_initial_m = {}",
                    controller.holding_radius_initial_m
                ),
            ));
        }
        for (o, ob) in obstacles.iter().enumerate() {
            let dist = (cfg.initial_position_m - ob.center_m).norm();
            if dist < ob.radius_m {
                return Err(c.err(
                    f("initial_position_m"),
                    s.initial_position_m,
                    format!(
                        "starts inside obstacles[{o}] ({dist:.3} m from its centre, radius {} m)",
                        ob.radius_m
                    ),
                ));
            }
        }
        for prev in &servicers {
            let prev: &ServicerConfig = prev;
            let j = prev.id - 1;
            let dist = (cfg.initial_position_m - prev.initial_position_m).norm();
            if dist < controller.servicer_safety_distance_m {
                return Err(c.err(
                    f("initial_position_m"),
                    s.initial_position_m,
                    format!(
                        "starts {dist:.3} m from servicers[{j}], closer than controller.servicer_safety_distance_m = {}",
                        controller.servicer_safety_distance_m
                    ),
                ));
            }
            let pd = (cfg.docking_port_m - prev.docking_port_m).norm();
            if pd < controller.servicer_safety_distance_m {
                return Err(c.err(
                    f("docking_port_m"),
                    s.docking_port_m,
                    format!(
                        "is {pd:.3} m from servicers[{j}].docking_port_m, closer than controller.servicer_safety_distance_m = {}: both cannot dock",
                        controller.servicer_safety_distance_m
                    ),
                ));
            }
        }
        servicers.push(cfg);
    }
    Ok(servicers)
}

/// The docking ports sweep the sphere of their radius as the target tumbles: no obstacle may
/// reach into it.
fn check_port_sweep(
    c: &Checker,
    file: &ScenarioFile,
    servicers: &[ServicerConfig],
    obstacles: &[Obstacle],
) -> Result<(), ScenarioError> {
    let port_radius = servicers
        .iter()
        .map(|s| s.docking_port_m.norm())
        .fold(0.0, f64::max);
    for (o, ob) in obstacles.iter().enumerate() {
        let gap = ob.center_m.norm() - ob.radius_m;
        if gap < port_radius {
            return Err(c.err(
                format!("obstacles[{o}]"),
                file.obstacles[o].center_m,
                format!(
                    "its surface reaches to {gap:.3} m from the target centre (negative: it holds the centre), inside the sphere of radius {port_radius:.3} m that the docking ports sweep as the target tumbles"
                ),
            ));
        }
    }
    Ok(())
}

/// Memory: the recorded samples and the condensed QPs must stay bounded.
fn check_memory(
    c: &Checker,
    sim: &SimConfig,
    controller: &ControllerConfig,
    ns: usize,
    no: usize,
) -> Result<(), ScenarioError> {
    let samples = (sim.mpc_steps + 1).saturating_mul(ns);
    if samples > MAX_SAMPLES {
        return Err(c.err(
            "sim.duration_s",
            sim.duration_s,
            format!(
                "with {ns} servicers the run would record {samples} samples, more than {MAX_SAMPLES}: shorten the run or lengthen sim.mpc_dt_s"
            ),
        ));
    }
    let n = controller.horizon;
    let entries = ns.saturating_mul(MpcLayout::new(n, ns - 1, no).matrix_entries());
    if entries > MAX_QP_ENTRIES {
        return Err(c.err(
            "controller.horizon",
            n,
            format!(
                "with {ns} servicers and {} obstacles the condensed QPs would hold {entries} matrix entries, more than {MAX_QP_ENTRIES}: shorten the horizon or use fewer bodies",
                no
            ),
        ));
    }
    Ok(())
}

/// `[success]`.
fn success_section(c: &Checker, sc: &SuccessSection) -> Result<SuccessConfig, ScenarioError> {
    Ok(SuccessConfig {
        position_tol_m: c.positive("success.position_tol_m", sc.position_tol_m)?,
        velocity_tol_mps: c.positive("success.velocity_tol_mps", sc.velocity_tol_mps)?,
        attitude_tol_rad: c.positive("success.attitude_tol_rad", sc.attitude_tol_rad)?,
        angular_velocity_tol_radps: c.positive(
            "success.angular_velocity_tol_radps",
            sc.angular_velocity_tol_radps,
        )?,
    })
}

/// A rejected `[controller.active_set]` setting, named by its field.
fn active_set_error(
    c: &Checker,
    s: &crate::qp::ActiveSetSettings,
    e: crate::qp::ActiveSetSettingsError,
) -> ScenarioError {
    match e {
        crate::qp::ActiveSetSettingsError::BadTolerance { name, value } => c.err(
            format!("controller.active_set.{name}"),
            value,
            "must be a finite number ≥ 0",
        ),
        crate::qp::ActiveSetSettingsError::ZeroMaxIter => c.err(
            "controller.active_set.max_iter",
            s.max_iter,
            "must be at least 1",
        ),
    }
}

/// A name is used as a directory name (`out/<name>`): it must not be able to point elsewhere.
fn check_name(c: &Checker, name: &str) -> Result<(), ScenarioError> {
    let ok_char = |ch: char| ch.is_ascii_alphanumeric() || matches!(ch, '-' | '_' | '.');
    let reason = if name.is_empty() {
        Some("must not be empty".to_owned())
    } else if name.chars().count() > MAX_NAME_LEN {
        Some(format!("must be at most {MAX_NAME_LEN} characters"))
    } else if !name.chars().all(ok_char) {
        Some(
            "may hold only ASCII letters, digits, `-`, `_` and `.` (it names the output directory)"
                .to_owned(),
        )
    } else if name.starts_with('.') {
        Some("must not start with `.` (it names the output directory)".to_owned())
    } else {
        None
    };
    match reason {
        Some(r) => Err(c.err("name", name, r)),
        None => Ok(()),
    }
}
