//! Oracle tests of the truth model (docs/design.md, § Truth model): every check compares
//! against an independent route — a closed form, a matrix exponential, a Kepler solver, a
//! conservation law, or a separately coded integration.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3, Vector6};
use rvdock::dynamics::{
    rk4_step, step_servicer_attitude, step_translation, AttitudeState, RelativeState,
    TargetAttitude, TargetMotion, TargetOrbit, TranslationModel,
};
use rvdock::math::orbit::{J2_EARTH, R_EARTH_M};
use rvdock::math::{so3, KeplerElements, LvlhFrame, MU_EARTH_M3PS2};

const MU: f64 = MU_EARTH_M3PS2;

fn paper_orbit() -> KeplerElements {
    KeplerElements {
        semi_major_axis_m: 7_178_160.0,
        eccentricity: 0.002,
        inclination_rad: 60f64.to_radians(),
        raan_rad: 30f64.to_radians(),
        arg_periapsis_rad: 0.0,
        true_anomaly_rad: 0.0,
    }
}

fn eccentric_orbit() -> KeplerElements {
    KeplerElements {
        semi_major_axis_m: 7_500_000.0,
        eccentricity: 0.1,
        inclination_rad: 60f64.to_radians(),
        raan_rad: 30f64.to_radians(),
        arg_periapsis_rad: 0.4,
        true_anomaly_rad: 1.2,
    }
}

fn rho0() -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(-8.0, 15.0, 16.0), Vector3::new(0.0, 0.01, 0.0))
}

/// Propagate one servicer for `steps` steps of `dt`; returns the final `(ρ, ρ')`.
fn propagate(
    el: &KeplerElements,
    model: TranslationModel,
    rho: &Vector3<f64>,
    rho_dot: &Vector3<f64>,
    accel: &[Vector3<f64>],
    dt: f64,
    steps: usize,
) -> (TargetOrbit, Vector3<f64>, Vector3<f64>) {
    let mut t = TargetOrbit::new(el, model);
    let mut s = [RelativeState::from_lvlh(&t, rho, rho_dot)];
    for _ in 0..steps {
        step_translation(&mut t, &mut s, accel, dt);
    }
    let (r, v) = s[0].lvlh(&t);
    (t, r, v)
}

// ---------------------------------------------------------------------------------------------
// 1. CW against the closed-form state-transition matrix and the ZOH matrix exponential.

/// The closed-form CW state-transition matrix for `x = [ρ; ρ']`, x radial, y along-track,
/// z normal (ẍ = 2nẏ + 3n²x, ÿ = −2nẋ, z̈ = −n²z).
fn cw_phi(n: f64, t: f64) -> SMatrix<f64, 6, 6> {
    let (s, c) = ((n * t).sin(), (n * t).cos());
    #[rustfmt::skip]
    let phi = SMatrix::<f64, 6, 6>::from_row_slice(&[
        4.0 - 3.0 * c,          0.0, 0.0,  s / n,               2.0 * (1.0 - c) / n,       0.0,
        6.0 * (s - n * t),      1.0, 0.0,  -2.0 * (1.0 - c) / n, (4.0 * s - 3.0 * n * t) / n, 0.0,
        0.0,                    0.0, c,    0.0,                 0.0,                       s / n,
        3.0 * n * s,            0.0, 0.0,  c,                   2.0 * s,                   0.0,
        -6.0 * n * (1.0 - c),   0.0, 0.0,  -2.0 * s,            4.0 * c - 3.0,             0.0,
        0.0,                    0.0, -n * s, 0.0,               0.0,                       c,
    ]);
    phi
}

/// `exp([[A, B], [0, 0]] t)` for the CW `A` and `B = [0; I]`: top-left is Φ(t), top-right the
/// zero-order-hold input matrix `∫₀ᵗ Φ(s) ds B`.
fn cw_augmented_exp(n: f64, t: f64) -> SMatrix<f64, 9, 9> {
    let mut m = SMatrix::<f64, 9, 9>::zeros();
    for k in 0..3 {
        m[(k, k + 3)] = 1.0;
        m[(k + 3, k + 6)] = 1.0;
    }
    m[(3, 0)] = 3.0 * n * n;
    m[(5, 2)] = -n * n;
    m[(3, 4)] = 2.0 * n;
    m[(4, 3)] = -2.0 * n;
    (m * t).exp()
}

