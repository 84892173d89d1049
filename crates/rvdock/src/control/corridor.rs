//! The approach corridor of one docking port: a cone about the port's axis, fixed in the target
//! body frame, so that it tumbles with the target.
//!
//! Near the target a servicer flies inside a line-of-sight cone (Di Cairano, Park &
//! Kolmanovsky 2012): apex `a = p − d_a n̂` a little behind the port `p` (inside the target,
//! so that the cone has a radius `d_a tan α` at the port and the docking point lies strictly
//! inside it), axis `n̂` (the port's outward normal), half-angle `α`, reaching `L` beyond the
//! port. In the target body frame the corridor is
//!
//! ```text
//!   K = { ρ :  ‖(I − n̂n̂ᵀ)(ρ − a)‖ ≤ tan α · n̂ᵀ(ρ − a),   n̂ᵀ(ρ − p) ≤ L }
//! ```
//!
//! and in LVLH at time t it is `R_OT(t) K`. The target keep-out sphere holds only outside the
//! corridor: a servicer may be inside the holding radius only if it is in its own corridor.
//!
//! The MPC cannot use the round cone (a second-order cone) in its QP. It uses the inscribed
//! pyramid of `M` faces through the apex, whose edges lie on the cone at azimuths
//! `2π m / M`: each face `f` is the half-space `n_fᵀ(ρ − a) ≤ 0`, so the pyramid lies inside the
//! cone (conservative) and reaches it along its edges; its narrowest half-angle, at the middle
//! of a face, is `atan(tan α cos(π/M))`. Along the horizon the faces are rotated by the
//! predicted target attitude, `n_f,k = R_OT,k n_f`, exactly as the docking reference is.

use nalgebra::Vector3;

/// The corridor settings shared by every port (the scenario's `[corridor]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorridorSettings {
    /// Cone half-angle `α` (rad).
    pub half_angle_rad: f64,
    /// How far the corridor reaches beyond the port along its axis, `L` (m).
    pub length_m: f64,
    /// How far behind the port the apex lies, `d_a` (m).
    pub apex_offset_m: f64,
    /// Faces `M` of the inscribed pyramid the MPC uses (3 or more).
    pub faces: usize,
}

/// One port's corridor, in the target body frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Corridor {
    /// The settings it was built from.
    pub settings: CorridorSettings,
    /// The port `p` (m, target body).
    pub port_m: Vector3<f64>,
    /// The unit axis `n̂` (target body), pointing out of the target.
    pub axis: Vector3<f64>,
    /// The apex `a = p − d_a n̂` (m, target body).
    pub apex_m: Vector3<f64>,
    /// The outward unit normals `n_f` of the pyramid's faces (target body).
    pub face_normals: Vec<Vector3<f64>>,
}

impl Corridor {
    /// The corridor of port `port_m` (target body, m) with its axis along the port's
    /// position vector, or along `axis` when given.
    pub fn new(
        port_m: Vector3<f64>,
        axis: Option<Vector3<f64>>,
        settings: CorridorSettings,
    ) -> Self {
        let n = axis.unwrap_or(port_m);
        let n = n / n.norm().max(f64::MIN_POSITIVE);
        // A unit vector normal to the axis: the basis vector least aligned with it, projected.
        let e = [Vector3::x(), Vector3::y(), Vector3::z()]
            .into_iter()
            .min_by(|a, b| a.dot(&n).abs().total_cmp(&b.dot(&n).abs()))
            .unwrap_or_else(Vector3::x);
        let u = (e - n * n.dot(&e)).normalize();
        let w = n.cross(&u);
        let m = settings.faces.max(3);
        let (sa, ca) = settings.half_angle_rad.sin_cos();
        let edge = |k: usize| {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
            ca * n + sa * (phi.cos() * u + phi.sin() * w)
        };
        let face_normals = (0..m)
            .map(|k| {
                let f = edge(k).cross(&edge(k + 1)).normalize();
                // Outward: away from the axis.
                if f.dot(&n) > 0.0 {
                    -f
                } else {
                    f
                }
            })
            .collect();
        Self {
            settings,
            port_m,
            axis: n,
            apex_m: port_m - settings.apex_offset_m * n,
            face_normals,
        }
    }

    /// `n̂ᵀ(ρ − a)`: how far along the axis a point lies from the apex (m).
    pub fn axial_from_apex_m(&self, rho_m: &Vector3<f64>) -> f64 {
        self.axis.dot(&(rho_m - self.apex_m))
    }

