//! Validation of a parsed [`ScenarioFile`] into a [`Scenario`].

use nalgebra::{Matrix3, Vector3};
use std::path::{Path, PathBuf};

use super::schema::{InertiaSpec, MotionKind, ScenarioFile};
use super::{
    ControllerConfig, Obstacle, Scenario, ScenarioError, ServicerConfig, SimConfig, SuccessConfig,
    TargetConfig,
};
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
        let scale = j.abs().max().max(f64::MIN_POSITIVE);
        if (j - j.transpose()).abs().max() > 1e-9 * scale {
            return Err(self.err(field, spec, "an inertia matrix must be symmetric"));
        }
        let eig = j.symmetric_eigenvalues();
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

    // [sim]
    let s = &file.sim;
    let duration_s = c.positive("sim.duration_s", s.duration_s)?;
    let mpc_dt_s = c.positive("sim.mpc_dt_s", s.mpc_dt_s)?;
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
    let mpc_steps = steps.round().max(1.0) as usize;
    let sim = SimConfig {
        duration_s,
        mpc_dt_s,
        integrator_dt_s,
        substeps: substeps as usize,
        mpc_steps,
        truth: s.truth,
        control: s.control,
    };

    // [orbit]
    let o = &file.orbit;
    let a = c.positive("orbit.semi_major_axis_m", o.semi_major_axis_m)?;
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
    let orbit = KeplerElements {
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
    };

    // [controller]
    let k = &file.controller;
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
    let q_weights = [
        c.non_negative("controller.q_position", k.q_position)?,
        c.non_negative("controller.q_velocity", k.q_velocity)?,
        c.non_negative("controller.q_attitude", k.q_attitude)?,
        c.non_negative("controller.q_angular_velocity", k.q_angular_velocity)?,
    ];
    let r_weights = [
        c.positive("controller.r_force", k.r_force)?,
        c.positive("controller.r_torque", k.r_torque)?,
    ];
    let r_hold0 = c.positive(
        "controller.holding_radius_initial_m",
        k.holding_radius_initial_m,
    )?;
    let r_hold_min = c.positive("controller.holding_radius_min_m", k.holding_radius_min_m)?;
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
    let controller = ControllerConfig {
        horizon: k.horizon,
        kp,
        kv,
        kc,
        kw,
        q_weights,
        r_weights,
        max_velocity_mps: c.positive("controller.max_velocity_mps", k.max_velocity_mps)?,
        max_angular_velocity_radps: c.positive(
            "controller.max_angular_velocity_radps",
            k.max_angular_velocity_radps,
        )?,
        servicer_safety_distance_m: c.positive(
            "controller.servicer_safety_distance_m",
            k.servicer_safety_distance_m,
        )?,
        holding_radius_initial_m: r_hold0,
        holding_radius_min_m: r_hold_min,
        holding_radius_scale: gamma,
        holding_radius_eval_distance_m: c.non_negative(
            "controller.holding_radius_eval_distance_m",
            k.holding_radius_eval_distance_m,
        )?,
        solver: k.solver,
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
        keep_out_margin_m: c.non_negative("controller.keep_out_margin_m", k.keep_out_margin_m)?,
        reference_fallback: k.reference_fallback,
        soft_penalty_l1: c.positive("controller.soft_penalty_l1", k.soft_penalty_l1)?,
        soft_penalty_l2: c.positive("controller.soft_penalty_l2", k.soft_penalty_l2)?,
    };

    // [target]
    let t = &file.target;
    let w_d = c.finite3("target.angular_velocity_radps", t.angular_velocity_radps)?;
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
        angular_acceleration_radps2: c.finite3(
            "target.angular_acceleration_radps2",
            t.angular_acceleration_radps2,
        )?,
        initial_rotation_vector_rad: c.finite3(
            "target.initial_rotation_vector_rad",
            t.initial_rotation_vector_rad,
        )?,
        inertia_kgm2: inertia,
    };

    // [[obstacles]]
    if file.obstacles.len() > MAX_BODIES {
        return Err(c.err(
            "obstacles",
            file.obstacles.len(),
            format!("at most {MAX_BODIES} obstacles"),
        ));
    }
    let mut obstacles = Vec::with_capacity(file.obstacles.len());
    for (i, ob) in file.obstacles.iter().enumerate() {
        obstacles.push(Obstacle {
            center_m: c.finite3(&format!("obstacles[{i}].center_m"), ob.center_m)?,
            radius_m: c.positive(&format!("obstacles[{i}].radius_m"), ob.radius_m)?,
        });
    }

    // [servicer_defaults] and [[servicers]]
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
        let cfg = ServicerConfig {
            id: i + 1,
            mass_kg: c.positive(&mass_field, mass)?,
            inertia_kgm2: c.inertia(&inertia_field, inertia_spec)?,
            angular_momentum: c.finite3(&lf, l)?,
            max_force_n: c.positive(&ff, fmax)?,
            max_torque_nm: c.positive(&tf, tmax)?,
            initial_rotation_vector_rad: c.finite3(
                &f("initial_rotation_vector_rad"),
                s.initial_rotation_vector_rad,
            )?,
            initial_angular_velocity_radps: c.finite3(
                &f("initial_angular_velocity_radps"),
                s.initial_angular_velocity_radps,
            )?,
            initial_position_m: c.finite3(&f("initial_position_m"), s.initial_position_m)?,
            initial_velocity_mps: c.finite3(&f("initial_velocity_mps"), s.initial_velocity_mps)?,
            docking_port_m: c.finite3(&f("docking_port_m"), s.docking_port_m)?,
        };
        // Geometry of this servicer against the keep-out zones.
        let port = cfg.docking_port_m.norm();
        if port < controller.holding_radius_min_m * (1.0 - 1e-9) {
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

    // [success]
    let sc = &file.success;
    let success = SuccessConfig {
        position_tol_m: c.positive("success.position_tol_m", sc.position_tol_m)?,
        velocity_tol_mps: c.positive("success.velocity_tol_mps", sc.velocity_tol_mps)?,
        attitude_tol_rad: c.positive("success.attitude_tol_rad", sc.attitude_tol_rad)?,
        angular_velocity_tol_radps: c.positive(
            "success.angular_velocity_tol_radps",
            sc.angular_velocity_tol_radps,
        )?,
    };

    // [dispersion]
    super::dispersion::check(&file.dispersion, source)?;

    Ok(Scenario {
        name: file.name.clone(),
        source: source.to_path_buf(),
        sim,
        orbit,
        j2: file.orbit.j2,
        target,
        servicers,
        controller,
        obstacles,
        success,
        file,
    })
}