#[test]
fn cw_matches_closed_form_and_zoh_exponential() {
    let el = paper_orbit();
    let n = el.mean_motion_radps(MU);
    let (rho, rho_dot) = rho0();
    let x0 = Vector6::new(rho.x, rho.y, rho.z, rho_dot.x, rho_dot.y, rho_dot.z);
    let (dt, steps) = (0.01, 4000);
    let t_end = dt * steps as f64;

    // The two oracles agree with each other.
    let e = cw_augmented_exp(n, t_end);
    let phi_err = (e.fixed_view::<6, 6>(0, 0) - cw_phi(n, t_end)).abs().max();
    assert!(phi_err < 1e-12, "Φ closed form vs expm: {phi_err:e}");

    // Thrust 0.
    let (tgt, r, v) = propagate(&el, TranslationModel::Cw, &rho, &rho_dot, &[], dt, steps);
    assert!((tgt.time_s() - t_end).abs() < 1e-9);
    let want = cw_phi(n, t_end) * x0;
    let (er, ev) = (
        (r - want.fixed_rows::<3>(0)).norm(),
        (v - want.fixed_rows::<3>(3)).norm(),
    );
    eprintln!("CW free vs Φ(t): |Δρ| = {er:.3e} m, |Δρ'| = {ev:.3e} m/s");
    assert!(er < 1e-11 && ev < 1e-13, "{er:e} {ev:e}");

    // Constant LVLH thrust acceleration: ZOH through the augmented exponential.
    let a = Vector3::new(1.0e-3, -2.0e-3, 5.0e-4);
    let (_, r, v) = propagate(&el, TranslationModel::Cw, &rho, &rho_dot, &[a], dt, steps);
    let xa = SVector::<f64, 9>::from_iterator(x0.iter().copied().chain(a.iter().copied()));
    let want = e * xa;
    let (er, ev) = (
        (r - want.fixed_rows::<3>(0)).norm(),
        (v - want.fixed_rows::<3>(3)).norm(),
    );
    eprintln!("CW thrust vs expm ZOH: |Δρ| = {er:.3e} m, |Δρ'| = {ev:.3e} m/s");
    assert!(er < 1e-11 && ev < 1e-13, "{er:e} {ev:e}");
    // The thrust did something measurable (the test can fail if it were ignored).
    assert!((r - (cw_phi(n, t_end) * x0).fixed_rows::<3>(0)).norm() > 1.0);
}

// ---------------------------------------------------------------------------------------------
// 2. Nonlinear (no J2) against a Kepler solver applied to target and servicer separately.

/// Kepler propagation of `(r0, v0)` by `t` with Lagrange's f and g in the eccentric-anomaly
/// change `ΔE`, solving `n t = ΔE + σ₀/√a (1 − cos ΔE) − (1 − r₀/a) sin ΔE` by Newton
/// (`σ₀ = r₀·v₀/√μ`). Independent of the crate's integrator and gravity code.
fn kepler(r0: &Vector3<f64>, v0: &Vector3<f64>, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let r0n = r0.norm();
    let alpha = 2.0 / r0n - v0.norm_squared() / MU; // 1/a
    let a = 1.0 / alpha;
    let n = (MU * alpha.powi(3)).sqrt();
    let sig = r0.dot(v0) / MU.sqrt();
    let sa = a.sqrt();
    let ecos = 1.0 - r0n / a;
    let mut de = n * t;
    for _ in 0..50 {
        let omc = 2.0 * (0.5 * de).sin().powi(2); // 1 − cos ΔE
        let f = de + sig / sa * omc - ecos * de.sin() - n * t;
        let fp = 1.0 + sig / sa * de.sin() - ecos * de.cos();
        let step = f / fp;
        de -= step;
        if step.abs() < 1e-16 {
            break;
        }
    }
    let omc = 2.0 * (0.5 * de).sin().powi(2);
    let r = a + (r0n - a) * (1.0 - omc) + sig * sa * de.sin();
    let f = 1.0 - a / r0n * omc;
    let g = t - (de - de.sin()) / n;
    let fdot = -(MU * a).sqrt() / (r * r0n) * de.sin();
    let gdot = 1.0 - a / r * omc;
    (r0 * f + v0 * g, r0 * fdot + v0 * gdot)
}

