//! A run directory's rows ([`rvdock::runfile`]) as per-servicer time series.
//!
//! The rows are grouped by servicer id and sorted by time. A file without rows, a servicer id
//! of 0, or a `target.csv` whose time goes backwards is a [`PlotError::Format`].

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use rvdock::runfile::{RunFiles, TargetRow, TrajectoryRow};
use rvdock::sim::NavAxes;

use super::PlotError;

/// One servicer's recorded time series (one sample per MPC step).
#[derive(Clone, Debug, Default)]
pub(crate) struct ServicerSeries {
    pub id: usize,
    pub t: Vec<f64>,
    /// LVLH position and velocity, m and m/s.
    pub r: Vec<[f64; 3]>,
    pub v: Vec<[f64; 3]>,
    /// Rotation vector body→ECI, rad, and body rate, rad/s.
    pub phi: Vec<[f64; 3]>,
    pub w: Vec<[f64; 3]>,
    /// Body force / torque: commanded and applied.
    pub f_cmd: Vec<[f64; 3]>,
    pub f: Vec<[f64; 3]>,
    pub tau_cmd: Vec<[f64; 3]>,
    pub tau: Vec<[f64; 3]>,
    pub pos_err: Vec<f64>,
    pub vel_err: Vec<f64>,
    pub att_err: Vec<f64>,
    pub angvel_err: Vec<f64>,
    pub holding_radius: Vec<f64>,
    pub status: Vec<String>,
    /// Docking reference r_d, ṙ_d in LVLH.
    pub rd: Vec<[f64; 3]>,
    pub vd: Vec<[f64; 3]>,
    /// The navigation estimate per sample (`est_*` columns; `None`: empty cells).
    pub est: Vec<Option<NavAxes>>,
    /// Its 1-σ per sample (`sig_*` columns; `None` without a Kalman filter).
    pub sig: Vec<Option<NavAxes>>,
}

impl ServicerSeries {
    pub(crate) fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the run recorded a navigation filter's covariance for this servicer.
    pub(crate) fn has_filter(&self) -> bool {
        self.sig.iter().any(Option::is_some)
    }
}

/// The target's recorded attitude (one sample per MPC step).
#[derive(Clone, Debug, Default)]
pub(crate) struct TargetSeries {
    pub t: Vec<f64>,
    /// Rotation vector body→ECI, rad (the servicers' desired attitude).
    pub phi: Vec<[f64; 3]>,
    /// Attitude body→ECI.
    pub q: Vec<UnitQuaternion<f64>>,
    /// ω_d in the target body frame, rad/s.
    pub w: Vec<[f64; 3]>,
    /// R_OI (ECI→LVLH).
    pub r_oi: Vec<UnitQuaternion<f64>>,
}

impl TargetSeries {
    /// Index of the sample nearest to `t` (the files share the MPC time grid).
    pub(crate) fn index_at(&self, t: f64) -> usize {
        let k = self.t.partition_point(|&s| s < t);
        if k == 0 {
            return 0;
        }
        if k >= self.t.len() {
            return self.t.len() - 1;
        }
        if (self.t[k] - t).abs() < (t - self.t[k - 1]).abs() {
            k
        } else {
            k - 1
        }
    }

    /// R_OI at sample `k`.
    pub(crate) fn r_oi(&self, k: usize) -> Rotation3<f64> {
        self.r_oi[k].to_rotation_matrix()
    }

    /// Target body→LVLH, R_OT = R_OI R_d, at sample `k`.
    pub(crate) fn r_ot(&self, k: usize) -> Rotation3<f64> {
        self.r_oi(k) * self.q[k].to_rotation_matrix()
    }
}

/// Everything the figures read from a run directory.
pub(crate) struct RunData {
    pub servicers: Vec<ServicerSeries>,
    pub target: TargetSeries,
}

impl RunData {
    pub(crate) fn t_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for s in &self.servicers {
            for &t in &s.t {
                if t.is_finite() {
                    lo = lo.min(t);
                    hi = hi.max(t);
                }
            }
        }
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        if hi - lo < 1e-9 {
            return (lo, lo + 1.0);
        }
        (lo, hi)
    }
}

/// Rotation vector → rotation matrix (Rodrigues), via the library's SO(3) map.
pub(crate) fn rot_from_phi(phi: &[f64; 3]) -> Rotation3<f64> {
    rvdock::math::so3::exp(&Vector3::new(phi[0], phi[1], phi[2]))
}

