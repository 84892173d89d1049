//! Translational truth: the target's orbit (the LVLH origin) and the servicers' motion
//! relative to it (docs/design.md, § Relative translation).
//!
//! Two models, [`TranslationModel`]:
//!
//! * **`Nonlinear { j2 }`** — target and servicers under point-mass gravity `g₀(r) = −μ r/|r|³`,
//!   plus the J2 zonal term if `j2` is set. The target's ECI state `(r_t, v_t)` is integrated
//!   directly. A servicer is carried as its ECI *offset* `(δr, δv)` from the target, with
//!
//!   ```text
//!   δr̈ = g(r_t + δr) − g(r_t) + a_i
//!   ```
//!
//!   where the point-mass part of the difference is evaluated in Encke/Battin form, free of
//!   cancellation (see [`point_mass_difference_mps2`]), and `a_i` is the servicer's thrust
//!   acceleration. The output is `ρ = R_OI δr`, `ρ' = R_OI δv − ω_O × ρ` (rotating-frame
//!   derivative) in the exact LVLH frame of the propagated target ([`LvlhFrame`]).
//! * **`Cw`** — the paper's eq. (1), `ρ̈ = A_v ρ' + A_r ρ + a_i`, with
//!   `A_v = [[0, 2n, 0], [−2n, 0, 0], [0, 0, 0]]`, `A_r = diag(3n², 0, −n²)`, integrated in
//!   LVLH coordinates. The LVLH frame then rotates uniformly at `n` about `ẑ_O`, starting from
//!   the LVLH frame of the initial elements, and the target "orbit" is the circular reference
//!   orbit of radius `a` through the initial radial direction.
//!
//! See the [module docs](super) for the step-holding assumptions.

use nalgebra::{Rotation3, SVector, Vector3, Vector6};

use super::integrator::rk4_step;
use crate::math::orbit::{J2_EARTH, R_EARTH_M};
use crate::math::{KeplerElements, LvlhFrame, MU_EARTH_M3PS2};

/// Which translational truth model drives the servicers (`[sim] truth`; docs/design.md,
/// § Relative translation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TranslationModel {
    /// Nonlinear two-body motion of target and servicers, optionally with the J2 zonal term on
    /// both (`j2 = true`), relative state expressed in the exact (possibly eccentric,
    /// non-uniformly rotating) LVLH frame.
    Nonlinear {
        /// Add the J2 zonal acceleration ([`j2_accel_mps2`]) to every body.
        j2: bool,
    },
    /// The linear Clohessy–Wiltshire model of the paper, eq. (1), about a circular reference
    /// orbit of mean motion `n = sqrt(μ/a³)`.
    Cw,
}

/// The J2 zonal acceleration (m/s²) at ECI position `r_m` (m):
///
/// ```text
/// a_J2 = −(3/2) J₂ μ R_E² / r⁵ · [ x (1 − 5 z²/r²),  y (1 − 5 z²/r²),  z (3 − 5 z²/r²) ]
/// ```
///
/// the negative gradient of `U_J2 = (μ/r) J₂ (R_E/r)² (3 z²/r² − 1)/2`
/// ([`J2_EARTH`], [`R_EARTH_M`]; ECI z is Earth's spin axis).
pub fn j2_accel_mps2(r_m: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r_m.norm_squared();
    let r = r2.sqrt();
    let k = -1.5 * J2_EARTH * MU_EARTH_M3PS2 * R_EARTH_M * R_EARTH_M / (r2 * r2 * r);
    let s = r_m.z * r_m.z / r2;
    Vector3::new(
        k * r_m.x * (1.0 - 5.0 * s),
        k * r_m.y * (1.0 - 5.0 * s),
        k * r_m.z * (3.0 - 5.0 * s),
    )
}