fn kepler_frame(r: &Vector3<f64>, v: &Vector3<f64>) -> LvlhFrame {
    LvlhFrame::from_eci(r, v, &(-MU * r / r.norm().powi(3)), &Vector3::zeros())
}

/// The initial `(ρ, ρ')` nudged (by ~1e-9 m) so that the servicer's absolute ECI state
/// `r_t + δr` is exactly representable: then the oracle's absolute initial state carries no
/// rounding, and what remains is the rounding of its final 7e6 m positions.
fn representable_initial(
    el: &KeplerElements,
    rho: &Vector3<f64>,
    rho_dot: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (rt0, vt0) = el.to_eci(MU);
    let f = kepler_frame(&rt0, &vt0);
    let (dr0, dv0) = f.relative_from_lvlh(rho, rho_dot);
    // Sterbenz: (a + d) − a is exact when a + d and a are within a factor 2 of each other.
    let (dr, dv) = ((rt0 + dr0) - rt0, (vt0 + dv0) - vt0);
    f.relative_to_lvlh(&dr, &dv)
}

/// Oracle `(ρ, ρ')` at `t`: Kepler on both bodies, differenced, into the exact Keplerian
/// LVLH frame of the target.
fn kepler_relative(
    el: &KeplerElements,
    rho: &Vector3<f64>,
    rho_dot: &Vector3<f64>,
    t: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let (rt0, vt0) = el.to_eci(MU);
    let (dr0, dv0) = kepler_frame(&rt0, &vt0).relative_from_lvlh(rho, rho_dot);
    let (rt, vt) = kepler(&rt0, &vt0, t);
    let (rs, vs) = kepler(&(rt0 + dr0), &(vt0 + dv0), t);
    kepler_frame(&rt, &vt).relative_to_lvlh(&(rs - rt), &(vs - vt))
}

#[test]
fn kepler_oracle_self_check() {
    // One full period returns the state; half a period from perigee reaches apogee.
    let el = eccentric_orbit();
    let (r0, v0) = el.to_eci(MU);
    let (r1, v1) = kepler(&r0, &v0, el.period_s(MU));
    assert!((r1 - r0).norm() < 1e-6 && (v1 - v0).norm() < 1e-9);
    let peri = KeplerElements {
        true_anomaly_rad: 0.0,
        ..el
    };
    let (rp, vp) = peri.to_eci(MU);
    let (ra, _) = kepler(&rp, &vp, 0.5 * el.period_s(MU));
    let want = el.semi_major_axis_m * (1.0 + el.eccentricity);
    assert!((ra.norm() - want).abs() < 1e-6);
}

#[test]
fn nonlinear_matches_kepler_paper_orbit_40s() {
    let el = paper_orbit();
    let (rho, rho_dot) = rho0();
    let (rho, rho_dot) = representable_initial(&el, &rho, &rho_dot);
    let nl = TranslationModel::Nonlinear { j2: false };
    let (t, r, v) = propagate(&el, nl, &rho, &rho_dot, &[], 0.01, 4000);
    let (wr, wv) = kepler_relative(&el, &rho, &rho_dot, t.time_s());
    let (er, ev) = ((r - wr).norm(), (v - wv).norm());
    eprintln!(
        "nonlinear vs Kepler, paper orbit, 40 s @ 0.01: |Δρ| = {er:.3e} m, |Δρ'| = {ev:.3e} m/s"
    );
    assert!(er < 1e-8 && ev < 1e-10, "{er:e} {ev:e}");

    // CW over the same 40 s differs measurably (e = 0.002, nonlinear terms).
    let (_, rc, _) = propagate(&el, TranslationModel::Cw, &rho, &rho_dot, &[], 0.01, 4000);
    let d = (rc - wr).norm();
    eprintln!("CW vs Kepler, paper orbit, 40 s: |Δρ| = {d:.3e} m");
    assert!(d > 1e-4, "{d:e}");
}

