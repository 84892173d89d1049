//! A run directory's rows ([`rvdock::runfile`]) as per-servicer time series.
//!
//! The rows are grouped by servicer id and sorted by time. A file without rows, a servicer id
//! of 0, or a `target.csv` whose time goes backwards is a [`PlotError::Format`].

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use rvdock::runfile::{RunFiles, TargetRow, TrajectoryRow};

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
}

impl ServicerSeries {
    pub(crate) fn len(&self) -> usize {
        self.t.len()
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
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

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