/// Time derivative of [`j2_accel_mps2`] along a trajectory with velocity `v_mps`, analytic:
/// with `k = −(3/2) J₂ μ R_E²`, `s = z²/r²`, `ṡ = 2 z ż/r² − 2 s (r·v)/r²`,
///
/// ```text
/// d/dt a_J2 = −5 k (r·v)/r⁷ · [x(1−5s), y(1−5s), z(3−5s)]
///             + k/r⁵ · [ẋ(1−5s) − 5xṡ, ẏ(1−5s) − 5yṡ, ż(3−5s) − 5zṡ]
/// ```
pub fn j2_jerk_mps3(r_m: &Vector3<f64>, v_mps: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r_m.norm_squared();
    let r = r2.sqrt();
    let k = -1.5 * J2_EARTH * MU_EARTH_M3PS2 * R_EARTH_M * R_EARTH_M;
    let r5 = r2 * r2 * r;
    let rv = r_m.dot(v_mps);
    let s = r_m.z * r_m.z / r2;
    let s_dot = 2.0 * r_m.z * v_mps.z / r2 - 2.0 * s * rv / r2;
    let shape = Vector3::new(
        r_m.x * (1.0 - 5.0 * s),
        r_m.y * (1.0 - 5.0 * s),
        r_m.z * (3.0 - 5.0 * s),
    );
    let shape_dot = Vector3::new(
        v_mps.x * (1.0 - 5.0 * s) - 5.0 * r_m.x * s_dot,
        v_mps.y * (1.0 - 5.0 * s) - 5.0 * r_m.y * s_dot,
        v_mps.z * (3.0 - 5.0 * s) - 5.0 * r_m.z * s_dot,
    );
    shape * (-5.0 * k * rv / (r5 * r2)) + shape_dot * (k / r5)
}

/// Gravitational acceleration (m/s²) at ECI position `r_m`: `g(r) = −μ r/|r|³`, plus
/// [`j2_accel_mps2`] if `j2`.
pub fn gravity_mps2(r_m: &Vector3<f64>, j2: bool) -> Vector3<f64> {
    let r2 = r_m.norm_squared();
    let g0 = r_m * (-MU_EARTH_M3PS2 / (r2 * r2.sqrt()));
    if j2 {
        g0 + j2_accel_mps2(r_m)
    } else {
        g0
    }
}

/// Jerk (m/s³) of a body in free fall at `(r_m, v_mps)`: `d/dt g(r(t)) = ∇g · v`. Point mass:
/// `−μ/r³ (v − 3 (r·v)/r² r)`; plus [`j2_jerk_mps3`] if `j2`. Used for `ω̇_O` of the LVLH
/// frame.
pub fn gravity_jerk_mps3(r_m: &Vector3<f64>, v_mps: &Vector3<f64>, j2: bool) -> Vector3<f64> {
    let r2 = r_m.norm_squared();
    let r3 = r2 * r2.sqrt();
    let j0 = (v_mps - r_m * (3.0 * r_m.dot(v_mps) / r2)) * (-MU_EARTH_M3PS2 / r3);
    if j2 {
        j0 + j2_jerk_mps3(r_m, v_mps)
    } else {
        j0
    }
}

/// The point-mass gravity difference `g₀(r_t + δr) − g₀(r_t)` (m/s²) without cancellation
/// (Encke's method, Battin's `f(q)`):
///
/// ```text
/// q    = δr·(2 r_t + δr) / |r_t|²          (so |r_t + δr|² = |r_t|² (1 + q))
/// f(q) = q (3 + 3q + q²) / (1 + (1 + q)^{3/2})   (= (1 + q)^{3/2} − 1)
/// g₀(r_t + δr) − g₀(r_t) = −μ / |r_t + δr|³ · (δr − f(q) r_t)
/// ```
///
/// Every term is of the size of the result, so the relative accuracy is that of float64 even
/// for `|δr| ≪ |r_t|` (metres against 7e6 m).
pub fn point_mass_difference_mps2(r_t_m: &Vector3<f64>, dr_m: &Vector3<f64>) -> Vector3<f64> {
    let rt2 = r_t_m.norm_squared();
    let q = dr_m.dot(&(r_t_m * 2.0 + dr_m)) / rt2;
    let s = 1.0 + q;
    let s32 = s * s.sqrt();
    let fq = q * (3.0 + q * (3.0 + q)) / (1.0 + s32);
    let rs3 = rt2 * rt2.sqrt() * s32;
    (dr_m - r_t_m * fq) * (-MU_EARTH_M3PS2 / rs3)
}