#[test]
fn nonlinear_matches_kepler_paper_orbit_one_period() {
    let el = paper_orbit();
    let (rho, rho_dot) = rho0();
    let (rho, rho_dot) = representable_initial(&el, &rho, &rho_dot);
    let nl = TranslationModel::Nonlinear { j2: false };
    let period = el.period_s(MU);
    let steps = 6000;
    let dt = period / steps as f64; // ≈ 1.01 s
    let (t, r, v) = propagate(&el, nl, &rho, &rho_dot, &[], dt, steps);
    let (wr, wv) = kepler_relative(&el, &rho, &rho_dot, t.time_s());
    let (er, ev) = ((r - wr).norm(), (v - wv).norm());
    eprintln!(
        "nonlinear vs Kepler, paper orbit, one period ({period:.1} s) @ {dt:.3} s: \
         |Δρ| = {er:.3e} m, |Δρ'| = {ev:.3e} m/s (|ρ| = {:.1} m)",
        wr.norm()
    );
    // Measured ≈ 1.5e-9 m: the oracle's floor (rounding of its final 7e6 m positions, ulp ≈ 1e-9 m).
    assert!(er < 1e-8 && ev < 1e-10, "{er:e} {ev:e}");
    // The scheme's own truncation error, by self-convergence (RK4: err(h) ≈ 16/15 |x_h − x_{h/2}|),
    // is below the oracle's floor.
    let (_, r2, _) = propagate(&el, nl, &rho, &rho_dot, &[], 0.5 * dt, 2 * steps);
    let trunc = (r - r2).norm() * 16.0 / 15.0;
    eprintln!("  RK4 truncation estimate at dt {dt:.3} s: {trunc:.3e} m");
    assert!(trunc < 1e-8, "{trunc:e}");
}

#[test]
fn nonlinear_captures_eccentricity() {
    let el = eccentric_orbit();
    let (rho, rho_dot) = rho0();
    let (rho, rho_dot) = representable_initial(&el, &rho, &rho_dot);
    let nl = TranslationModel::Nonlinear { j2: false };
    let (t, r, v) = propagate(&el, nl, &rho, &rho_dot, &[], 0.01, 4000);
    let (wr, wv) = kepler_relative(&el, &rho, &rho_dot, t.time_s());
    let (er, ev) = ((r - wr).norm(), (v - wv).norm());
    eprintln!("nonlinear vs Kepler, e = 0.1, 40 s @ 0.01: |Δρ| = {er:.3e} m, |Δρ'| = {ev:.3e} m/s");
    assert!(er < 1e-8 && ev < 1e-10, "{er:e} {ev:e}");
    let (_, rc, _) = propagate(&el, TranslationModel::Cw, &rho, &rho_dot, &[], 0.01, 4000);
    let d = (rc - wr).norm();
    eprintln!("CW vs Kepler, e = 0.1, 40 s: |Δρ| = {d:.3e} m");
    // Expected and measurable: ~4 mm here against ~0.1 mm on the paper's e = 0.002 orbit.
    assert!(d > 1e-3 && d > 1e5 * er, "{d:e}");

    // A quarter orbit at dt ≈ 1 s: eccentric LVLH rate variation fully exercised.
    let steps = 1500;
    let dt = 0.25 * el.period_s(MU) / steps as f64;
    let (t, r, v) = propagate(&el, nl, &rho, &rho_dot, &[], dt, steps);
    let (wr, wv) = kepler_relative(&el, &rho, &rho_dot, t.time_s());
    let (er, ev) = ((r - wr).norm(), (v - wv).norm());
    eprintln!("nonlinear vs Kepler, e = 0.1, quarter period @ {dt:.3} s: |Δρ| = {er:.3e} m, |Δρ'| = {ev:.3e} m/s");
    assert!(er < 1e-8 && ev < 1e-10, "{er:e} {ev:e}");
}

// ---------------------------------------------------------------------------------------------
// 3. J2.

/// Gravity potential with J2 (test's own statement):
/// `U = −μ/r [1 − J₂ (R/r)² (3 z²/r² − 1)/2]`.
fn potential_j2(r: &Vector3<f64>) -> f64 {
    let rn = r.norm();
    let s = r.z * r.z / (rn * rn);
    -MU / rn * (1.0 - J2_EARTH * (R_EARTH_M / rn).powi(2) * (3.0 * s - 1.0) * 0.5)
}

