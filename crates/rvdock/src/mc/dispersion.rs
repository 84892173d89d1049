//! Drawing one dispersed run from a base scenario and a run seed.
//!
//! [`draw`] turns `(base scenario, seed)` into a [`DispersedRun`]: the scenario with dispersed
//! initial conditions and obstacle centres (what the run starts from, and what the controllers
//! are built from, with the nominal masses), and the [`Perturbations`] of the plant that the
//! controllers do not know (true mass and inertia, actuator errors, navigation noise). What
//! each `[dispersion]` entry means is documented in [`crate::scenario::dispersion`].
//!
//! # Draws
//!
//! Four independent streams ([`Stream`]) serve four purposes. Within a stream the draws are
//! made in a fixed order, and every draw is made whether or not its σ is 0 (a zero σ only
//! skips applying it), so that switching one dispersion on or off leaves the others' samples
//! unchanged (common random numbers across campaigns).
//!
//! * **Initial** — per servicer: position, velocity, attitude, rate (3 normals each); then the
//!   target: rate, attitude; then each obstacle centre. The attitudes compose on the right,
//!   `R ← R exp(δφ^×)` (a body-frame error), and the file's rotation vector becomes
//!   `log(exp(φ₀^×) exp(δφ^×))`. The result must pass the scenario validation; if it does not
//!   (a start inside a keep-out zone or too close to another servicer, a target rate above
//!   `ω_max`), the whole initial draw is redrawn, at most [`MAX_ATTEMPTS`] times.
//! * **Bodies** — per servicer: the mass factor `1 + σ_m n` (redrawn while ≤ 0) and the
//!   principal-moment factors `1 + σ_J n_k` (redrawn while a moment is ≤ 0 or the triangle
//!   inequality breaks). A diagonal inertia is scaled on its diagonal; a full one in its
//!   principal frame, `J = V diag(λ_k (1 + δ_k)) Vᵀ`.
//! * **Actuators** — per servicer, for the force and then the torque: the scale factors
//!   `1 + σ_s n_k` (redrawn while ≤ 0), then the misalignment: an axis uniform on the sphere
//!   (a normalized normal triple) and an angle uniform in `[0, a]`.
//! * **Navigation** — seeds the [sensor chain](crate::plant::sensor) of the run: the noise of
//!   the complete solution every integrator step (`[navigation] filter = "none"`) or of each
//!   raw sensor at its rate (`"kalman"`), with the `[dispersion] nav_*` 1-σ. The dispersed
//!   scenario keeps what its servicers assume of their sensors and actuators (the
//!   `[navigation.kalman]` defaults drawn from `[dispersion]`, written out), since its
//!   `[dispersion]` is cleared.
//!
//! With every σ zero the dispersed scenario *is* the base scenario (no field is rewritten) and
//! the perturbations are [`Perturbations::none`], so the run is bitwise the nominal one.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use super::seed::{normal, stream, stream_seed, uniform, Stream};
use crate::math::so3;
use crate::plant::{NavigationNoise, Perturbations, ServicerPerturbation};
use crate::scenario::{DispersionSection, Scenario, ScenarioError};

/// The most initial-condition draws tried before a run is given up as [`DrawError`].
pub const MAX_ATTEMPTS: u32 = 1000;

/// The most rejected initial draws whose reasons a [`DrawRecord`] keeps.
const MAX_REASONS: usize = 8;

/// No valid initial condition could be drawn.
#[derive(Debug, thiserror::Error)]
#[error(
    "seed {seed}: no valid initial condition in {attempts} draws; the last was rejected by: {last}"
)]
pub struct DrawError {
    /// The run seed.
    pub seed: u64,
    /// Draws tried.
    pub attempts: u32,
    /// The validation error of the last one.
    pub last: ScenarioError,
}