/// The full gravity difference `g(r_t + δr) − g(r_t)` (m/s²): [`point_mass_difference_mps2`]
/// plus, if `j2`, the plain difference of two [`j2_accel_mps2`] evaluations. The J2 term is
/// ~1.5e-2 m/s² in LEO, so the rounding of that difference is ~1e-18 m/s² — below a
/// picometre over an orbit — and needs no special form.
pub fn gravity_difference_mps2(
    r_t_m: &Vector3<f64>,
    dr_m: &Vector3<f64>,
    j2: bool,
) -> Vector3<f64> {
    let d0 = point_mass_difference_mps2(r_t_m, dr_m);
    if j2 {
        d0 + (j2_accel_mps2(&(r_t_m + dr_m)) - j2_accel_mps2(r_t_m))
    } else {
        d0
    }
}

/// The target's orbit (the LVLH origin).
#[derive(Debug, Clone, PartialEq)]
pub struct TargetOrbit {
    model: TranslationModel,
    /// Time since the initial elements (s).
    t_s: f64,
    /// Mean motion of the initial elements (rad/s).
    n_radps: f64,
    /// Semi-major axis of the initial elements (m): the Cw reference radius.
    a_m: f64,
    /// ECI position of the target (m). Nonlinear: propagated; Cw: the initial one.
    r_m: Vector3<f64>,
    /// ECI velocity of the target (m/s). Nonlinear: propagated; Cw: the initial one.
    v_mps: Vector3<f64>,
    /// `R_OI` of the initial elements (Cw frame at t = 0).
    r_oi0: Rotation3<f64>,
    /// The LVLH frame of the current state ([`TargetOrbit::lvlh`]), formed once per step:
    /// every servicer's state, sensor and monitor reads it.
    frame: LvlhFrame,
}

impl TargetOrbit {
    /// The target at the given elements (`μ` = [`MU_EARTH_M3PS2`]), time 0.
    pub fn new(elements: &KeplerElements, model: TranslationModel) -> Self {
        let (r_m, v_mps) = elements.to_eci(MU_EARTH_M3PS2);
        let frame0 = LvlhFrame::from_eci(&r_m, &v_mps, &Vector3::zeros(), &Vector3::zeros());
        let mut orbit = Self {
            model,
            t_s: 0.0,
            n_radps: elements.mean_motion_radps(MU_EARTH_M3PS2),
            a_m: elements.semi_major_axis_m,
            r_m,
            v_mps,
            r_oi0: frame0.r_oi,
            frame: frame0,
        };
        orbit.frame = orbit.frame_of_state();
        orbit
    }

    /// Time since the initial elements (s).
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// The translational model.
    pub fn model(&self) -> TranslationModel {
        self.model
    }

    /// `n = sqrt(μ/a³)` of the initial elements (rad/s).
    pub fn mean_motion_radps(&self) -> f64 {
        self.n_radps
    }

    /// `R_OI(t)` of the Cw frame: `exp(−n t ẑ^×) R_OI(0)` (from `Ṙ_OI = −ω_O^× R_OI`).
    fn cw_r_oi(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), -self.n_radps * self.t_s) * self.r_oi0
    }

    /// ECI state of the target centre of mass (m, m/s). For `Cw`: the circular reference
    /// orbit, `r = R_IO(t) [a, 0, 0]`, `v = R_IO(t) [0, n a, 0]`.
    pub fn eci_state(&self) -> (Vector3<f64>, Vector3<f64>) {
        match self.model {
            TranslationModel::Nonlinear { .. } => (self.r_m, self.v_mps),
            TranslationModel::Cw => {
                let r_io = self.frame.r_oi.inverse();
                (
                    r_io * Vector3::new(self.a_m, 0.0, 0.0),
                    r_io * Vector3::new(0.0, self.n_radps * self.a_m, 0.0),
                )
            }
        }
    }

    /// The current LVLH frame (`R_OI`, `ω_O`, `ω̇_O`).
    ///
    /// Nonlinear: exact, [`LvlhFrame::from_eci`] of the propagated state with its gravity
    /// ([`gravity_mps2`]) and analytic jerk ([`gravity_jerk_mps3`]); with J2 the frame's
    /// `ω_x = r (a·ẑ)/|h|` is non-zero. Cw: a circular frame rotating at constant `n` about
    /// `ẑ_O` from the LVLH frame of the initial elements (`ω_O = [0, 0, n]`, `ω̇_O = 0`).
    pub fn lvlh(&self) -> LvlhFrame {
        self.frame
    }

    /// [`TargetOrbit::lvlh`] formed from the current state.
    fn frame_of_state(&self) -> LvlhFrame {
        match self.model {
            TranslationModel::Nonlinear { j2 } => LvlhFrame::from_eci(
                &self.r_m,
                &self.v_mps,
                &gravity_mps2(&self.r_m, j2),
                &gravity_jerk_mps3(&self.r_m, &self.v_mps, j2),
            ),
            TranslationModel::Cw => LvlhFrame {
                r_oi: self.cw_r_oi(),
                omega_radps: Vector3::new(0.0, 0.0, self.n_radps),
                omega_dot_radps2: Vector3::zeros(),
            },
        }
    }
}