/// `−∇U` by central differences (step 10 m): ~1e-9 m/s² accurate.
fn accel_from_potential(r: &Vector3<f64>) -> Vector3<f64> {
    let h = 10.0;
    Vector3::from_fn(|k, _| {
        let mut e = Vector3::zeros();
        e[k] = h;
        -(potential_j2(&(r + e)) - potential_j2(&(r - e))) / (2.0 * h)
    })
}

#[test]
fn j2_conserves_energy_and_polar_momentum() {
    let el = paper_orbit();
    let mut t = TargetOrbit::new(&el, TranslationModel::Nonlinear { j2: true });
    let energy = |t: &TargetOrbit| {
        let (r, v) = t.eci_state();
        0.5 * v.norm_squared() + potential_j2(&r)
    };
    let hz = |t: &TargetOrbit| {
        let (r, v) = t.eci_state();
        r.cross(&v).z
    };
    let (e0, h0) = (energy(&t), hz(&t));
    let (r0, _) = t.eci_state();
    let dt = el.period_s(MU) / 6000.0;
    let mut max_de: f64 = 0.0;
    let mut max_dh: f64 = 0.0;
    for _ in 0..6000 {
        step_translation(&mut t, &mut [], &[], dt);
        max_de = max_de.max(((energy(&t) - e0) / e0).abs());
        max_dh = max_dh.max(((hz(&t) - h0) / h0).abs());
    }
    eprintln!("J2 target, one orbit @ {dt:.3} s: max |ΔE/E| = {max_de:.3e}, max |Δh_z/h_z| = {max_dh:.3e}");
    assert!(max_de < 1e-13 && max_dh < 1e-13, "{max_de:e} {max_dh:e}");
    // J2 moved the orbit off the Keplerian one (the test would fail if J2 were ignored).
    let (r1, _) = t.eci_state();
    let (rk, _) = kepler(&r0, &el.to_eci(MU).1, t.time_s());
    assert!((r1 - rk).norm() > 100.0, "{}", (r1 - rk).norm());
}

#[test]
fn j2_lvlh_rate_has_radial_component() {
    let el = KeplerElements {
        true_anomaly_rad: 0.8,
        ..paper_orbit()
    };
    let t = TargetOrbit::new(&el, TranslationModel::Nonlinear { j2: true });
    let (r, v) = t.eci_state();
    let frame = t.lvlh();
    let a = accel_from_potential(&r);
    let h = r.cross(&v);
    let want = r.norm() * a.dot(&h.normalize()) / h.norm();
    let got = frame.omega_radps.x;
    eprintln!("J2 ω_x = {got:.6e} rad/s, oracle r(a·ẑ)/|h| = {want:.6e} rad/s");
    assert!(want.abs() > 1e-9);
    assert!(
        (got - want).abs() < 1e-6 * want.abs(),
        "{got:e} vs {want:e}"
    );
    // ω_z = |h|/r², and the frame is the geometric LVLH one.
    assert!((frame.omega_radps.z - h.norm() / r.norm_squared()).abs() < 1e-18);
    assert!((frame.r_oi * r.normalize() - Vector3::x()).norm() < 1e-15);
    // Without J2 the radial rate vanishes.
    let t0 = TargetOrbit::new(&el, TranslationModel::Nonlinear { j2: false });
    assert!(t0.lvlh().omega_radps.x.abs() < 1e-18);
    // ω̇_O against a central difference of ω_O along the propagated trajectory.
    let dt = 0.5;
    let (mut tp, mut tm) = (t.clone(), t.clone());
    step_translation(&mut tp, &mut [], &[], dt);
    step_translation(&mut tm, &mut [], &[], -dt);
    let fd = (tp.lvlh().omega_radps - tm.lvlh().omega_radps) / (2.0 * dt);
    let err = (fd - frame.omega_dot_radps2).norm();
    assert!(err < 1e-6 * frame.omega_dot_radps2.norm(), "{err:e}");
}

