//! Reading a run directory's `trajectory.csv` and `target.csv` (SPEC §5) into time series.
//!
//! Columns are looked up by header name; extra columns are ignored. The files are plain
//! comma-separated text written by the run (no quoting), one header row. Every number must
//! parse as `f64`; a bad cell is an error that names the file, the line and the column.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use super::PlotError;

/// A parsed CSV file: header names and raw cells.
pub(crate) struct Table {
    path: PathBuf,
    header: Vec<String>,
    /// (1-based line number in the file, cells)
    rows: Vec<(usize, Vec<String>)>,
}

impl Table {
    /// Reads and splits `path`. Empty lines are skipped; a row whose cell count differs from
    /// the header's is an error.
    pub(crate) fn read(path: &Path) -> Result<Self, PlotError> {
        let text = std::fs::read_to_string(path).map_err(|e| PlotError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::parse(path, &text)
    }

    pub(crate) fn parse(path: &Path, text: &str) -> Result<Self, PlotError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, head) = lines.next().ok_or_else(|| PlotError::Format {
            path: path.to_path_buf(),
            reason: "the file is empty (no header row)".into(),
        })?;
        let header: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (line, l) in lines {
            let cells: Vec<String> = l.split(',').map(|s| s.trim().to_string()).collect();
            if cells.len() != header.len() {
                return Err(PlotError::Format {
                    path: path.to_path_buf(),
                    reason: format!(
                        "line {line} has {} cells, the header has {}",
                        cells.len(),
                        header.len()
                    ),
                });
            }
            rows.push((line, cells));
        }
        if rows.is_empty() {
            return Err(PlotError::Format {
                path: path.to_path_buf(),
                reason: "the file has a header but no data rows".into(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    pub(crate) fn has(&self, name: &str) -> bool {
        self.index(name).is_some()
    }

    fn require(&self, name: &str) -> Result<usize, PlotError> {
        self.index(name).ok_or_else(|| PlotError::MissingColumn {
            path: self.path.clone(),
            column: name.to_string(),
        })
    }

    /// The column `name` as numbers (NaN, inf are accepted as the run may write them).
    pub(crate) fn f64s(&self, name: &str) -> Result<Vec<f64>, PlotError> {
        let c = self.require(name)?;
        self.rows
            .iter()
            .map(|(line, cells)| {
                cells[c].parse::<f64>().map_err(|_| PlotError::Format {
                    path: self.path.clone(),
                    reason: format!(
                        "line {line}, column `{name}`: `{}` is not a number",
                        cells[c]
                    ),
                })
            })
            .collect()
    }

    /// Three columns as 3-vectors.
    pub(crate) fn vec3s(&self, names: [&str; 3]) -> Result<Vec<[f64; 3]>, PlotError> {
        let (a, b, c) = (
            self.f64s(names[0])?,
            self.f64s(names[1])?,
            self.f64s(names[2])?,
        );
        Ok((0..a.len()).map(|k| [a[k], b[k], c[k]]).collect())
    }

    pub(crate) fn strings(&self, name: &str) -> Result<Vec<String>, PlotError> {
        let c = self.require(name)?;
        Ok(self.rows.iter().map(|(_, r)| r[c].clone()).collect())
    }

    /// The 1-based servicer ids of the `id` column.
    pub(crate) fn ids(&self, name: &str) -> Result<Vec<usize>, PlotError> {
        let c = self.require(name)?;
        self.rows
            .iter()
            .map(|(line, cells)| {
                let s = &cells[c];
                s.parse::<usize>()
                    .ok()
                    .or_else(|| {
                        // Accept "1.0" too; reject anything that is not a positive integer.
                        s.parse::<f64>()
                            .ok()
                            .filter(|v| v.fract() == 0.0 && *v >= 1.0 && *v < 1e9)
                            .map(|v| v as usize)
                    })
                    .filter(|&v| v >= 1)
                    .ok_or_else(|| PlotError::Format {
                        path: self.path.clone(),
                        reason: format!(
                            "line {line}, column `{name}`: `{s}` is not a 1-based servicer id"
                        ),
                    })
            })
            .collect()
    }
}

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
    /// Docking reference r_d, ṙ_d in LVLH (columns xd_m … vzd_mps), when the file has them.
    pub rd: Option<Vec<[f64; 3]>>,
    pub vd: Option<Vec<[f64; 3]>>,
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
    /// R_OI (ECI→LVLH) when target.csv has `r_oi_qw … r_oi_qz`.
    pub r_oi: Option<Vec<UnitQuaternion<f64>>>,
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

    /// R_OI at sample `k` (identity when the file does not carry it).
    pub(crate) fn r_oi(&self, k: usize) -> Rotation3<f64> {
        match &self.r_oi {
            Some(q) => q[k].to_rotation_matrix(),
            None => Rotation3::identity(),
        }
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

    /// Whether target.csv carries R_OI; when not, target and servicer attitudes are drawn as if
    /// LVLH were ECI and the figures say so.
    pub(crate) fn has_r_oi(&self) -> bool {
        self.target.r_oi.is_some()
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

fn quats(t: &Table, names: [&str; 4]) -> Result<Vec<UnitQuaternion<f64>>, PlotError> {
    let (w, x, y, z) = (
        t.f64s(names[0])?,
        t.f64s(names[1])?,
        t.f64s(names[2])?,
        t.f64s(names[3])?,
    );
    Ok((0..w.len())
        .map(|k| {
            let q = Quaternion::new(w[k], x[k], y[k], z[k]);
            if q.norm() > 1e-12 && q.norm().is_finite() {
                UnitQuaternion::from_quaternion(q)
            } else {
                UnitQuaternion::identity()
            }
        })
        .collect())
}

/// Reads `dir/trajectory.csv` and `dir/target.csv`.
pub(crate) fn read_run(dir: &Path) -> Result<RunData, PlotError> {
    let traj = Table::read(&dir.join("trajectory.csv"))?;
    let targ = Table::read(&dir.join("target.csv"))?;

    let target = TargetSeries {
        t: targ.f64s("t_s")?,
        phi: targ.vec3s(["phi_x_rad", "phi_y_rad", "phi_z_rad"])?,
        q: quats(&targ, ["qw", "qx", "qy", "qz"])?,
        w: targ.vec3s(["wx_radps", "wy_radps", "wz_radps"])?,
        r_oi: if targ.has("r_oi_qw") {
            Some(quats(&targ, ["r_oi_qw", "r_oi_qx", "r_oi_qy", "r_oi_qz"])?)
        } else {
            None
        },
    };
    if target.t.windows(2).any(|w| w[1] < w[0]) {
        return Err(PlotError::Format {
            path: dir.join("target.csv"),
            reason: "t_s is not non-decreasing".into(),
        });
    }

    let t = traj.f64s("t_s")?;
    let id = traj.ids("id")?;
    let r = traj.vec3s(["x_m", "y_m", "z_m"])?;
    let v = traj.vec3s(["vx_mps", "vy_mps", "vz_mps"])?;
    let phi = traj.vec3s(["phi_x_rad", "phi_y_rad", "phi_z_rad"])?;
    let w = traj.vec3s(["wx_radps", "wy_radps", "wz_radps"])?;
    let f_cmd = traj.vec3s(["fx_cmd_n", "fy_cmd_n", "fz_cmd_n"])?;
    let f = traj.vec3s(["fx_n", "fy_n", "fz_n"])?;
    let tau_cmd = traj.vec3s(["tx_cmd_nm", "ty_cmd_nm", "tz_cmd_nm"])?;
    let tau = traj.vec3s(["tx_nm", "ty_nm", "tz_nm"])?;
    let pos_err = traj.f64s("pos_err_m")?;
    let vel_err = traj.f64s("vel_err_mps")?;
    let att_err = traj.f64s("att_err_rad")?;
    let angvel_err = traj.f64s("angvel_err_radps")?;
    let hold = traj.f64s("holding_radius_m")?;
    let status = traj.strings("mpc_status")?;
    let has_ref = traj.has("xd_m");
    let rd = if has_ref {
        Some(traj.vec3s(["xd_m", "yd_m", "zd_m"])?)
    } else {
        None
    };
    let vd = if has_ref {
        Some(traj.vec3s(["vxd_mps", "vyd_mps", "vzd_mps"])?)
    } else {
        None
    };

    let mut by_id: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (k, &i) in id.iter().enumerate() {
        by_id.entry(i).or_default().push(k);
    }
    let mut servicers = Vec::with_capacity(by_id.len());
    for (sid, mut rows) in by_id {
        rows.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
        let pick3 = |src: &Vec<[f64; 3]>| rows.iter().map(|&k| src[k]).collect::<Vec<_>>();
        let pick = |src: &Vec<f64>| rows.iter().map(|&k| src[k]).collect::<Vec<_>>();
        servicers.push(ServicerSeries {
            id: sid,
            t: pick(&t),
            r: pick3(&r),
            v: pick3(&v),
            phi: pick3(&phi),
            w: pick3(&w),
            f_cmd: pick3(&f_cmd),
            f: pick3(&f),
            tau_cmd: pick3(&tau_cmd),
            tau: pick3(&tau),
            pos_err: pick(&pos_err),
            vel_err: pick(&vel_err),
            att_err: pick(&att_err),
            angvel_err: pick(&angvel_err),
            holding_radius: pick(&hold),
            status: rows.iter().map(|&k| status[k].clone()).collect(),
            rd: rd.as_ref().map(pick3),
            vd: vd.as_ref().map(pick3),
        });
    }
    Ok(RunData { servicers, target })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_by_name_in_any_order() {
        let p = Path::new("x.csv");
        let t = Table::parse(p, "b,a,extra\n1,2,zz\n3,4,yy\n").unwrap();
        assert_eq!(t.f64s("a").unwrap(), vec![2.0, 4.0]);
        assert_eq!(t.f64s("b").unwrap(), vec![1.0, 3.0]);
        let e = t.f64s("c").unwrap_err().to_string();
        assert!(e.contains("x.csv") && e.contains("`c`"), "{e}");
        let e = t.f64s("extra").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("extra"), "{e}");
    }

    #[test]
    fn ragged_and_empty_files_are_errors() {
        let p = Path::new("y.csv");
        assert!(Table::parse(p, "").is_err());
        assert!(Table::parse(p, "a,b\n").is_err());
        let e = Table::parse(p, "a,b\n1\n").err().unwrap().to_string();
        assert!(e.contains("line 2"), "{e}");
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
