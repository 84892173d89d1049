//! Keplerian elements, ECI states and the target's LVLH frame.
//!
//! LVLH (`O`): x̂ = r/|r| (radial, outward), ẑ = h/|h| (orbit normal, `h = r × v`),
//! ŷ = ẑ × x̂ (along-track). Its angular velocity w.r.t. ECI, in LVLH coordinates, is
//! `ω_O = [ r (a·ẑ)/|h|, 0, |h|/r² ]` for any absolute acceleration `a` of the origin (the x part
//! is zero for Keplerian motion and J2 makes it small but non-zero).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// Earth's gravitational parameter μ (m³/s²) (docs/design.md, § Frames and conventions).
pub const MU_EARTH_M3PS2: f64 = 3.986004418e14;
/// Earth's equatorial radius (m), for J2 and perigee checks (EGM96/WGS-84).
pub const R_EARTH_M: f64 = 6_378_137.0;
/// Earth's J2 zonal coefficient (EGM96).
pub const J2_EARTH: f64 = 1.082_626_68e-3;

/// Classical orbital elements. Angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeplerElements {
    /// Semi-major axis `a` (m).
    pub semi_major_axis_m: f64,
    /// Eccentricity `e` (elliptic: `0 ≤ e < 1`).
    pub eccentricity: f64,
    /// Inclination `i` (rad).
    pub inclination_rad: f64,
    /// Right ascension of the ascending node `Ω` (rad).
    pub raan_rad: f64,
    /// Argument of periapsis `ω` (rad).
    pub arg_periapsis_rad: f64,
    /// True anomaly `ν` (rad).
    pub true_anomaly_rad: f64,
}

impl KeplerElements {
    /// Mean motion `n = sqrt(μ/a³)` (rad/s).
    pub fn mean_motion_radps(&self, mu: f64) -> f64 {
        (mu / self.semi_major_axis_m.powi(3)).sqrt()
    }

    /// Orbital period `2π/n` (s).
    pub fn period_s(&self, mu: f64) -> f64 {
        2.0 * std::f64::consts::PI / self.mean_motion_radps(mu)
    }

    /// The ECI position (m) and velocity (m/s).
    pub fn to_eci(&self, mu: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (a, e, nu) = (
            self.semi_major_axis_m,
            self.eccentricity,
            self.true_anomaly_rad,
        );
        let p = a * (1.0 - e * e);
        let r = p / (1.0 + e * nu.cos());
        let r_pf = Vector3::new(r * nu.cos(), r * nu.sin(), 0.0);
        let k = (mu / p).sqrt();
        let v_pf = Vector3::new(-k * nu.sin(), k * (e + nu.cos()), 0.0);
        let q = self.perifocal_to_eci();
        (q * r_pf, q * v_pf)
    }

    /// `R_3(−Ω) R_1(−i) R_3(−ω)`: perifocal (PQW) → ECI.
    pub fn perifocal_to_eci(&self) -> Rotation3<f64> {
        let z = Vector3::z_axis();
        Rotation3::from_axis_angle(&z, self.raan_rad)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), self.inclination_rad)
            * Rotation3::from_axis_angle(&z, self.arg_periapsis_rad)
    }
}

/// The LVLH frame at one instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LvlhFrame {
    /// `R_OI`: ECI → LVLH.
    pub r_oi: Rotation3<f64>,
    /// `ω_O`: angular velocity of LVLH w.r.t. ECI, in LVLH coordinates (rad/s).
    pub omega_radps: Vector3<f64>,
    /// `ω̇_O`, in LVLH coordinates (rad/s²). (The derivative in LVLH and in ECI agree for the
    /// frame's own rate.)
    pub omega_dot_radps2: Vector3<f64>,
}