/// Full nonlinear relative motion with J2 and a constant LVLH thrust command, against the
/// plain difference of two independently integrated absolute ECI trajectories (RK4 of the
/// test's own J2 gravity, thrust held in ECI per step as documented).
#[test]
fn nonlinear_j2_thrust_matches_absolute_integration() {
    let el = paper_orbit();
    let (rho, rho_dot) = rho0();
    let acc = Vector3::new(2.0e-3, -1.0e-3, 3.0e-3);
    let (dt, steps) = (0.01, 4000);
    let model = TranslationModel::Nonlinear { j2: true };
    let (t, r, v) = propagate(&el, model, &rho, &rho_dot, &[acc], dt, steps);

    let grav = |r: &Vector3<f64>| {
        let rn = r.norm();
        let s = r.z * r.z / (rn * rn);
        let k = -1.5 * J2_EARTH * MU * R_EARTH_M * R_EARTH_M / rn.powi(5);
        -MU * r / rn.powi(3)
            + Vector3::new(
                k * r.x * (1.0 - 5.0 * s),
                k * r.y * (1.0 - 5.0 * s),
                k * r.z * (3.0 - 5.0 * s),
            )
    };
    // The test's J2 gravity is the gradient of its potential.
    let (rt0, vt0) = el.to_eci(MU);
    assert!((grav(&rt0) - accel_from_potential(&rt0)).norm() < 1e-8);
    let rhs = |a: Vector3<f64>| {
        move |_t: f64, x: &Vector6<f64>| {
            let r = Vector3::new(x[0], x[1], x[2]);
            let g = grav(&r) + a;
            Vector6::new(x[3], x[4], x[5], g.x, g.y, g.z)
        }
    };
    let frame_of = |x: &Vector6<f64>| {
        let (r, v) = (x.fixed_rows::<3>(0).into(), x.fixed_rows::<3>(3).into());
        LvlhFrame::from_eci(&r, &v, &grav(&r), &Vector3::zeros())
    };
    let mut xt = Vector6::new(rt0.x, rt0.y, rt0.z, vt0.x, vt0.y, vt0.z);
    let (dr0, dv0) = frame_of(&xt).relative_from_lvlh(&rho, &rho_dot);
    let mut xs = xt + Vector6::new(dr0.x, dr0.y, dr0.z, dv0.x, dv0.y, dv0.z);
    for k in 0..steps {
        let a_eci = frame_of(&xt).r_oi.inverse() * acc;
        let tk = k as f64 * dt;
        xs = rk4_step(rhs(a_eci), tk, &xs, dt);
        xt = rk4_step(rhs(Vector3::zeros()), tk, &xt, dt);
    }
    let d = xs - xt;
    let (wr, wv) =
        frame_of(&xt).relative_to_lvlh(&d.fixed_rows::<3>(0).into(), &d.fixed_rows::<3>(3).into());
    let (er, ev) = ((r - wr).norm(), (v - wv).norm());
    eprintln!("nonlinear+J2+thrust vs absolute ECI integration, 40 s: |Δρ| = {er:.3e} m, |Δρ'| = {ev:.3e} m/s");
    // The absolute route is limited by float64 cancellation at 7e6 m (~1e-9 m per step).
    assert!(er < 1e-7 && ev < 1e-9, "{er:e} {ev:e}");
    assert!((t.time_s() - 40.0).abs() < 1e-9);

    // J2 and thrust both matter at this tolerance.
    let nl0 = TranslationModel::Nonlinear { j2: false };
    let (_, r_noj2, _) = propagate(&el, nl0, &rho, &rho_dot, &[acc], dt, steps);
    let d_j2 = (r_noj2 - wr).norm();
    eprintln!("effect of J2 on ρ over 40 s: {d_j2:.3e} m");
    assert!(d_j2 > 1e3 * er, "{d_j2:e}");
}

// ---------------------------------------------------------------------------------------------
// 4. Torque-free target attitude.