/// How a [`RelativeState`] is stored; it follows the target's model and is converted (exactly,
/// through the current LVLH frame) if a state meets a target of the other model.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Repr {
    /// ECI offset from the target (Nonlinear): `δr` (m), `δv` (m/s).
    EciOffset(Vector3<f64>, Vector3<f64>),
    /// LVLH `ρ` (m) and rotating-frame `ρ'` (m/s) (Cw).
    Lvlh(Vector3<f64>, Vector3<f64>),
}

/// One servicer's translational truth, relative to the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeState {
    repr: Repr,
}

impl RelativeState {
    /// From LVLH position `ρ` (m) and rotating-frame velocity `ρ'` (m/s) at the target's
    /// current time.
    pub fn from_lvlh(
        target: &TargetOrbit,
        rho_m: &Vector3<f64>,
        rho_dot_mps: &Vector3<f64>,
    ) -> Self {
        let repr = match target.model {
            TranslationModel::Nonlinear { .. } => {
                let (dr, dv) = target.lvlh().relative_from_lvlh(rho_m, rho_dot_mps);
                Repr::EciOffset(dr, dv)
            }
            TranslationModel::Cw => Repr::Lvlh(*rho_m, *rho_dot_mps),
        };
        Self { repr }
    }

    /// `(ρ, ρ')` in LVLH (m, m/s).
    pub fn lvlh(&self, target: &TargetOrbit) -> (Vector3<f64>, Vector3<f64>) {
        match self.repr {
            Repr::EciOffset(dr, dv) => target.lvlh().relative_to_lvlh(&dr, &dv),
            Repr::Lvlh(rho, rho_dot) => (rho, rho_dot),
        }
    }

    /// ECI offset from the target `(δr, δv)` (m, m/s): `δr = R_IO ρ`, `δv = R_IO (ρ' + ω_O × ρ)`.
    pub fn eci_offset(&self, target: &TargetOrbit) -> (Vector3<f64>, Vector3<f64>) {
        match self.repr {
            Repr::EciOffset(dr, dv) => (dr, dv),
            Repr::Lvlh(rho, rho_dot) => target.lvlh().relative_from_lvlh(&rho, &rho_dot),
        }
    }
}

/// Advance the target and every servicer by `dt_s` with RK4.
///
/// `accel_lvlh_mps2[i]` is servicer i's thrust acceleration `f/m` (m/s²), in LVLH coordinates
/// at the step start; a servicer without an entry gets zero thrust, extra entries are ignored.
/// It is held constant over the step (zero-order hold):
///
/// * Nonlinear: constant **in ECI**, `a_I = R_OI(t₀)ᵀ a_O`, rotated once at the step start.
///   (A force fixed in LVLH would turn with the frame by `n dt` ≈ 1e-5 rad per 0.01 s step;
///   either is a ZOH of a body-fixed thruster whose body turns much faster, and the ECI hold
///   keeps the relative RK4 stage-consistent with the target's.)
/// * Cw: constant **in LVLH**, as in eq. (1).
///
/// Nonlinear: the target's RK4 is run once; its four stage positions are kept and every
/// servicer's offset RK4 uses them, which is exactly RK4 on the stacked
/// `[r_t, v_t, δr, δv]` (12 states), the target part being shared. Allocates nothing.
pub fn step_translation(
    target: &mut TargetOrbit,
    servicers: &mut [RelativeState],
    accel_lvlh_mps2: &[Vector3<f64>],
    dt_s: f64,
) {
    let accel = |i: usize| {
        accel_lvlh_mps2
            .get(i)
            .copied()
            .unwrap_or_else(Vector3::zeros)
    };
    match target.model {
        TranslationModel::Nonlinear { j2 } => {
            let frame0 = target.lvlh();
            let r_io0 = frame0.r_oi.inverse();
            let (r1, v1, stages) = target_rk4(&target.r_m, &target.v_mps, dt_s, j2);
            for (i, s) in servicers.iter_mut().enumerate() {
                let (dr, dv) = match s.repr {
                    Repr::EciOffset(dr, dv) => (dr, dv),
                    Repr::Lvlh(rho, rho_dot) => frame0.relative_from_lvlh(&rho, &rho_dot),
                };
                let a_eci = r_io0 * accel(i);
                let (dr1, dv1) = offset_rk4(&stages, &dr, &dv, &a_eci, dt_s, j2);
                s.repr = Repr::EciOffset(dr1, dv1);
            }
            target.r_m = r1;
            target.v_mps = v1;
        }
        TranslationModel::Cw => {
            let n = target.n_radps;
            for (i, s) in servicers.iter_mut().enumerate() {
                let (rho, rho_dot) = s.lvlh(target);
                let x = Vector6::new(rho.x, rho.y, rho.z, rho_dot.x, rho_dot.y, rho_dot.z);
                let x1 = rk4_step(|_t, x| cw_rhs(n, x, &accel(i)), target.t_s, &x, dt_s);
                s.repr = Repr::Lvlh(x1.fixed_rows::<3>(0).into(), x1.fixed_rows::<3>(3).into());
            }
        }
    }
    target.t_s += dt_s;
    target.frame = target.frame_of_state();
}