    /// Whether the point `ρ` (target body, m) lies in the round corridor `K`.
    pub fn contains(&self, rho_m: &Vector3<f64>) -> bool {
        let d = rho_m - self.apex_m;
        let s = self.axis.dot(&d);
        if s < 0.0 || self.axis.dot(&(rho_m - self.port_m)) > self.settings.length_m {
            return false;
        }
        let lateral = (d - self.axis * s).norm();
        lateral <= self.settings.half_angle_rad.tan() * s
    }

    /// Whether `ρ` lies within the corridor's axial extent (between the apex and `L` beyond
    /// the port), whatever its lateral offset.
    pub fn within_extent(&self, rho_m: &Vector3<f64>) -> bool {
        self.axial_from_apex_m(rho_m) >= 0.0
            && self.axis.dot(&(rho_m - self.port_m)) <= self.settings.length_m
    }

    /// How far inside the round cone `ρ` lies, across the axis: `tan α · n̂ᵀ(ρ − a) −
    /// ‖(I − n̂n̂ᵀ)(ρ − a)‖` (m; negative outside).
    pub fn lateral_margin_m(&self, rho_m: &Vector3<f64>) -> f64 {
        let d = rho_m - self.apex_m;
        let s = self.axis.dot(&d);
        self.settings.half_angle_rad.tan() * s - (d - self.axis * s).norm()
    }

    /// The largest face value `max_f n_fᵀ(ρ − a)` (m): ≤ 0 inside the pyramid, and how far
    /// outside its nearest face otherwise.
    pub fn face_violation_m(&self, rho_m: &Vector3<f64>) -> f64 {
        let d = rho_m - self.apex_m;
        self.face_normals
            .iter()
            .map(|f| f.dot(&d))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn corridor() -> Corridor {
        Corridor::new(
            Vector3::new(0.0, 0.0, 1.0),
            None,
            CorridorSettings {
                half_angle_rad: 20f64.to_radians(),
                length_m: 0.5,
                apex_offset_m: 0.1,
                faces: 6,
            },
        )
    }

    #[test]
    fn the_port_lies_inside_with_room() {
        let c = corridor();
        assert!(c.contains(&c.port_m));
        // The port lies d_a from the apex on the axis, so d_a sin α_m from every face, with the
        // pyramid's narrowest half-angle tan α_m = tan α cos(π/M).
        let room = -c.face_violation_m(&c.port_m);
        let alpha_m = (20f64.to_radians().tan() * (std::f64::consts::PI / 6.0).cos()).atan();
        assert!((room - 0.1 * alpha_m.sin()).abs() < 1e-12, "{room}");
    }

    proptest! {
        /// Every point of the pyramid lies in the round cone (the MPC's rows are conservative),
        /// and a point on a cone edge lies on the pyramid (it is inscribed, not shrunk).
        #[test]
        fn the_pyramid_is_inscribed_in_the_cone(
            s in 0.0..0.6f64, r in 0.0..1.0f64, phi in 0.0..std::f64::consts::TAU,
            k in 0usize..6,
        ) {
            let c = corridor();
            let n = c.axis;
            let u = Vector3::x();
            let w = n.cross(&u);
            let tan_a = c.settings.half_angle_rad.tan();
            let p = c.apex_m + s * n + r * s * tan_a * (phi.cos() * u + phi.sin() * w);
            if c.face_violation_m(&p) <= 0.0 && c.within_extent(&p) {
                prop_assert!(c.contains(&p));
            }
            // The edge of face k: on the cone surface and on the pyramid's boundary.
            let phi_k = std::f64::consts::TAU * k as f64 / 6.0;
            let e = c.apex_m + s * n + s * tan_a * (phi_k.cos() * u + phi_k.sin() * w);
            prop_assert!(c.face_violation_m(&e).abs() < 1e-12);
        }
    }

    #[test]
    fn a_point_beside_the_port_is_outside() {
        let c = corridor();
        assert!(!c.contains(&Vector3::new(0.3, 0.0, 1.0)));
        assert!(c.face_violation_m(&Vector3::new(0.3, 0.0, 1.0)) > 0.0);
        assert!(!c.contains(&Vector3::new(0.0, 0.0, 1.6)), "beyond L");
        assert!(
            !c.contains(&Vector3::new(0.0, 0.0, 0.85)),
            "behind the apex"
        );
    }
}