#[test]
fn torque_free_target_conserves_momentum_and_energy() {
    #[rustfmt::skip]
    let j = Matrix3::new(
        100.0, 5.0, -3.0,
        5.0, 80.0, 2.0,
        -3.0, 2.0, 60.0,
    );
    let mut t = TargetAttitude::new(
        so3::exp(&Vector3::new(2.3, -2.0, 0.0)),
        Vector3::new(0.4, 0.3, 0.2),
        TargetMotion::TorqueFree { inertia_kgm2: j },
    );
    let h_eci = |t: &TargetAttitude| t.state.r * (j * t.state.omega_radps);
    let energy = |t: &TargetAttitude| 0.5 * t.state.omega_radps.dot(&(j * t.state.omega_radps));
    let (h0, e0) = (h_eci(&t), energy(&t));
    let w0 = t.state.omega_radps;
    let mut max_dh: f64 = 0.0;
    let mut max_de: f64 = 0.0;
    for _ in 0..10_000 {
        t.step(0.01);
        max_dh = max_dh.max((h_eci(&t) - h0).norm() / h0.norm());
        max_de = max_de.max(((energy(&t) - e0) / e0).abs());
    }
    let orth = (t.state.r.matrix().transpose() * t.state.r.matrix() - Matrix3::identity()).norm();
    eprintln!(
        "torque-free, 100 s @ 0.01: max |ΔH_I|/|H| = {max_dh:.3e}, max |ΔE/E| = {max_de:.3e}, \
         |RᵀR − I| = {orth:.3e}"
    );
    assert!(max_dh < 1e-11 && max_de < 1e-12, "{max_dh:e} {max_de:e}");
    assert!(orth < 2e-15 && (t.state.r.matrix().determinant() - 1.0).abs() < 2e-15);
    // The body rate did change (triaxial tumbling), so the invariants were tested.
    assert!((t.state.omega_radps - w0).norm() > 1e-2);
}

// ---------------------------------------------------------------------------------------------
// 5. Servicer attitude.

fn servicer_inertia() -> (Matrix3<f64>, Matrix3<f64>) {
    let j = Matrix3::from_diagonal(&Vector3::new(85.0, 94.0, 92.0));
    (j, j.try_inverse().unwrap())
}

#[test]
fn servicer_constant_rate_is_exact_exponential() {
    let (j, ji) = servicer_inertia();
    let r0 = so3::exp(&Vector3::new(0.4, 0.6, -0.3));
    let w = Vector3::new(0.3, -0.2, 0.45);
    let l = Vector3::new(34.0, 28.2, 0.0);
    // Case A: L = 0, τ = 0. Case B: L ≠ 0, τ = ω × L (cancels the gyroscopic term).
    for (l, tau) in [(Vector3::zeros(), Vector3::zeros()), (l, w.cross(&l))] {
        let mut s = AttitudeState {
            r: r0,
            omega_radps: w,
        };
        let (dt, steps) = (0.01, 4000);
        for _ in 0..steps {
            s = step_servicer_attitude(&s, &j, &ji, &l, &tau, dt);
        }
        let want = r0 * so3::exp(&(w * (dt * steps as f64)));
        let er = (s.r.matrix() - want.matrix()).norm();
        let ew = (s.omega_radps - w).norm();
        eprintln!("servicer constant ω, L = {l:?}: |R − R₀exp(tω)| = {er:.3e}, |Δω| = {ew:.3e}");
        assert!(er < 1e-12 && ew < 1e-15, "{er:e} {ew:e}");
    }
}

#[test]
fn servicer_rkmk4_is_fourth_order() {
    let (j, ji) = servicer_inertia();
    let l = Vector3::new(34.0, 28.2, 0.0);
    let tau = Vector3::new(4.0, -6.0, 2.5);
    let s0 = AttitudeState {
        r: so3::exp(&Vector3::new(1.0, -0.8, 0.2)),
        omega_radps: Vector3::new(0.3, -0.2, 0.4),
    };
    let t_end = 8.0;
    let run = |n: usize| {
        let dt = t_end / n as f64;
        let mut s = s0;
        for _ in 0..n {
            s = step_servicer_attitude(&s, &j, &ji, &l, &tau, dt);
        }
        s
    };
    let reference = run(1280);
    let err = |s: &AttitudeState| {
        so3::log(&Rotation3::from_matrix_unchecked(
            reference.r.matrix().transpose() * s.r.matrix(),
        ))
        .norm()
            + (s.omega_radps - reference.omega_radps).norm()
    };
    let (e1, e2) = (err(&run(20)), err(&run(40)));
    let ratio = e1 / e2;
    eprintln!(
        "servicer RKMK4 order: err(dt=0.4) = {e1:.3e}, err(dt=0.2) = {e2:.3e}, ratio {ratio:.2}"
    );
    assert!((13.0..19.0).contains(&ratio), "{ratio}");
    // The case is non-trivial: ω moved.
    assert!((reference.omega_radps - s0.omega_radps).norm() > 0.05);
}