/// Paper eq. (1) as a first-order system: `[ρ; ρ']' = [ρ'; A_v ρ' + A_r ρ + a]`.
fn cw_rhs(n: f64, x: &SVector<f64, 6>, a: &Vector3<f64>) -> SVector<f64, 6> {
    let n2 = n * n;
    Vector6::new(
        x[3],
        x[4],
        x[5],
        2.0 * n * x[4] + 3.0 * n2 * x[0] + a.x,
        -2.0 * n * x[3] + a.y,
        -n2 * x[2] + a.z,
    )
}

/// RK4 of the target's `ṙ = v, v̇ = g(r)`, returning the new state and the four stage
/// positions `r + c_k h k_{k−1}` (`c = 0, ½, ½, 1`).
fn target_rk4(
    r: &Vector3<f64>,
    v: &Vector3<f64>,
    h: f64,
    j2: bool,
) -> (Vector3<f64>, Vector3<f64>, [Vector3<f64>; 4]) {
    let h2 = 0.5 * h;
    let (k1r, k1v) = (*v, gravity_mps2(r, j2));
    let r2 = r + k1r * h2;
    let (k2r, k2v) = (v + k1v * h2, gravity_mps2(&r2, j2));
    let r3 = r + k2r * h2;
    let (k3r, k3v) = (v + k2v * h2, gravity_mps2(&r3, j2));
    let r4 = r + k3r * h;
    let (k4r, k4v) = (v + k3v * h, gravity_mps2(&r4, j2));
    let w = h / 6.0;
    (
        r + (k1r + (k2r + k3r) * 2.0 + k4r) * w,
        v + (k1v + (k2v + k3v) * 2.0 + k4v) * w,
        [*r, r2, r3, r4],
    )
}