/// One servicer's draws, as applied.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServicerDraw {
    /// 1-based id.
    pub id: usize,
    /// `r(0)` in LVLH (m).
    pub initial_position_m: [f64; 3],
    /// `ṙ(0)` in LVLH (m/s).
    pub initial_velocity_mps: [f64; 3],
    /// `φ(0)` (rad).
    pub initial_rotation_vector_rad: [f64; 3],
    /// `ω(0)` (rad/s, body).
    pub initial_angular_velocity_radps: [f64; 3],
    /// The controller's mass (kg).
    pub nominal_mass_kg: f64,
    /// The true mass (kg).
    pub true_mass_kg: f64,
    /// The controller's inertia (kg m², row-major).
    pub nominal_inertia_kgm2: [[f64; 3]; 3],
    /// The true inertia (kg m², row-major).
    pub true_inertia_kgm2: [[f64; 3]; 3],
    /// Force scale factors `1 + s_k` per body axis.
    pub force_scale: [f64; 3],
    /// Force misalignment rotation vector `θ` (rad).
    pub force_misalignment_rad: [f64; 3],
    /// Torque scale factors per body axis.
    pub torque_scale: [f64; 3],
    /// Torque misalignment rotation vector (rad).
    pub torque_misalignment_rad: [f64; 3],
}

/// Everything a run drew, for `dispersion.json` and for explaining a failure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrawRecord {
    /// The run seed.
    pub seed: u64,
    /// The `[dispersion]` drawn from.
    pub dispersion: DispersionSection,
    /// Rejected initial draws before the accepted one.
    pub redraws: u32,
    /// Why the first few were rejected.
    pub redraw_reasons: Vec<String>,
    /// `ω_d(0)` (rad/s, body).
    pub target_angular_velocity_radps: [f64; 3],
    /// `φ_d(0)` (rad).
    pub target_initial_rotation_vector_rad: [f64; 3],
    /// Per servicer.
    pub servicers: Vec<ServicerDraw>,
    /// Obstacle centres (m, LVLH).
    pub obstacle_centers_m: Vec<[f64; 3]>,
}

/// One run of a campaign, ready to simulate with [`crate::sim::run_perturbed`].
#[derive(Debug, Clone)]
pub struct DispersedRun {
    /// The run seed.
    pub seed: u64,
    /// The dispersed scenario (its `[dispersion]` cleared, what its servicers assume of their
    /// sensors and actuators written into `[navigation.kalman]`): initial conditions, target
    /// and obstacles as drawn, the nominal mass properties.
    pub scenario: Scenario,
    /// What the truth does differently from the scenario.
    pub perturbations: Perturbations,
    /// The account of the draws.
    pub record: DrawRecord,
}

fn n3(rng: &mut rand_pcg::Pcg64) -> Vector3<f64> {
    Vector3::new(normal(rng), normal(rng), normal(rng))
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|k| m[(i, k)]))
}

/// `log(exp(φ₀^×) exp(δ^×))`.
fn compose(phi0: [f64; 3], delta: &Vector3<f64>) -> [f64; 3] {
    arr(&so3::log(
        &(so3::exp(&Vector3::from(phi0)) * so3::exp(delta)),
    ))
}

/// Principal moments valid for a rigid body: all positive, and `λ_a + λ_b ≥ λ_c`.
pub fn physical_moments(l: &[f64; 3]) -> bool {
    l.iter().all(|&x| x > 0.0 && x.is_finite())
        && l[0] + l[1] >= l[2]
        && l[1] + l[2] >= l[0]
        && l[0] + l[2] >= l[1]
}

