//! The prediction model: ZOH against a series expansion, and the DARE residual.

use rvdock::control::model::{continuous, dare, dare_residual, zoh, Mat12, Mat12x6};
use rvdock::scenario::Scenario;

/// `A_d = Σ (A Δt)^k / k!`, `B_d = Σ A^k Δt^{k+1}/(k+1)! B`: the ZOH integrals as power series,
/// summed to 40 terms (far past double precision for ‖A Δt‖ < 1).
fn series(a: &Mat12, b: &Mat12x6, dt: f64) -> (Mat12, Mat12x6) {
    let mut ad = Mat12::identity();
    let mut term = Mat12::identity();
    let mut bsum = Mat12::identity() * dt;
    let mut bterm = Mat12::identity() * dt;
    for k in 1..40 {
        term = term * a * (dt / k as f64);
        ad += term;
        bterm = bterm * a * (dt / (k + 1) as f64);
        bsum += bterm;
    }
    (ad, bsum * b)
}

#[test]
fn zoh_matches_power_series() {
    for (kp, kc, dt) in [(0.55, 0.36, 0.1), (2.0, 1.0, 0.5), (0.01, 0.02, 0.05)] {
        let (a, b) = continuous(kp, (4.0f64 * kp).sqrt(), kc, (4.0f64 * kc).sqrt());
        let (ad, bd) = zoh(&a, &b, dt);
        let (ad_s, bd_s) = series(&a, &b, dt);
        assert!(
            (ad - ad_s).amax() < 1e-14,
            "A_d error {}",
            (ad - ad_s).amax()
        );
        assert!(
            (bd - bd_s).amax() < 1e-15,
            "B_d error {}",
            (bd - bd_s).amax()
        );
    }
}

/// Critically damped axis, closed form: with s = −λ double root, λ = k_v/2,
/// `e^{At} = e^{−λt} [[1 + λt, t], [−λ² t, 1 − λt]]`.
#[test]
fn zoh_matches_critically_damped_closed_form() {
    let kp: f64 = 0.55;
    let kv = (4.0 * kp).sqrt();
    let (a, b) = continuous(kp, kv, 0.36, 1.2);
    let dt = 0.1;
    let (ad, _) = zoh(&a, &b, dt);
    let l = kv / 2.0;
    let e = (-l * dt).exp();
    let want = [
        [e * (1.0 + l * dt), e * dt],
        [-e * l * l * dt, e * (1.0 - l * dt)],
    ];
    for axis in 0..3 {
        let (p, v) = (axis, axis + 3);
        assert!((ad[(p, p)] - want[0][0]).abs() < 1e-15);
        assert!((ad[(p, v)] - want[0][1]).abs() < 1e-15);
        assert!((ad[(v, p)] - want[1][0]).abs() < 1e-15);
        assert!((ad[(v, v)] - want[1][1]).abs() < 1e-15);
    }
}

#[test]
fn dare_residual_vanishes_on_paper_model() {
    let sc = Scenario::paper();
    let m = sc.error_model().unwrap();
    let res = dare_residual(&m.ad, &m.bd, &m.q, &m.r, &m.p).unwrap();
    assert!(res.amax() < 1e-9 * m.p.amax(), "residual {}", res.amax());
    // P is symmetric positive definite and at least Q.
    assert!((m.p - m.p.transpose()).amax() < 1e-12 * m.p.amax());
    let eig = (m.p - m.q).symmetric_eigenvalues();
    assert!(eig.iter().all(|&l| l > -1e-9), "P - Q not PSD: {eig}");
}

#[test]
fn dare_of_scalar_system_matches_closed_form() {
    // 12 decoupled identical scalar systems x' = a x + b u: P solves
    // p = q + a²p − a²b²p²/(r + b²p), i.e. b²p² + (r(1 − a²) − q b²)p − q r = 0.
    let (a, b, q, r) = (0.9, 0.3, 2.0, 0.5);
    let ad = Mat12::identity() * a;
    let mut bd = Mat12x6::zeros();
    for i in 0..6 {
        bd[(i, i)] = b;
    }
    let qm = Mat12::identity() * q;
    let rm = rvdock::control::model::Mat6::identity() * r;
    let p = dare(&ad, &bd, &qm, &rm).unwrap();
    let (aa, bb, cc) = (b * b, r * (1.0 - a * a) - q * b * b, -q * r);
    let p_closed = (-bb + (bb * bb - 4.0 * aa * cc).sqrt()) / (2.0 * aa);
    assert!((p[(0, 0)] - p_closed).abs() < 1e-10 * p_closed);
    // Unactuated rows: p = q/(1 − a²).
    assert!((p[(11, 11)] - q / (1.0 - a * a)).abs() < 1e-9 * p[(11, 11)]);
}