/// RK4 of the offset `δṙ = δv, δv̇ = g(r_t + δr) − g(r_t) + a`, with the target at its own RK4
/// stage positions `stages` (see [`target_rk4`]).
fn offset_rk4(
    stages: &[Vector3<f64>; 4],
    dr: &Vector3<f64>,
    dv: &Vector3<f64>,
    a: &Vector3<f64>,
    h: f64,
    j2: bool,
) -> (Vector3<f64>, Vector3<f64>) {
    let h2 = 0.5 * h;
    let acc = |k: usize, d: &Vector3<f64>| gravity_difference_mps2(&stages[k], d, j2) + a;
    let (k1r, k1v) = (*dv, acc(0, dr));
    let d2 = dr + k1r * h2;
    let (k2r, k2v) = (dv + k1v * h2, acc(1, &d2));
    let d3 = dr + k2r * h2;
    let (k3r, k3v) = (dv + k2v * h2, acc(2, &d3));
    let d4 = dr + k3r * h;
    let (k4r, k4v) = (dv + k3v * h, acc(3, &d4));
    let w = h / 6.0;
    (
        dr + (k1r + (k2r + k3r) * 2.0 + k4r) * w,
        dv + (k1v + (k2v + k3v) * 2.0 + k4v) * w,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r_t() -> Vector3<f64> {
        Vector3::new(6.1e6, -2.3e6, 3.0e6)
    }

    /// Encke's form against the naive difference, in the regime where the naive one is
    /// accurate (|δr| large enough that cancellation costs little), and against the linearised
    /// gradient `∇g₀ δr = −μ/r³ (δr − 3 (r̂·δr) r̂)` at small `δr`.
    #[test]
    fn encke_difference_matches_naive_and_gradient() {
        let rt = r_t();
        let big = Vector3::new(3.0e4, -1.0e4, 2.0e4);
        let naive = gravity_mps2(&(rt + big), false) - gravity_mps2(&rt, false);
        let enc = point_mass_difference_mps2(&rt, &big);
        assert!((naive - enc).norm() < 1e-12 * naive.norm().max(1e-30) + 1e-14);
        let small = Vector3::new(1e-3, 2e-3, -0.5e-3);
        let rn = rt.norm();
        let u = rt / rn;
        let lin = (small - u * (3.0 * u.dot(&small))) * (-MU_EARTH_M3PS2 / rn.powi(3));
        let enc = point_mass_difference_mps2(&rt, &small);
        // Second-order term ~ |δr|/r relative = 4e-10.
        assert!(
            (enc - lin).norm() < 1e-8 * lin.norm(),
            "{}",
            (enc - lin).norm()
        );
    }

    /// The analytic jerk against a central difference of the acceleration along the motion.
    #[test]
    fn jerk_matches_finite_difference() {
        let rt = r_t();
        let v = Vector3::new(1.0e3, 6.0e3, -4.0e3);
        for j2 in [false, true] {
            let h = 0.5;
            let fd =
                (gravity_mps2(&(rt + v * h), j2) - gravity_mps2(&(rt - v * h), j2)) / (2.0 * h);
            let an = gravity_jerk_mps3(&rt, &v, j2);
            assert!(
                (fd - an).norm() < 1e-6 * an.norm(),
                "j2 {j2}: {}",
                (fd - an).norm()
            );
            let fd2 = (j2_accel_mps2(&(rt + v * h)) - j2_accel_mps2(&(rt - v * h))) / (2.0 * h);
            let an2 = j2_jerk_mps3(&rt, &v);
            assert!((fd2 - an2).norm() < 1e-6 * an2.norm());
        }
    }

    /// A state meeting the other model's target is converted, not lost.
    #[test]
    fn representation_follows_the_target() {
        let el = KeplerElements {
            semi_major_axis_m: 7.0e6,
            eccentricity: 0.01,
            inclination_rad: 0.5,
            raan_rad: 0.1,
            arg_periapsis_rad: 0.2,
            true_anomaly_rad: 0.3,
        };
        let nl = TargetOrbit::new(&el, TranslationModel::Nonlinear { j2: false });
        let rho = Vector3::new(1.0, -2.0, 3.0);
        let rho_dot = Vector3::new(0.01, 0.0, -0.02);
        let s = RelativeState::from_lvlh(&nl, &rho, &rho_dot);
        let (r2, v2) = s.lvlh(&nl);
        assert!((r2 - rho).norm() < 1e-14 && (v2 - rho_dot).norm() < 1e-16);
        let cw = TargetOrbit::new(&el, TranslationModel::Cw);
        let mut ss = [RelativeState::from_lvlh(&cw, &rho, &rho_dot)];
        let mut cw2 = cw.clone();
        step_translation(&mut cw2, &mut ss, &[], 0.0);
        assert_eq!(ss[0].lvlh(&cw2), (rho, rho_dot));
        // Cw reference orbit: circular, radius a, through the initial radial direction.
        let (r, v) = cw.eci_state();
        let (r0, _) = el.to_eci(MU_EARTH_M3PS2);
        assert!((r.norm() - 7.0e6).abs() < 1e-8);
        assert!((r.normalize() - r0.normalize()).norm() < 1e-15);
        assert!((v.norm() - cw.mean_motion_radps() * 7.0e6).abs() < 1e-10);
        assert!(r.dot(&v).abs() < 1e-15 * r.norm() * v.norm());
    }
}