/// The true inertia for principal-moment factors `1 + δ_k`: on the diagonal of a diagonal `J`,
/// in the principal frame otherwise. `None` if the result is not physical.
fn scale_inertia(j: &Matrix3<f64>, delta: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let off = j[(0, 1)] != 0.0
        || j[(0, 2)] != 0.0
        || j[(1, 2)] != 0.0
        || j[(1, 0)] != 0.0
        || j[(2, 0)] != 0.0
        || j[(2, 1)] != 0.0;
    if !off {
        let l = [
            j[(0, 0)] * (1.0 + delta.x),
            j[(1, 1)] * (1.0 + delta.y),
            j[(2, 2)] * (1.0 + delta.z),
        ];
        return physical_moments(&l).then(|| Matrix3::from_diagonal(&Vector3::from(l)));
    }
    let eig = j.symmetric_eigen();
    let l = [
        eig.eigenvalues[0] * (1.0 + delta.x),
        eig.eigenvalues[1] * (1.0 + delta.y),
        eig.eigenvalues[2] * (1.0 + delta.z),
    ];
    if !physical_moments(&l) {
        return None;
    }
    let v = eig.eigenvectors;
    let m = v * Matrix3::from_diagonal(&Vector3::from(l)) * v.transpose();
    Some(0.5 * (m + m.transpose()))
}

/// Scale factors `1 + σ n_k`, redrawn while any is ≤ 0.
fn scale_factors(rng: &mut rand_pcg::Pcg64, sigma: f64) -> Vector3<f64> {
    loop {
        let s = Vector3::repeat(1.0) + n3(rng) * sigma;
        if s.iter().all(|&x| x > 0.0) {
            return s;
        }
    }
}

/// A rotation vector with an axis uniform on the sphere and an angle uniform in `[0, a]`.
fn misalignment(rng: &mut rand_pcg::Pcg64, a: f64) -> Vector3<f64> {
    let axis = loop {
        let v = n3(rng);
        let n = v.norm();
        if n > 1e-12 {
            break v / n;
        }
    };
    axis * (a * uniform(rng))
}