pub(crate) fn mat_to_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// The representative of the rotation vector `phi` nearest to `near`. A rotation by angle
/// `θ = |φ|` about `n = φ/θ` is also `n (θ + 2πk)` for every integer `k` (a negative factor is
/// the same axis reversed); the one nearest to `near` has `θ + 2πk` nearest to `n·near`. At
/// the identity (`θ ≈ 0`) the axis is free, and `near`'s own is taken. Non-finite vectors are
/// returned unchanged.
pub(crate) fn nearest_branch(phi: [f64; 3], near: [f64; 3]) -> [f64; 3] {
    use std::f64::consts::TAU;
    let th = norm3(phi);
    if !th.is_finite() || !near.iter().all(|v| v.is_finite()) {
        return phi;
    }
    let (n, th) = if th > 1e-12 {
        (phi.map(|v| v / th), th)
    } else {
        let m = norm3(near);
        if m == 0.0 {
            return phi;
        }
        (near.map(|v| v / m), 0.0)
    };
    let along = n[0] * near[0] + n[1] * near[1] + n[2] * near[2];
    let angle = th + TAU * ((along - th) / TAU).round();
    n.map(|v| v * angle)
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `phi` made continuous in time: each sample on the branch ([`nearest_branch`]) nearest to the
/// previous finite one, the first as given (with `|φ| ≤ π` as the run writes it). Every
/// sample is still the same rotation.
pub(crate) fn unwrap_forward(phi: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut prev: Option<[f64; 3]> = None;
    phi.iter()
        .map(|&p| {
            let q = prev.map_or(p, |r| nearest_branch(p, r));
            if q.iter().all(|v| v.is_finite()) {
                prev = Some(q);
            }
            q
        })
        .collect()
}

/// `phi` made continuous backwards in time from its last sample, which is put on the branch
/// nearest to `end_near`.
pub(crate) fn unwrap_backward(phi: &[[f64; 3]], end_near: [f64; 3]) -> Vec<[f64; 3]> {
    let mut prev = Some(end_near);
    let mut out: Vec<[f64; 3]> = phi
        .iter()
        .rev()
        .map(|&p| {
            let q = prev.map_or(p, |r| nearest_branch(p, r));
            if q.iter().all(|v| v.is_finite()) {
                prev = Some(q);
            }
            q
        })
        .collect();
    out.reverse();
    out
}

fn v3(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// A stored quaternion, or the identity when it is not a finite, non-zero one.
fn unit_or_identity(q: Option<UnitQuaternion<f64>>) -> UnitQuaternion<f64> {
    q.unwrap_or_else(UnitQuaternion::identity)
}

/// Reads `dir/trajectory.csv` and `dir/target.csv`.
pub(crate) fn read_run(dir: &Path) -> Result<RunData, PlotError> {
    let files = RunFiles::read(dir)?;
    let no_rows = |name: &str| PlotError::Format {
        path: dir.join(name),
        reason: "the file has a header but no data rows".into(),
    };
    if files.trajectory.is_empty() {
        return Err(no_rows("trajectory.csv"));
    }
    if files.target.is_empty() {
        return Err(no_rows("target.csv"));
    }
    if files.target.windows(2).any(|w| w[1].t_s < w[0].t_s) {
        return Err(PlotError::Format {
            path: dir.join("target.csv"),
            reason: "t_s is not non-decreasing".into(),
        });
    }
    if let Some(k) = files.trajectory.iter().position(|r| r.id == 0) {
        return Err(PlotError::Format {
            path: dir.join("trajectory.csv"),
            reason: format!("line {}: servicer ids are 1-based, not 0", k + 2),
        });
    }
    Ok(RunData {
        servicers: servicer_series(&files.trajectory),
        target: target_series(&files.target),
    })
}

fn target_series(rows: &[TargetRow]) -> TargetSeries {
    TargetSeries {
        t: rows.iter().map(|r| r.t_s).collect(),
        phi: rows.iter().map(|r| v3(r.rotation_vector_rad())).collect(),
        q: rows
            .iter()
            .map(|r| unit_or_identity(r.quaternion()))
            .collect(),
        w: rows
            .iter()
            .map(|r| v3(r.angular_velocity_radps()))
            .collect(),
        r_oi: rows.iter().map(|r| unit_or_identity(r.r_oi())).collect(),
    }
}

/// The rows of each servicer, by id, in time order.
fn servicer_series(rows: &[TrajectoryRow]) -> Vec<ServicerSeries> {
    let mut by_id: BTreeMap<usize, Vec<&TrajectoryRow>> = BTreeMap::new();
    for r in rows {
        by_id.entry(r.id).or_default().push(r);
    }
    by_id
        .into_iter()
        .map(|(id, mut rows)| {
            rows.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
            let col = |f: fn(&TrajectoryRow) -> f64| rows.iter().map(|r| f(r)).collect();
            let col3 =
                |f: fn(&TrajectoryRow) -> Vector3<f64>| rows.iter().map(|r| v3(f(r))).collect();
            ServicerSeries {
                id,
                t: col(|r| r.t_s),
                r: col3(TrajectoryRow::position_m),
                v: col3(TrajectoryRow::velocity_mps),
                phi: col3(TrajectoryRow::rotation_vector_rad),
                w: col3(TrajectoryRow::angular_velocity_radps),
                f_cmd: col3(TrajectoryRow::force_cmd_n),
                f: col3(TrajectoryRow::force_n),
                tau_cmd: col3(TrajectoryRow::torque_cmd_nm),
                tau: col3(TrajectoryRow::torque_nm),
                pos_err: col(|r| r.pos_err_m),
                vel_err: col(|r| r.vel_err_mps),
                att_err: col(|r| r.att_err_rad),
                angvel_err: col(|r| r.angvel_err_radps),
                holding_radius: col(|r| r.holding_radius_m),
                status: rows.iter().map(|r| r.mpc_status.to_string()).collect(),
                rd: col3(TrajectoryRow::ref_position_m),
                vd: col3(TrajectoryRow::ref_velocity_mps),
                est: rows.iter().map(|r| r.estimate()).collect(),
                sig: rows.iter().map(|r| r.sigma()).collect(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same_rotation(a: [f64; 3], b: [f64; 3]) -> bool {
        let (ra, rb) = (rot_from_phi(&a), rot_from_phi(&b));
        (ra.matrix() - rb.matrix()).amax() < 1e-12
    }

    #[test]
    fn a_steady_spin_unwraps_to_a_straight_line() {
        // φ(t) = ω t about a fixed axis: |φ| passes π, 2π, 3π; the run writes log(R), |φ| ≤ π.
        let w = [0.4, -0.3, 0.2];
        let truth: Vec<[f64; 3]> = (0..400).map(|k| w.map(|c| c * 0.1 * k as f64)).collect();
        let written: Vec<[f64; 3]> = truth
            .iter()
            .map(|p| {
                let v = rvdock::math::so3::log(&rot_from_phi(p));
                [v.x, v.y, v.z]
            })
            .collect();
        assert!(written
            .iter()
            .all(|p| norm3(*p) <= std::f64::consts::PI + 1e-12));
        let un = unwrap_forward(&written);
        for (u, t) in un.iter().zip(&truth) {
            assert!((0..3).all(|i| (u[i] - t[i]).abs() < 1e-9), "{u:?} vs {t:?}");
        }
        // Backwards from the truth's last branch: the same line.
        let back = unwrap_backward(&written, *truth.last().unwrap());
        for (u, t) in back.iter().zip(&truth) {
            assert!((0..3).all(|i| (u[i] - t[i]).abs() < 1e-9), "{u:?} vs {t:?}");
        }
    }

    #[test]
    fn the_nearest_branch_is_the_same_rotation_and_the_nearest() {
        let cases = [
            ([0.3, -2.9, 0.4], [0.0, 3.5, 0.0]),
            ([1.0, 1.0, 1.0], [-4.0, -4.0, -4.1]),
            ([0.0, 0.0, 0.0], [0.0, 0.0, 6.0]),
            ([2.0, 0.0, 0.0], [9.0, 1.0, 0.0]),
        ];
        for (phi, near) in cases {
            let b = nearest_branch(phi, near);
            assert!(same_rotation(b, phi), "{phi:?} → {b:?}");
            // No other representative n (θ + 2πk) is nearer.
            let th = norm3(phi);
            let n = if th > 0.0 {
                phi.map(|v| v / th)
            } else {
                near.map(|v| v / norm3(near))
            };
            let d = |p: [f64; 3]| norm3([p[0] - near[0], p[1] - near[1], p[2] - near[2]]);
            for k in -4..=4 {
                let c = n.map(|v| v * (th + std::f64::consts::TAU * k as f64));
                assert!(
                    d(b) <= d(c) + 1e-12,
                    "{phi:?} near {near:?}: {b:?} vs {c:?}"
                );
            }
        }
        let nan = [f64::NAN, 0.0, 0.0];
        assert!(nearest_branch(nan, [1.0; 3])[0].is_nan());
    }

    #[test]
    fn nearest_index() {
        let ts = TargetSeries {
            t: vec![0.0, 0.1, 0.2, 0.3],
            ..Default::default()
        };
        assert_eq!(ts.index_at(-1.0), 0);
        assert_eq!(ts.index_at(0.14), 1);
        assert_eq!(ts.index_at(0.16), 2);
        assert_eq!(ts.index_at(9.0), 3);
    }
}
