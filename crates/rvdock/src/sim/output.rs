//! Writing a run to disk (SPEC §5): `summary.json`, `trajectory.csv`, `target.csv`, and the
//! resolved `scenario.toml`. Each file is written to a temporary name in the same directory
//! and renamed into place, so a reader never sees half a file.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::RunResult;
use crate::scenario::Scenario;

/// The header of `trajectory.csv`.
pub const TRAJECTORY_CSV_HEADER: &str = "t_s,id,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,phi_x_rad,phi_y_rad,phi_z_rad,wx_radps,wy_radps,wz_radps,fx_cmd_n,fy_cmd_n,fz_cmd_n,fx_n,fy_n,fz_n,tx_cmd_nm,ty_cmd_nm,tz_cmd_nm,tx_nm,ty_nm,tz_nm,pos_err_m,vel_err_mps,att_err_rad,angvel_err_radps,holding_radius_m,mpc_status,xd_m,yd_m,zd_m,vxd_mps,vyd_mps,vzd_mps,max_slack,qp_iterations,solve_us,nav_status,fault,drifting_neighbours,max_neighbour_age_s";

/// The header of `target.csv`.
pub const TARGET_CSV_HEADER: &str = "t_s,phi_x_rad,phi_y_rad,phi_z_rad,qw,qx,qy,qz,wx_radps,wy_radps,wz_radps,r_oi_qw,r_oi_qx,r_oi_qy,r_oi_qz";

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct OutputError {
    /// The file or directory.
    pub path: PathBuf,
    /// The OS error.
    pub source: std::io::Error,
}

/// Write `text` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, text: &[u8]) -> Result<(), OutputError> {
    let err = |source| OutputError {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = (|| {
        // A fresh file, never one that exists (nor a link planted under the temporary name).
        let _ = std::fs::remove_file(&tmp);
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(text)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        // Leave no half-written temporary behind.
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(err)
}

fn v3(s: &mut String, v: &nalgebra::Vector3<f64>) {
    let _ = write!(s, ",{:.9e},{:.9e},{:.9e}", v.x, v.y, v.z);
}

/// `trajectory.csv` as text.
pub fn trajectory_csv(run: &RunResult) -> String {
    let mut s = String::with_capacity(run.samples.len() * 520);
    s.push_str(TRAJECTORY_CSV_HEADER);
    s.push('\n');
    for r in &run.samples {
        let _ = write!(s, "{:.6},{}", r.t_s, r.id);
        for v in [
            &r.position_m,
            &r.velocity_mps,
            &r.rotation_vector_rad,
            &r.angular_velocity_radps,
            &r.force_cmd_n,
            &r.force_n,
            &r.torque_cmd_nm,
            &r.torque_nm,
        ] {
            v3(&mut s, v);
        }
        let _ = write!(
            s,
            ",{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{}",
            r.pos_err_m,
            r.vel_err_mps,
            r.att_err_rad,
            r.angvel_err_radps,
            r.holding_radius_m,
            r.mpc_status.as_str()
        );
        v3(&mut s, &r.ref_position_m);
        v3(&mut s, &r.ref_velocity_mps);
        let _ = writeln!(
            s,
            ",{:.3e},{},{:.2},{},{},{},{:.3}",
            r.max_slack,
            r.qp_iterations,
            r.solve_us,
            r.nav_status.as_str(),
            r.fault.as_str(),
            r.drifting_neighbours,
            r.max_neighbour_age_s
        );
    }
    s
}

/// `target.csv` as text.
pub fn target_csv(run: &RunResult) -> String {
    let mut s = String::with_capacity(run.target.len() * 260);
    s.push_str(TARGET_CSV_HEADER);
    s.push('\n');
    for r in &run.target {
        let _ = write!(s, "{:.6}", r.t_s);
        v3(&mut s, &r.rotation_vector_rad);
        let q = r.quaternion.quaternion();
        let _ = write!(s, ",{:.12},{:.12},{:.12},{:.12}", q.w, q.i, q.j, q.k);
        v3(&mut s, &r.angular_velocity_radps);
        let q = r.r_oi.quaternion();
        let _ = writeln!(s, ",{:.12},{:.12},{:.12},{:.12}", q.w, q.i, q.j, q.k);
    }
    s
}

/// Write every output of `run` into `dir` (created if needed).
pub fn write_run(dir: &Path, sc: &Scenario, run: &RunResult) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError {
        path: dir.to_path_buf(),
        source,
    })?;
    let json = serde_json::to_string_pretty(&run.summary).map_err(|e| OutputError {
        path: dir.join("summary.json"),
        source: std::io::Error::other(e),
    })?;
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    write_atomic(&dir.join("trajectory.csv"), trajectory_csv(run).as_bytes())?;
    write_atomic(&dir.join("target.csv"), target_csv(run).as_bytes())?;
    let toml = sc.try_to_toml().map_err(|e| OutputError {
        path: dir.join("scenario.toml"),
        source: std::io::Error::other(e.to_string()),
    })?;
    write_atomic(&dir.join("scenario.toml"), toml.as_bytes())?;
    Ok(())
}