impl LvlhFrame {
    /// The LVLH frame of an origin at ECI position `r`, velocity `v`, absolute acceleration
    /// `a` and jerk `j` (for `ω̇`).
    pub fn from_eci(
        r: &Vector3<f64>,
        v: &Vector3<f64>,
        a: &Vector3<f64>,
        j: &Vector3<f64>,
    ) -> Self {
        let h = r.cross(v);
        let hn = h.norm();
        let rn = r.norm();
        let x = r / rn;
        let z = h / hn;
        let y = z.cross(&x);
        let r_oi = Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
            x.transpose(),
            y.transpose(),
            z.transpose(),
        ]));
        // ω_z = |h|/r², ω_x = r (a·ẑ)/|h|.
        let wz = hn / (rn * rn);
        let wx = rn * a.dot(&z) / hn;
        // Derivatives: ḣ = r × a, d|h|/dt = ẑ·(r × a), ṙ = x̂·v,
        // d(a·ẑ)/dt = j·ẑ + a·ż, ż = (ḣ − ẑ (ẑ·ḣ))/|h|.
        let hdot = r.cross(a);
        let hn_dot = z.dot(&hdot);
        let rn_dot = x.dot(v);
        let wz_dot = hn_dot / (rn * rn) - 2.0 * hn * rn_dot / (rn * rn * rn);
        let z_dot = (hdot - z * hn_dot) / hn;
        let az = a.dot(&z);
        let az_dot = j.dot(&z) + a.dot(&z_dot);
        let wx_dot = rn_dot * az / hn + rn * az_dot / hn - rn * az * hn_dot / (hn * hn);
        Self {
            r_oi,
            omega_radps: Vector3::new(wx, 0.0, wz),
            omega_dot_radps2: Vector3::new(wx_dot, 0.0, wz_dot),
        }
    }

    /// Position and rotating-frame velocity (`ρ`, `ρ'`) in LVLH of a point at ECI offset `dr`,
    /// `dv` from the origin: `ρ = R_OI dr`, `ρ' = R_OI dv − ω_O × ρ`.
    pub fn relative_to_lvlh(
        &self,
        dr: &Vector3<f64>,
        dv: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let rho = self.r_oi * dr;
        let rho_dot = self.r_oi * dv - self.omega_radps.cross(&rho);
        (rho, rho_dot)
    }

    /// Inverse of [`Self::relative_to_lvlh`].
    pub fn relative_from_lvlh(
        &self,
        rho: &Vector3<f64>,
        rho_dot: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let dr = self.r_oi.inverse() * rho;
        let dv = self.r_oi.inverse() * (rho_dot + self.omega_radps.cross(rho));
        (dr, dv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> KeplerElements {
        KeplerElements {
            semi_major_axis_m: 7_178_160.0,
            eccentricity: 0.002,
            inclination_rad: 60f64.to_radians(),
            raan_rad: 30f64.to_radians(),
            arg_periapsis_rad: 0.0,
            true_anomaly_rad: 0.7,
        }
    }

    /// Vis-viva and the angular momentum `h² = μ a (1 − e²)` hold for the ECI state.
    #[test]
    fn eci_state_obeys_vis_viva_and_h() {
        let el = paper();
        let (r, v) = el.to_eci(MU_EARTH_M3PS2);
        let a = el.semi_major_axis_m;
        let vv = MU_EARTH_M3PS2 * (2.0 / r.norm() - 1.0 / a);
        assert!((v.norm_squared() - vv).abs() / vv < 1e-13);
        let h2 = r.cross(&v).norm_squared();
        let want = MU_EARTH_M3PS2 * a * (1.0 - el.eccentricity.powi(2));
        assert!((h2 - want).abs() / want < 1e-13);
        let n = r.cross(&v).normalize();
        assert!((n.z - el.inclination_rad.cos()).abs() < 1e-13);
    }

    /// For Keplerian motion, ω_z equals the true-anomaly rate `ν̇ = h/r²` and ω_x = 0.
    #[test]
    fn lvlh_rate_is_true_anomaly_rate() {
        let el = paper();
        let (r, v) = el.to_eci(MU_EARTH_M3PS2);
        let a = -MU_EARTH_M3PS2 * r / r.norm().powi(3);
        let f = LvlhFrame::from_eci(&r, &v, &a, &Vector3::zeros());
        let h = r.cross(&v).norm();
        assert!((f.omega_radps.z - h / r.norm_squared()).abs() < 1e-18);
        assert!(f.omega_radps.x.abs() < 1e-15 * f.omega_radps.z);
        // The rotating-frame velocity of the origin's own neighbour round-trips.
        let (rho, rho_dot) =
            f.relative_to_lvlh(&Vector3::new(1.0, 2.0, 3.0), &Vector3::new(0.1, 0.0, -0.2));
        let (dr, dv) = f.relative_from_lvlh(&rho, &rho_dot);
        assert!((dr - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-14);
        assert!((dv - Vector3::new(0.1, 0.0, -0.2)).norm() < 1e-14);
    }
}
