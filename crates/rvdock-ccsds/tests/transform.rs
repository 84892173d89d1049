//! The LVLH → ECI transformation against independent propagations.
//!
//! Two free-drifting bodies are propagated independently in ECI; the simulator's relative
//! dynamics carries the servicer's LVLH state from the same start; the exporter's EME2000
//! states of the servicer must be the independent ones.
//!
//! * Point-mass gravity: both bodies by the Kepler equation (closed form, here), the relative
//!   state by rvdock's Encke RK4 ([`step_translation`]).
//! * J2: both bodies by a plain RK4 on the absolute state with the J2 acceleration written
//!   here; the LVLH frame then has `ω_x = r (a·ẑ)/|h| ≈ 6e-7 rad/s`, and a servicer 5.6 km away
//!   tells a missing `ω_x × r` term (~3 mm/s) from rounding.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rvdock::dynamics::{step_translation, RelativeState, TargetOrbit, TranslationModel};
use rvdock::math::{KeplerElements, MU_EARTH_M3PS2};
use rvdock::time::UtcEpoch;
use rvdock_ccsds::export::servicer_eci_states;
use rvdock_ccsds::{RunEphemeris, ServicerSample, TargetSample};

const MU: f64 = MU_EARTH_M3PS2;

/// ECI position (m) and velocity (m/s).
type State = (Vector3<f64>, Vector3<f64>);

