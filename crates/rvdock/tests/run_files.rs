//! The run files read back: every value within its written precision, the text a fixed point
//! of read-then-write, and bad files named by file, line and column.

use std::path::{Path, PathBuf};

use rvdock::runfile::{csv_text, read_csv, RunFileError, RunFiles, TargetRow, TrajectoryRow};
use rvdock::scenario::{Scenario, ScenarioFile, PAPER_TOML};
use rvdock::sim;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-runfile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn short_paper_run(duration_s: f64) -> (Scenario, sim::RunResult) {
    let mut file: ScenarioFile = toml::from_str(PAPER_TOML).unwrap();
    file.sim.duration_s = duration_s;
    let sc = Scenario::from_parsed(file, Path::new("paper.toml")).unwrap();
    let run = sim::run(&sc).unwrap();
    (sc, run)
}

/// `a` and `b` agree to the ten significant digits of `{:.9e}` (NaN matching NaN).
fn close(what: &str, a: f64, b: f64) {
    let ok = (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 6e-10 * a.abs().max(b.abs());
    assert!(ok, "{what}: {a:e} vs {b:e}");
}

fn close3(what: &str, a: nalgebra::Vector3<f64>, b: nalgebra::Vector3<f64>) {
    for k in 0..3 {
        close(what, a[k], b[k]);
    }
}

#[test]
fn a_written_run_reads_back_within_its_precision() {
    let (sc, run) = short_paper_run(1.5);
    let dir = tmp("roundtrip");
    sim::write_run(&dir, &sc, &run).unwrap();
    let files = RunFiles::read(&dir).unwrap();
    assert_eq!(files.trajectory.len(), run.samples.len());
    assert_eq!(files.target.len(), run.target.len());
    assert_eq!(run.samples.len(), 16 * sc.servicers.len());
    for (row, s) in files.trajectory.iter().zip(&run.samples) {
        assert!((row.t_s - s.t_s).abs() <= 5e-7, "{} vs {}", row.t_s, s.t_s);
        assert_eq!(row.id, s.id);
        close3("r", row.position_m(), s.position_m);
        close3("v", row.velocity_mps(), s.velocity_mps);
        close3("phi", row.rotation_vector_rad(), s.rotation_vector_rad);
        close3("w", row.angular_velocity_radps(), s.angular_velocity_radps);
        close3("f_cmd", row.force_cmd_n(), s.force_cmd_n);
        close3("f", row.force_n(), s.force_n);
        close3("tau_cmd", row.torque_cmd_nm(), s.torque_cmd_nm);
        close3("tau", row.torque_nm(), s.torque_nm);
        close3("r_d", row.ref_position_m(), s.ref_position_m);
        close3("v_d", row.ref_velocity_mps(), s.ref_velocity_mps);
        close("pos_err", row.pos_err_m, s.pos_err_m);
        close("att_err", row.att_err_rad, s.att_err_rad);
        close("hold", row.holding_radius_m, s.holding_radius_m);
        assert_eq!(row.qp_iterations, s.qp_iterations);
        assert_eq!(row.drifting_neighbours, s.drifting_neighbours);
        // The written row and the one read back name the same statuses.
        let written = TrajectoryRow::from(s);
        assert_eq!(row.mpc_status, written.mpc_status);
        assert_eq!(row.nav_status, written.nav_status);
        assert_eq!(row.fault, written.fault);
        // `{:.3e}`: four significant digits.
        assert!(
            (row.max_slack.is_nan() && s.max_slack.is_nan())
                || (row.max_slack - s.max_slack).abs() <= 5e-4 * s.max_slack.abs() + 1e-300
        );
    }
    for (row, s) in files.target.iter().zip(&run.target) {
        close3("phi_d", row.rotation_vector_rad(), s.rotation_vector_rad);
        close3(
            "w_d",
            row.angular_velocity_radps(),
            s.angular_velocity_radps,
        );
        // `{:.12}`: the rotations agree to 1e-12 rad.
        assert!(row.quaternion().unwrap().angle_to(&s.quaternion) < 1e-11);
        assert!(row.r_oi().unwrap().angle_to(&s.r_oi) < 1e-11);
        // `{:.6}` m and `{:.9}` m/s: half a unit of the last place.
        let (r, v) = row.eci_state().unwrap();
        assert!(
            (r - s.position_eci_m).amax() <= 5e-7,
            "{r} vs {}",
            s.position_eci_m
        );
        assert!((v - s.velocity_eci_mps).amax() <= 5e-10);
    }
    // Read, then written again: the same bytes.
    for (name, again) in [
        ("trajectory.csv", csv_text(&files.trajectory)),
        ("target.csv", csv_text(&files.target)),
    ] {
        assert_eq!(
            again,
            std::fs::read_to_string(dir.join(name)).unwrap(),
            "{name}"
        );
    }
    let header = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert_eq!(
        header.lines().next().unwrap(),
        sim::TRAJECTORY_CSV_HEADER.as_str()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_files_are_named_by_line_and_column() {
    let (_, run) = short_paper_run(0.2);
    let dir = tmp("bad");
    let rows: Vec<TrajectoryRow> = run.samples.iter().map(TrajectoryRow::from).collect();
    let text = csv_text(&rows);
    let p = dir.join("trajectory.csv");

    // A cell that is not a number.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<String> = lines[0].split(',').map(String::from).collect();
    let col = header.iter().position(|h| h == "vx_mps").unwrap();
    let mut cells: Vec<String> = lines[2].split(',').map(String::from).collect();
    cells[col] = "fast".into();
    lines[2] = cells.join(",");
    std::fs::write(&p, lines.join("\n")).unwrap();
    let e = read_csv::<TrajectoryRow>(&p).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(&e, RunFileError::Format { line: 3, column: Some(c), .. } if c == "vx_mps"),
        "{e:?}"
    );
    assert!(
        msg.contains("trajectory.csv") && msg.contains("\"fast\" is not a number"),
        "{msg}"
    );

    // A ragged row.
    std::fs::write(&p, format!("{text}1,2,3\n")).unwrap();
    let e = read_csv::<TrajectoryRow>(&p).unwrap_err();
    let last = text.lines().count() as u64 + 1;
    assert!(
        matches!(&e, RunFileError::Format { line, column: None, .. } if *line == last),
        "{e:?}"
    );
    assert!(e.to_string().contains("3 fields"), "{e}");

    // A column missing from the header; extra columns are ignored.
    std::fs::write(&p, text.replacen("att_err_rad", "attitude_error", 1)).unwrap();
    let e = read_csv::<TrajectoryRow>(&p).unwrap_err();
    assert!(matches!(&e, RunFileError::MissingColumn { column, .. } if column == "att_err_rad"));
    assert!(
        e.to_string().contains("missing column `att_err_rad`"),
        "{e}"
    );
    let extra: String = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                format!("{l},note\n")
            } else {
                format!("{l},x\n")
            }
        })
        .collect();
    std::fs::write(&p, extra).unwrap();
    assert_eq!(
        read_csv::<TrajectoryRow>(&p).unwrap(),
        rows_read_back(&text, &dir)
    );

    // A missing file.
    let e = read_csv::<TargetRow>(&dir.join("target.csv")).unwrap_err();
    assert!(matches!(&e, RunFileError::Io { path, .. } if path.ends_with("target.csv")));
    let _ = std::fs::remove_dir_all(&dir);
}

