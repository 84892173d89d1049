//! Fly one rvdock agent as flight software in a plant of your own.
//!
//! The caller's simulator here is written by hand, with nothing from rvdock's own plant: the
//! Clohessy–Wiltshire relative translation of one servicer about a target on a circular orbit
//! (paper eq. (1)), the servicer's attitude `Ṙ = R ω^×`, `J ω̇ = τ − ω × L` (eq. (3)–(4)), and the
//! target tumbling at a constant body rate. The agent is servicer 1 of the paper scenario,
//! alone (no neighbours, no obstacles). Every 10 ms the loop hands it its measurements; every
//! 100 ms it also runs its MPC; its command is saturated at the thrusters' rating and applied.
//!
//! ```sh
//! cargo run --release -p rvdock --example embed_agent
//! ```

use nalgebra::{Matrix3, Rotation3, Vector3};
use rvdock::agent::{Agent, Measurements};
use rvdock::control::{OwnState, TargetView};
use rvdock::math::{so3, LvlhFrame};
use rvdock::scenario::Scenario;

/// The truth of the caller's simulator.
struct Truth {
    /// Mean motion of the circular orbit (rad/s).
    n: f64,
    t: f64,
    r_oi0: Rotation3<f64>,
    /// Servicer: LVLH position and rotating-frame velocity, attitude body → ECI, body rate.
    r: Vector3<f64>,
    v: Vector3<f64>,
    att: Rotation3<f64>,
    w: Vector3<f64>,
    mass_kg: f64,
    j: Matrix3<f64>,
    j_inv: Matrix3<f64>,
    l: Vector3<f64>,
    /// Target: attitude at t = 0 and its constant body rate.
    att_d0: Rotation3<f64>,
    w_d: Vector3<f64>,
}

impl Truth {
    fn r_oi(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), -self.n * self.t) * self.r_oi0
    }

    fn target_attitude(&self) -> Rotation3<f64> {
        self.att_d0 * so3::exp(&(self.w_d * self.t))
    }

    /// What the servicer's sensors report: the exact state (a perfect navigation system).
    fn measure(&self) -> Measurements {
        let own = OwnState {
            position_m: self.r,
            velocity_mps: self.v,
            attitude: self.att,
            angular_velocity_radps: self.w,
        };
        let target = TargetView {
            attitude: self.target_attitude(),
            angular_velocity_radps: self.w_d,
            angular_acceleration_radps2: Vector3::zeros(),
            lvlh: LvlhFrame {
                r_oi: self.r_oi(),
                omega_radps: Vector3::new(0.0, 0.0, self.n),
                omega_dot_radps2: Vector3::zeros(),
            },
        };
        Measurements::complete(&own, &target)
    }

    /// CW acceleration `r̈ = A_v ṙ + A_r r + a` (x radial, y along-track, z normal).
    fn accel(&self, r: &Vector3<f64>, v: &Vector3<f64>, a: &Vector3<f64>) -> Vector3<f64> {
        let n = self.n;
        Vector3::new(
            3.0 * n * n * r.x + 2.0 * n * v.y,
            -2.0 * n * v.x,
            -n * n * r.z,
        ) + a
    }

    /// One RK4 step of the translation and the body rate, and the attitude by the midpoint
    /// rate, with the body force and torque held.
    fn step(&mut self, force_body_n: &Vector3<f64>, torque_body_nm: &Vector3<f64>, h: f64) {
        let a = self.r_oi() * (self.att * force_body_n) / self.mass_kg;
        let (r, v) = (self.r, self.v);
        let k1 = (v, self.accel(&r, &v, &a));
        let k2 = (
            v + 0.5 * h * k1.1,
            self.accel(&(r + 0.5 * h * k1.0), &(v + 0.5 * h * k1.1), &a),
        );
        let k3 = (
            v + 0.5 * h * k2.1,
            self.accel(&(r + 0.5 * h * k2.0), &(v + 0.5 * h * k2.1), &a),
        );
        let k4 = (
            v + h * k3.1,
            self.accel(&(r + h * k3.0), &(v + h * k3.1), &a),
        );
        self.r += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        self.v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        let wdot = |w: &Vector3<f64>| self.j_inv * (torque_body_nm - w.cross(&self.l));
        let w0 = self.w;
        let q1 = wdot(&w0);
        let q2 = wdot(&(w0 + 0.5 * h * q1));
        let q3 = wdot(&(w0 + 0.5 * h * q2));
        let q4 = wdot(&(w0 + h * q3));
        let w1 = w0 + h / 6.0 * (q1 + 2.0 * q2 + 2.0 * q3 + q4);
        self.att *= so3::exp(&(0.5 * (w0 + w1) * h));
        self.w = w1;
        self.t += h;
    }

    /// The servicer's position and velocity error against its port `p` (m, m/s).
    fn docking_error(&self, port_m: &Vector3<f64>) -> (f64, f64) {
        let r_ot = self.r_oi() * self.target_attitude();
        let w = r_ot * self.w_d - Vector3::new(0.0, 0.0, self.n);
        let r_d = r_ot * port_m;
        ((self.r - r_d).norm(), (self.v - w.cross(&r_d)).norm())
    }
}