/// Two-body state after `dt` (elliptic): Kepler's equation by Newton, from the perifocal
/// frame of the initial state.
fn kepler(r0: Vector3<f64>, v0: Vector3<f64>, dt: f64) -> State {
    let h = r0.cross(&v0);
    let e_vec = v0.cross(&h) / MU - r0.normalize();
    let e = e_vec.norm();
    let a = 1.0 / (2.0 / r0.norm() - v0.norm_squared() / MU);
    let n = (MU / a.powi(3)).sqrt();
    let p = e_vec / e;
    let q = h.normalize().cross(&p);
    let b = a * (1.0 - e * e).sqrt();
    let e0 = (r0.dot(&q) / b).atan2(r0.dot(&p) / a + e);
    let m = e0 - e * e0.sin() + n * dt;
    let mut ea = m;
    for _ in 0..50 {
        let d = (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
        ea -= d;
        if d.abs() < 1e-15 {
            break;
        }
    }
    let rn = a * (1.0 - e * ea.cos());
    (
        p * (a * (ea.cos() - e)) + q * (b * ea.sin()),
        p * (-a * n * a * ea.sin() / rn) + q * (b * n * a * ea.cos() / rn),
    )
}

/// The LVLH frame written out here: rows x̂ = r/|r|, ŷ = ẑ × x̂, ẑ = h/|h|, and its rate
/// `[r (a·ẑ)/|h|, 0, |h|/r²]`.
fn lvlh(r: &Vector3<f64>, v: &Vector3<f64>, a: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let h = r.cross(v);
    let (x, z) = (r.normalize(), h.normalize());
    let y = z.cross(&x);
    let r_oi = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    let w = Vector3::new(
        r.norm() * a.dot(&z) / h.norm(),
        0.0,
        h.norm() / r.norm_squared(),
    );
    (r_oi, w)
}

fn j2_gravity(r: &Vector3<f64>) -> Vector3<f64> {
    let (re, j2) = (6_378_137.0, 1.082_626_68e-3);
    let rn = r.norm();
    let k = -1.5 * j2 * MU * re * re / rn.powi(5);
    let s = r.z * r.z / (rn * rn);
    -r * (MU / rn.powi(3))
        + Vector3::new(
            k * r.x * (1.0 - 5.0 * s),
            k * r.y * (1.0 - 5.0 * s),
            k * r.z * (3.0 - 5.0 * s),
        )
}

fn rk4(r: &mut Vector3<f64>, v: &mut Vector3<f64>, h: f64) {
    let f = |r: &Vector3<f64>| j2_gravity(r);
    let (k1r, k1v) = (*v, f(r));
    let (k2r, k2v) = (*v + k1v * (h / 2.0), f(&(*r + k1r * (h / 2.0))));
    let (k3r, k3v) = (*v + k2v * (h / 2.0), f(&(*r + k2r * (h / 2.0))));
    let (k4r, k4v) = (*v + k3v * h, f(&(*r + k3r * h)));
    *r += (k1r + (k2r + k3r) * 2.0 + k4r) * (h / 6.0);
    *v += (k1v + (k2v + k3v) * 2.0 + k4v) * (h / 6.0);
}

fn elements() -> KeplerElements {
    KeplerElements {
        semi_major_axis_m: 7_178_160.0,
        eccentricity: 0.002,
        inclination_rad: 60f64.to_radians(),
        raan_rad: 30f64.to_radians(),
        arg_periapsis_rad: 0.0,
        true_anomaly_rad: 0.4,
    }
}

/// Servicers' ECI offsets at t = 0 (m, m/s): a docking-range one and one kilometres away.
fn offsets() -> [State; 2] {
    [
        (
            Vector3::new(-8.0, 15.0, 16.0),
            Vector3::new(0.01, -0.02, 0.005),
        ),
        (
            Vector3::new(3000.0, -4000.0, 2500.0),
            Vector3::new(-1.5, 0.8, 2.0),
        ),
    ]
}

/// Propagate the target with rvdock and the servicers' relative states with rvdock's
/// relative dynamics, sampling every `every` steps of `dt_s`; return the exporter's input and
/// the servicers' independent ECI truths from `truth(r0, v0)`.
fn simulate(
    model: TranslationModel,
    steps: usize,
    every: usize,
    dt_s: f64,
    mut truth: impl FnMut(usize, f64) -> Vec<State>,
) -> (RunEphemeris, Vec<Vec<State>>) {
    let mut orbit = TargetOrbit::new(&elements(), model);
    let j2 = matches!(model, TranslationModel::Nonlinear { j2: true });
    let (r0, v0) = orbit.eci_state();
    let a0 = if j2 {
        j2_gravity(&r0)
    } else {
        -r0 * (MU / r0.norm().powi(3))
    };
    let (r_oi0, w0) = lvlh(&r0, &v0, &a0);
    let mut rel: Vec<RelativeState> = offsets()
        .iter()
        .map(|(dr, dv)| {
            let rho = r_oi0 * dr;
            let rho_dot = r_oi0 * dv - w0.cross(&rho);
            RelativeState::from_lvlh(&orbit, &rho, &rho_dot)
        })
        .collect();
    let mut target = Vec::new();
    let mut servicers = vec![Vec::new(); rel.len()];
    let mut truths = vec![Vec::new(); rel.len()];
    for k in 0..=steps {
        if k % every == 0 {
            let t_s = k as f64 * dt_s;
            let (r, v) = orbit.eci_state();
            target.push(TargetSample {
                t_s,
                position_eci_m: r,
                velocity_eci_mps: v,
                q_body_to_eci: UnitQuaternion::identity(),
                q_eci_to_lvlh: UnitQuaternion::from_rotation_matrix(&orbit.lvlh().r_oi),
            });
            for (i, s) in rel.iter().enumerate() {
                let (rho, rho_dot) = s.lvlh(&orbit);
                servicers[i].push(ServicerSample {
                    position_lvlh_m: rho,
                    velocity_lvlh_mps: rho_dot,
                    q_body_to_eci: UnitQuaternion::identity(),
                });
            }
            for (i, x) in truth(k, t_s).into_iter().enumerate() {
                truths[i].push(x);
            }
        }
        if k < steps {
            step_translation(&mut orbit, &mut rel, &[], dt_s);
        }
    }
    let run = RunEphemeris {
        epoch: UtcEpoch::default(),
        j2,
        target,
        servicers,
    };
    (run, truths)
}

fn max_err(got: &[State], want: &[State]) -> (f64, f64) {
    got.iter()
        .zip(want)
        .fold((0.0f64, 0.0f64), |(ep, ev), (g, w)| {
            (ep.max((g.0 - w.0).norm()), ev.max((g.1 - w.1).norm()))
        })
}

/// 1800 s of free drift, sampled every 10 s: the exporter's servicer states are the Kepler
/// orbits of the servicers' own initial states (1 mm, 1 µm/s).
#[test]
fn point_mass_servicers_follow_their_kepler_orbits() {
    let (r0, v0) = elements().to_eci(MU);
    let starts: Vec<_> = offsets()
        .iter()
        .map(|(dr, dv)| (r0 + dr, v0 + dv))
        .collect();
    let dt = 0.01;
    let (run, truths) = simulate(
        TranslationModel::Nonlinear { j2: false },
        180_000,
        1000,
        dt,
        |_, t| starts.iter().map(|(r, v)| kepler(*r, *v, t)).collect(),
    );
    // The target itself is on its Kepler orbit (RK4 error far below the tolerance).
    let t_err = run
        .target
        .iter()
        .map(|t| (t.position_eci_m - kepler(r0, v0, t.t_s).0).norm())
        .fold(0.0, f64::max);
    assert!(t_err < 1e-4, "target {t_err}");
    for (i, truth) in truths.iter().enumerate() {
        let (ep, ev) = max_err(&servicer_eci_states(&run, i).unwrap(), truth);
        assert!(
            ep < 1e-3 && ev < 1e-6,
            "servicer {}: {ep} m, {ev} m/s",
            i + 1
        );
    }
}

/// With J2 (120 s, sampled every 1 s): the servicers' EME2000 states equal an absolute RK4
/// with the same step (1e-4 m, 1e-7 m/s). Dropping the frame's `ω_x` would cost the far
/// servicer ~3e-3 m/s.
#[test]
fn j2_servicers_follow_their_absolute_propagation() {
    let (r0, v0) = elements().to_eci(MU);
    let mut states: Vec<_> = offsets()
        .iter()
        .map(|(dr, dv)| (r0 + dr, v0 + dv))
        .collect();
    let dt = 0.01;
    let mut last_k = 0;
    let (run, truths) = simulate(
        TranslationModel::Nonlinear { j2: true },
        12_000,
        100,
        dt,
        |k, _| {
            for _ in last_k..k {
                for (r, v) in &mut states {
                    rk4(r, v, dt);
                }
            }
            last_k = k;
            states.clone()
        },
    );
    let w_x = run
        .target
        .iter()
        .map(|t| {
            let a = j2_gravity(&t.position_eci_m);
            lvlh(&t.position_eci_m, &t.velocity_eci_mps, &a).1.x.abs()
        })
        .fold(0.0, f64::max);
    assert!(w_x > 5e-7, "the J2 frame rate is not exercised: {w_x}");
    for (i, truth) in truths.iter().enumerate() {
        let (ep, ev) = max_err(&servicer_eci_states(&run, i).unwrap(), truth);
        assert!(
            ep < 1e-4 && ev < 1e-7,
            "servicer {}: {ep} m, {ev} m/s",
            i + 1
        );
    }
}