fn rows_read_back(text: &str, dir: &Path) -> Vec<TrajectoryRow> {
    let p = dir.join("clean.csv");
    std::fs::write(&p, text).unwrap();
    read_csv(&p).unwrap()
}

#[test]
fn runs_csv_cells_are_named_by_their_full_column() {
    use rvdock::mc::{
        campaign_meta, read_campaign, write_campaign, CampaignIoError, RunRecord, RunStatus,
    };
    let sc = Scenario::paper();
    let (ns, no) = (sc.servicers.len(), sc.obstacles.len());
    let rows: Vec<RunRecord> = (0..3)
        .map(|k| {
            RunRecord::failed(
                k,
                40 + k as u64,
                RunStatus::SimFailed,
                ns,
                no,
                format!("reason {k}"),
            )
        })
        .collect();
    let dir = tmp("runs");
    write_campaign(
        &dir,
        &sc.to_toml(),
        &campaign_meta(&sc, 1, 3, None, 0..3),
        &rows,
    )
    .unwrap();
    let back = read_campaign(&dir).unwrap();
    assert_eq!(back.records.len(), 3);
    assert_eq!(back.records[2].error, "reason 2");
    assert_eq!(back.header, RunRecord::csv_header(ns, no));
    let p = dir.join("runs.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let corrupt = |column: &str, value: &str| {
        let col = header.iter().position(|h| *h == column).unwrap();
        let out: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(k, l)| {
                let mut cells: Vec<&str> = l.split(',').collect();
                if k == 2 {
                    cells[col] = value;
                }
                cells.join(",")
            })
            .collect();
        std::fs::write(&p, out.join("\n") + "\n").unwrap();
        match read_campaign(&dir).unwrap_err() {
            CampaignIoError::Runs(e) => e,
            e => panic!("{e:?}"),
        }
    };
    for (column, value, says) in [
        ("status", "exploded", "not ok/draw_failed/sim_failed"),
        ("s2_final_pos_err_m", "far", "is not a number"),
        ("s3_docked", "maybe", "is not true or false"),
        ("obs2_min_clearance_m", "", "is not a number"),
        ("viol_force", "-1", "is not a non-negative integer"),
    ] {
        let e = corrupt(column, value);
        assert!(
            matches!(&e, RunFileError::Format { line: 3, column: Some(c), .. } if c == column),
            "{column}: {e:?}"
        );
        assert!(e.to_string().contains(says), "{column}: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The target's recorded ECI state is the origin of the recorded LVLH frame (`R_OI` from
/// `r_T`, `v_T`: x along `r_T`, z along `r_T × v_T`), and on the two-body truth it keeps the
/// orbit's energy and angular momentum to the written precision, with `|r_T|` at `t = 0` the
/// perigee radius `a (1 − e)` of the scenario's elements (`ν₀ = 0`).
#[test]
fn the_target_eci_state_is_the_lvlh_origin_and_a_kepler_orbit() {
    let (sc, run) = short_paper_run(40.0);
    let dir = tmp("eci");
    sim::write_run(&dir, &sc, &run).unwrap();
    let files = RunFiles::read(&dir).unwrap();
    let mu = rvdock::math::MU_EARTH_M3PS2;
    let el = &sc.orbit;
    let energy0 = -mu / (2.0 * el.semi_major_axis_m);
    let h0 = (mu * el.semi_major_axis_m * (1.0 - el.eccentricity.powi(2))).sqrt();
    let (r0, _) = files.target[0].eci_state().unwrap();
    assert!((r0.norm() - el.semi_major_axis_m * (1.0 - el.eccentricity)).abs() < 1e-6);
    for row in &files.target {
        let (r, v) = row.eci_state().unwrap();
        let energy = 0.5 * v.norm_squared() - mu / r.norm();
        assert!(
            ((energy - energy0) / energy0).abs() < 1e-12,
            "t = {}",
            row.t_s
        );
        let h = r.cross(&v);
        assert!(((h.norm() - h0) / h0).abs() < 1e-12, "t = {}", row.t_s);
        let r_oi = row.r_oi().unwrap().to_rotation_matrix();
        let x = r_oi.inverse() * nalgebra::Vector3::x();
        let z = r_oi.inverse() * nalgebra::Vector3::z();
        assert!((x - r.normalize()).amax() < 1e-11, "t = {}", row.t_s);
        assert!((z - h.normalize()).amax() < 1e-11, "t = {}", row.t_s);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A `target.csv` from before the ECI columns reads, with no ECI state.
#[test]
fn a_target_file_without_the_eci_columns_reads_without_them() {
    let (_, run) = short_paper_run(0.3);
    let dir = tmp("no-eci");
    let rows: Vec<TargetRow> = run.target.iter().map(TargetRow::from).collect();
    let text = csv_text(&rows);
    let old: String = text
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            cells[..cells.len() - 6].join(",") + "\n"
        })
        .collect();
    assert!(old.lines().next().unwrap().ends_with("r_oi_qz"));
    let p = dir.join("target.csv");
    std::fs::write(&p, old).unwrap();
    let back: Vec<TargetRow> = read_csv(&p).unwrap();
    assert_eq!(back.len(), rows.len());
    assert!(back.iter().all(|r| r.eci_state().is_none()));
    for (a, b) in back.iter().zip(&rows) {
        assert!(a.quaternion().unwrap().angle_to(&b.quaternion().unwrap()) < 1e-11);
        assert!(a.r_oi().unwrap().angle_to(&b.r_oi().unwrap()) < 1e-11);
    }
    // A required column is still required.
    let text = std::fs::read_to_string(&p).unwrap().replacen("qw", "q0", 1);
    std::fs::write(&p, text).unwrap();
    let e = read_csv::<TargetRow>(&p).unwrap_err().to_string();
    assert!(e.contains("missing column `qw`"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `servicer_rows` puts each servicer's rows on the target's time grid, and names the line of
/// a row that does not fit.
#[test]
fn servicer_rows_follow_the_target_grid_or_name_the_line() {
    let (sc, run) = short_paper_run(0.3);
    let mut files = RunFiles {
        trajectory: run.samples.iter().map(TrajectoryRow::from).collect(),
        target: run.target.iter().map(TargetRow::from).collect(),
    };
    let ns = sc.servicers.len();
    let dir = Path::new("run");
    let rows = files.servicer_rows(ns, dir).unwrap();
    assert_eq!(rows.len(), ns);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), files.target.len());
        assert!(r.iter().all(|x| x.id == i + 1));
        assert!(r.iter().zip(&files.target).all(|(x, t)| x.t_s == t.t_s));
    }
    let msg = |f: &RunFiles, n: usize| f.servicer_rows(n, dir).unwrap_err().to_string();
    // One servicer fewer in the scenario than in the file: the first row of servicer 3.
    let e = msg(&files, ns - 1);
    assert!(
        e.contains("run/trajectory.csv: line 4, column `id`: `3` is not a servicer id"),
        "{e}"
    );
    // A row off the grid, then a missing last row.
    files.trajectory[4].t_s += 0.05;
    let e = msg(&files, ns);
    assert!(
        e.contains("line 6, column `t_s`: servicer 2's sample 2"),
        "{e}"
    );
    files.trajectory[4].t_s -= 0.05;
    files.trajectory.pop();
    let e = msg(&files, ns);
    assert!(
        e.contains(&format!(
            "servicer 3 has {} samples, target.csv {}",
            files.target.len() - 1,
            files.target.len()
        )),
        "{e}"
    );
}