/// Clip each component to `±limit`.
fn saturate(u: &Vector3<f64>, limit: f64) -> Vector3<f64> {
    u.map(|x| x.clamp(-limit, limit))
}

/// Fly servicer 1 for `seconds`; return its final position and velocity error (m, m/s).
pub fn fly(seconds: f64) -> (f64, f64) {
    let mut sc = Scenario::paper();
    sc.servicers.truncate(1);
    sc.obstacles.clear();
    let s = sc.servicers[0].clone();
    let cfg = sc.agent_config(0).expect("the paper's model builds");
    let mut agent = Agent::new(cfg).expect("valid settings");

    let elements = sc.orbit;
    let (r_eci, v_eci) = elements.to_eci(rvdock::math::MU_EARTH_M3PS2);
    let mut truth = Truth {
        n: sc.mean_motion_radps(),
        t: 0.0,
        r_oi0: LvlhFrame::from_eci(&r_eci, &v_eci, &Vector3::zeros(), &Vector3::zeros()).r_oi,
        r: s.initial_position_m,
        v: s.initial_velocity_mps,
        att: so3::exp(&s.initial_rotation_vector_rad),
        w: s.initial_angular_velocity_radps,
        mass_kg: s.mass_kg,
        j: s.inertia_kgm2,
        j_inv: s.inertia_kgm2.try_inverse().expect("a physical inertia"),
        l: s.angular_momentum,
        att_d0: so3::exp(&sc.target.initial_rotation_vector_rad),
        w_d: sc.target.angular_velocity_radps,
    };
    let _ = truth.j;

    let h = sc.sim.integrator_dt_s;
    let substeps = sc.sim.substeps;
    let ticks = (seconds / h).round() as usize;
    for k in 0..ticks {
        let t = k as f64 * h;
        agent.sense(t, &truth.measure());
        if k % substeps == 0 {
            // With neighbours, broadcast `agent.state_message()` here and plan with theirs.
            agent.plan(t, &[]);
        }
        let c = agent.command();
        let f = saturate(&c.force_body_n, s.max_force_n);
        let tau = saturate(&c.torque_body_nm, s.max_torque_nm);
        agent.applied(&f, &tau, h);
        truth.step(&f, &tau, h);
    }
    truth.docking_error(&s.docking_port_m)
}

#[allow(dead_code)]
fn main() {
    let (dr, dv) = fly(40.0);
    println!(
        "after 40 s: position error {:.1} mm, velocity error {:.1} mm/s",
        dr * 1e3,
        dv * 1e3
    );
}