/// Draw run `seed` of a campaign over `base` (see the module docs for the order and rules).
pub fn draw(base: &Scenario, seed: u64) -> Result<DispersedRun, DrawError> {
    let d = *base.dispersion();
    let ns = base.servicers.len();

    // Initial conditions, target, obstacles.
    let mut rng = stream(seed, Stream::Initial);
    let mut redraws = 0;
    let mut reasons = Vec::new();
    let scenario = if d.is_zero() {
        base.clone()
    } else {
        loop {
            let mut file = base.file.clone();
            file.dispersion = DispersionSection::default();
            file.navigation = base.navigation_resolved();
            for s in file.servicers.iter_mut() {
                let (dr, dv, dphi, dw) = (n3(&mut rng), n3(&mut rng), n3(&mut rng), n3(&mut rng));
                if d.initial_position_m > 0.0 {
                    s.initial_position_m =
                        arr(&(Vector3::from(s.initial_position_m) + dr * d.initial_position_m));
                }
                if d.initial_velocity_mps > 0.0 {
                    s.initial_velocity_mps =
                        arr(&(Vector3::from(s.initial_velocity_mps) + dv * d.initial_velocity_mps));
                }
                if d.initial_attitude_rad > 0.0 {
                    s.initial_rotation_vector_rad = compose(
                        s.initial_rotation_vector_rad,
                        &(dphi * d.initial_attitude_rad),
                    );
                }
                if d.initial_angular_velocity_radps > 0.0 {
                    s.initial_angular_velocity_radps =
                        arr(&(Vector3::from(s.initial_angular_velocity_radps)
                            + dw * d.initial_angular_velocity_radps));
                }
            }
            let (dw, dphi) = (n3(&mut rng), n3(&mut rng));
            let t = &mut file.target;
            if d.target_angular_velocity_radps > 0.0 {
                t.angular_velocity_radps = arr(&(Vector3::from(t.angular_velocity_radps)
                    + dw * d.target_angular_velocity_radps));
            }
            if d.target_attitude_rad > 0.0 {
                t.initial_rotation_vector_rad = compose(
                    t.initial_rotation_vector_rad,
                    &(dphi * d.target_attitude_rad),
                );
            }
            for o in file.obstacles.iter_mut() {
                let dc = n3(&mut rng);
                if d.obstacle_center_m > 0.0 {
                    o.center_m = arr(&(Vector3::from(o.center_m) + dc * d.obstacle_center_m));
                }
            }
            match Scenario::from_parsed(file, &base.source) {
                Ok(sc) => break sc,
                Err(e) => {
                    redraws += 1;
                    if redraws >= MAX_ATTEMPTS {
                        return Err(DrawError {
                            seed,
                            attempts: redraws,
                            last: e,
                        });
                    }
                    if reasons.len() < MAX_REASONS {
                        reasons.push(e.to_string());
                    }
                }
            }
        }
    };

    // True mass properties.
    let mut rng = stream(seed, Stream::Bodies);
    let mut bodies = Vec::with_capacity(ns);
    for s in &base.servicers {
        let mass = loop {
            let f = 1.0 + d.mass_fraction * normal(&mut rng);
            if f > 0.0 {
                break if d.mass_fraction > 0.0 {
                    s.mass_kg * f
                } else {
                    s.mass_kg
                };
            }
        };
        let inertia = loop {
            let delta = n3(&mut rng) * d.inertia_fraction;
            if d.inertia_fraction == 0.0 {
                break s.inertia_kgm2;
            }
            if let Some(j) = scale_inertia(&s.inertia_kgm2, &delta) {
                break j;
            }
        };
        bodies.push((mass, inertia));
    }

    // Actuators.
    let mut rng = stream(seed, Stream::Actuators);
    let mut act = Vec::with_capacity(ns);
    for _ in 0..ns {
        let mut one = |sigma: f64| {
            let s = scale_factors(&mut rng, sigma);
            let th = misalignment(&mut rng, d.actuator_misalignment_rad);
            let s = if sigma > 0.0 { s } else { Vector3::repeat(1.0) };
            let e = (sigma > 0.0 || d.actuator_misalignment_rad > 0.0)
                .then(|| so3::exp(&th).into_inner() * Matrix3::from_diagonal(&s));
            (s, th, e)
        };
        let f = one(d.actuator_force_scale);
        let t = one(d.actuator_torque_scale);
        act.push((f, t));
    }

    let perturbations = Perturbations {
        servicers: bodies
            .iter()
            .zip(&act)
            .map(|(&(mass_kg, inertia_kgm2), (f, t))| ServicerPerturbation {
                mass_kg,
                inertia_kgm2,
                force_error: f.2,
                torque_error: t.2,
            })
            .collect(),
        navigation: NavigationNoise {
            position_m: d.nav_position_m,
            velocity_mps: d.nav_velocity_mps,
            attitude_rad: d.nav_attitude_rad,
            angular_velocity_radps: d.nav_angular_velocity_radps,
        },
        navigation_seed: stream_seed(seed, Stream::Navigation),
    };
    let record = DrawRecord {
        seed,
        dispersion: d,
        redraws,
        redraw_reasons: reasons,
        target_angular_velocity_radps: arr(&scenario.target.angular_velocity_radps),
        target_initial_rotation_vector_rad: arr(&scenario.target.initial_rotation_vector_rad),
        servicers: scenario
            .servicers
            .iter()
            .zip(&bodies)
            .zip(&act)
            .map(|((s, &(m, j)), (f, t))| ServicerDraw {
                id: s.id,
                initial_position_m: arr(&s.initial_position_m),
                initial_velocity_mps: arr(&s.initial_velocity_mps),
                initial_rotation_vector_rad: arr(&s.initial_rotation_vector_rad),
                initial_angular_velocity_radps: arr(&s.initial_angular_velocity_radps),
                nominal_mass_kg: s.mass_kg,
                true_mass_kg: m,
                nominal_inertia_kgm2: rows(&s.inertia_kgm2),
                true_inertia_kgm2: rows(&j),
                force_scale: arr(&f.0),
                force_misalignment_rad: arr(&f.1),
                torque_scale: arr(&t.0),
                torque_misalignment_rad: arr(&t.1),
            })
            .collect(),
        obstacle_centers_m: scenario
            .obstacles
            .iter()
            .map(|o| arr(&o.center_m))
            .collect(),
    };
    Ok(DispersedRun {
        seed,
        scenario,
        perturbations,
        record,
    })
}
