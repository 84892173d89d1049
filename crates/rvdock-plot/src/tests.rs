//! End-to-end tests of `render_run` on synthetic run directories.
//!
//! The synthetic run is analytic: the target tumbles at a constant body rate, R_OI turns at a
//! constant orbital rate, each servicer spirals in onto its docking reference `R_OT p_i` with a
//! critically damped envelope, and its attitude slerps onto the target's. Set
//! `RVDOCK_PLOT_KEEP=1` to keep the output directories (their paths are printed).

use std::borrow::Cow;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rvdock::math::so3;
use rvdock::runfile::{csv_text, RunFileError, TargetRow, TrajectoryRow};

use super::*;

fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let d = std::env::temp_dir().join(format!(
        "rvdock-plot-{name}-{}-{}-{nanos}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn cleanup(dir: &Path) {
    if std::env::var_os("RVDOCK_PLOT_KEEP").is_some() {
        eprintln!("kept {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(dir);
    }
}

pub(crate) fn paper_context() -> PlotContext {
    PlotContext {
        scenario_name: "synthetic".into(),
        max_velocity_mps: 1.0,
        max_angular_velocity_radps: 0.5,
        max_force_n: 120.0,
        max_torque_nm: 40.0,
        servicer_safety_distance_m: 1.0,
        obstacles: vec![
            ([-6.1, 11.0, 11.2], 1.6),
            ([-3.9, 7.1, 7.2], 1.2),
            ([-2.2, 3.9, 4.0], 0.8),
        ],
        docking_ports_m: vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]],
        position_tol_m: 0.05,
        velocity_tol_mps: 0.02,
        attitude_tol_rad: 1f64.to_radians(),
        angular_velocity_tol_radps: 0.01,
        target_half_extents_m: [0.5; 3],
    }
}

/// The size of the synthetic run.
#[derive(Clone, Copy)]
struct Synth {
    n_servicers: usize,
    duration_s: f64,
}

/// The rows of `trajectory.csv` and `target.csv` of an analytic run.
fn synthetic_run(cfg: Synth) -> (Vec<TrajectoryRow>, Vec<TargetRow>) {
    let dt = 0.1;
    let steps = (cfg.duration_s / dt).round() as usize;
    let w_d = Vector3::new(0.4, 0.3, 0.2);
    let r_d0 = so3::exp(&Vector3::new(2.3, -2.0, 0.0));
    let n_orb = 1.1e-3 * 20.0; // exaggerated so that R_OI visibly turns
    let r_oi0 = so3::exp(&Vector3::new(0.3, -0.5, 1.1));
    let target_rot = |t: f64| r_d0 * so3::exp(&(w_d * t));
    let r_oi = |t: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), -n_orb * t) * r_oi0;
    let starts = [
        ([-8.0, 15.0, 16.0], [0.0, 0.0, 0.0]),
        ([-8.0, 17.0, 16.0], [0.4, 0.6, -0.3]),
        ([-10.0, 15.0, 16.0], [1.0, -0.8, 0.2]),
        ([6.0, -12.0, 9.0], [-0.5, 0.2, 0.9]),
        ([7.0, 10.0, -12.0], [0.2, -0.4, 0.5]),
        ([-12.0, -9.0, 5.0], [-0.3, 0.1, -0.6]),
    ];
    let ports = [
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [-1.0, 0.0, 0.0],
    ];
    let tau = 4.5;
    let rd = |i: usize, t: f64| -> Vector3<f64> {
        let p = Vector3::from(ports[i]);
        r_oi(t) * target_rot(t) * p
    };
    let pos = |i: usize, t: f64| -> Vector3<f64> {
        let e0 = Vector3::from(starts[i].0) - rd(i, 0.0);
        let env = (1.0 + t / tau) * (-t / tau).exp();
        let spiral = Vector3::new((0.7 * t).sin(), (0.7 * t).cos() - 1.0, 0.0)
            * (2.0 * (i as f64 + 1.0) * t * (-t / 3.0).exp());
        rd(i, t) + e0 * env + spiral * env
    };
    let att = |i: usize, t: f64| -> Rotation3<f64> {
        let r0 = so3::exp(&Vector3::from(starts[i].1));
        let s = 1.0 - (-t / 2.0).exp();
        so3::exp(&(so3::log(&(target_rot(t) * r0.inverse())) * s)) * r0
    };
    let h = 1e-4;
    let d1 = |f: &dyn Fn(f64) -> Vector3<f64>, t: f64| (f(t + h) - f(t - h)) / (2.0 * h);
    let d2 = |f: &dyn Fn(f64) -> Vector3<f64>, t: f64| {
        (f(t + 10.0 * h) - 2.0 * f(t) + f(t - 10.0 * h)) / (100.0 * h * h)
    };

    let mut traj = Vec::new();
    let mut targ = Vec::new();
    let mut hold = vec![3.0f64; cfg.n_servicers];
    for k in 0..=steps {
        let t = k as f64 * dt;
        let rt = target_rot(t);
        let q = UnitQuaternion::from_rotation_matrix(&rt);
        let phi = so3::log(&rt);
        let qo = UnitQuaternion::from_rotation_matrix(&r_oi(t));
        targ.push(TargetRow {
            t_s: t,
            phi_x_rad: phi.x,
            phi_y_rad: phi.y,
            phi_z_rad: phi.z,
            qw: q.w,
            qx: q.i,
            qy: q.j,
            qz: q.k,
            wx_radps: w_d.x,
            wy_radps: w_d.y,
            wz_radps: w_d.z,
            r_oi_qw: qo.w,
            r_oi_qx: qo.i,
            r_oi_qy: qo.j,
            r_oi_qz: qo.k,
            // The figures need no ECI state (empty cells, as a file from before the columns).
            eci_x_m: None,
            eci_y_m: None,
            eci_z_m: None,
            eci_vx_mps: None,
            eci_vy_mps: None,
            eci_vz_mps: None,
        });

        for (i, hold) in hold.iter_mut().enumerate() {
            let r = pos(i, t);
            let v = d1(&|s| pos(i, s), t);
            let a = d2(&|s| pos(i, s), t);
            let ri = att(i, t);
            let phi_i = so3::log(&ri);
            let w_i = so3::log(&(ri.inverse() * att(i, t + h))) / h;
            let r_d = rd(i, t);
            let v_d = d1(&|s| rd(i, s), t);
            // Body force ~ m a, saturated at 120 N; torque a decaying wobble.
            let f_cmd = (r_oi(t) * ri).inverse() * (a * 150.0);
            let f = f_cmd.map(|c| c.clamp(-120.0, 120.0));
            let tau_cmd = Vector3::new(55.0, -30.0, 12.0) * (-t / 2.0).exp() * (1.3 * t).cos();
            let tq = tau_cmd.map(|c| c.clamp(-40.0, 40.0));
            let att_err = so3::log(&(ri * rt.inverse())).norm();
            let angvel_err = (rt * (w_i - w_d)).norm();
            if r.norm() - *hold <= std::f64::consts::FRAC_1_SQRT_2 {
                *hold = (0.95 * *hold).max(1.0);
            }
            let status = if k % 97 == 13 && i == 1 {
                "fallback_shifted"
            } else {
                "solved"
            };
            traj.push(TrajectoryRow {
                t_s: t,
                id: i + 1,
                x_m: r.x,
                y_m: r.y,
                z_m: r.z,
                vx_mps: v.x,
                vy_mps: v.y,
                vz_mps: v.z,
                phi_x_rad: phi_i.x,
                phi_y_rad: phi_i.y,
                phi_z_rad: phi_i.z,
                wx_radps: w_i.x,
                wy_radps: w_i.y,
                wz_radps: w_i.z,
                fx_cmd_n: f_cmd.x,
                fy_cmd_n: f_cmd.y,
                fz_cmd_n: f_cmd.z,
                fx_n: f.x,
                fy_n: f.y,
                fz_n: f.z,
                tx_cmd_nm: tau_cmd.x,
                ty_cmd_nm: tau_cmd.y,
                tz_cmd_nm: tau_cmd.z,
                tx_nm: tq.x,
                ty_nm: tq.y,
                tz_nm: tq.z,
                pos_err_m: (r - r_d).norm(),
                vel_err_mps: (v - v_d).norm(),
                att_err_rad: att_err,
                angvel_err_radps: angvel_err,
                holding_radius_m: *hold,
                mpc_status: Cow::Borrowed(status),
                xd_m: r_d.x,
                yd_m: r_d.y,
                zd_m: r_d.z,
                vxd_mps: v_d.x,
                vyd_mps: v_d.y,
                vzd_mps: v_d.z,
                max_slack: f64::NAN,
                qp_iterations: 3,
                solve_us: 10.0,
                nav_status: Cow::Borrowed("ok"),
                fault: Cow::Borrowed("none"),
                drifting_neighbours: 0,
                max_neighbour_age_s: 0.0,
                ..Default::default()
            });
        }
    }
    (traj, targ)
}

/// Writes `trajectory.csv` and `target.csv` of `rows` into `dir`.
fn write_rows(dir: &Path, (traj, targ): &(Vec<TrajectoryRow>, Vec<TargetRow>)) {
    std::fs::write(dir.join("trajectory.csv"), csv_text(traj)).unwrap();
    std::fs::write(dir.join("target.csv"), csv_text(targ)).unwrap();
}

/// Writes the files of the analytic run into `dir`.
fn write_synthetic_run(dir: &Path, cfg: Synth) {
    write_rows(dir, &synthetic_run(cfg));
}

fn expected_figures(n: usize) -> Vec<String> {
    let mut v = Vec::new();
    for id in 1..=n {
        v.push(format!("tracking_s{id}"));
        v.push(format!("inputs_s{id}"));
    }
    v.extend(["errors", "separations", "view3d"].map(String::from));
    v
}

/// Decodes a PNG, checks its magic, size and that it is not blank; returns its dimensions.
fn check_png(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let dec = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px = &buf[..info.buffer_size()];
    let colours: HashSet<&[u8]> = px.chunks_exact(3).collect();
    assert!(
        colours.len() > 100,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    let white = px.chunks_exact(3).filter(|p| *p == [255, 255, 255]).count();
    let total = px.len() / 3;
    assert!(
        white < total * 97 / 100,
        "{}: {white} of {total} pixels are white",
        path.display()
    );
    (info.width, info.height)
}

fn check_svg(path: &Path) {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(s.trim_start().starts_with("<svg"), "{}", path.display());
    assert!(s.trim_end().ends_with("</svg>"), "{}", path.display());
    assert!(s.len() > 8_000, "{}: {} bytes", path.display(), s.len());
    assert!(
        s.matches("<text").count() > 10,
        "{}: too little text",
        path.display()
    );
    assert!(
        s.contains("<polyline") || s.contains("<path"),
        "{}",
        path.display()
    );
}

/// Decodes the GIF: magic, size, frame count, colours of the first frame; returns frames.
fn check_gif(path: &Path) -> usize {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::io::Cursor::new(&bytes)).unwrap();
    assert_eq!((dec.width(), dec.height()), (640, 480));
    let mut n = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        if n == 0 {
            assert_eq!((f.width, f.height), (640, 480));
            let colours: HashSet<&[u8]> = f.buffer.chunks_exact(4).collect();
            assert!(
                colours.len() > 30,
                "first frame has {} colours",
                colours.len()
            );
        }
        n += 1;
    }
    n
}

#[test]
fn renders_every_figure_and_the_animation() {
    let dir = temp_dir("full");
    write_synthetic_run(
        &dir,
        Synth {
            n_servicers: 3,
            duration_s: 10.0,
        },
    );
    let opts = PlotOptions {
        animation: true,
        animation_fps: 15,
        max_animation_frames: 60,
    };
    let rep = render_run(&dir, &paper_context(), &opts).unwrap();
    let names = expected_figures(3);
    assert_eq!(rep.files.len(), 2 * names.len() + 1);
    for n in &names {
        let png = dir.join("figures").join(format!("{n}.png"));
        let svg = dir.join("figures").join(format!("{n}.svg"));
        assert!(rep.files.contains(&png) && rep.files.contains(&svg), "{n}");
        let (w, h) = check_png(&png);
        assert!(
            (1000..=2000).contains(&w) && (600..=1600).contains(&h),
            "{n}: {w}×{h}"
        );
        check_svg(&svg);
    }
    let gif_path = dir.join("animation.gif");
    assert!(rep.files.contains(&gif_path));
    // 101 samples, at most 60 frames: stride 2 → 51 frames.
    assert_eq!(check_gif(&gif_path), 51);
    let size = std::fs::metadata(&gif_path).unwrap().len();
    assert!(size < 5_000_000, "GIF of {size} bytes");
    assert!(rep.figures_s > 0.0 && rep.animation_s > 0.0);
    cleanup(&dir);
}

#[test]
fn renders_one_servicer_without_obstacles_or_name() {
    let dir = temp_dir("minimal");
    write_synthetic_run(
        &dir,
        Synth {
            n_servicers: 1,
            duration_s: 3.0,
        },
    );
    let mut ctx = paper_context();
    ctx.obstacles.clear();
    ctx.scenario_name.clear();
    let opts = PlotOptions {
        animation: true,
        animation_fps: 10,
        max_animation_frames: 5,
    };
    let rep = render_run(&dir, &ctx, &opts).unwrap();
    for n in expected_figures(1) {
        check_png(&dir.join("figures").join(format!("{n}.png")));
        check_svg(&dir.join("figures").join(format!("{n}.svg")));
    }
    // 31 samples, at most 5 frames: stride 7 → t = 0, 0.7, …, 2.8 and the last sample.
    assert_eq!(check_gif(&dir.join("animation.gif")), 6);
    assert_eq!(rep.files.len(), 2 * 5 + 1);
    cleanup(&dir);
}

#[test]
fn nan_values_do_not_break_drawing_and_the_animation_can_be_disabled() {
    let dir = temp_dir("nan");
    let mut rows = synthetic_run(Synth {
        n_servicers: 2,
        duration_s: 2.0,
    });
    // Poison a few values with NaN / inf, as a diverged run might write them.
    for k in [4, 8] {
        let r = &mut rows.0[k];
        r.x_m = f64::NAN;
        r.pos_err_m = f64::INFINITY;
        r.fz_cmd_n = f64::NEG_INFINITY;
    }
    write_rows(&dir, &rows);
    let opts = PlotOptions {
        animation: true,
        animation_fps: 15,
        max_animation_frames: 8,
    };
    let rep = render_run(&dir, &paper_context(), &opts).unwrap();
    assert!(rep.animation_s > 0.0);
    check_gif(&dir.join("animation.gif"));
    for n in expected_figures(2) {
        check_png(&dir.join("figures").join(format!("{n}.png")));
    }
    // Without the animation nothing else changes.
    std::fs::remove_file(dir.join("animation.gif")).unwrap();
    let opts = PlotOptions {
        animation: false,
        ..Default::default()
    };
    let rep = render_run(&dir, &paper_context(), &opts).unwrap();
    assert_eq!(rep.animation_s, 0.0);
    assert!(!dir.join("animation.gif").exists());
    assert_eq!(rep.files.len(), 2 * expected_figures(2).len());
    cleanup(&dir);
}

#[test]
fn a_single_sample_and_a_degenerate_context_still_render() {
    let dir = temp_dir("degenerate");
    write_synthetic_run(
        &dir,
        Synth {
            n_servicers: 3,
            duration_s: 0.0,
        },
    );
    let ctx = PlotContext {
        scenario_name: "degenerate ünïcödé".into(),
        max_velocity_mps: 0.0,
        max_angular_velocity_radps: f64::NAN,
        max_force_n: f64::INFINITY,
        max_torque_nm: -1.0,
        servicer_safety_distance_m: 0.0,
        obstacles: vec![([f64::NAN, 0.0, 0.0], 1.0), ([1.0, 2.0, 3.0], 0.0)],
        docking_ports_m: vec![],
        position_tol_m: 0.0,
        velocity_tol_mps: -1.0,
        attitude_tol_rad: f64::NAN,
        angular_velocity_tol_radps: 1e300,
        target_half_extents_m: [0.0, 0.5, f64::NAN],
    };
    let opts = PlotOptions {
        animation: true,
        animation_fps: 0,
        max_animation_frames: 0,
    };
    let rep = render_run(&dir, &ctx, &opts).unwrap();
    assert_eq!(rep.files.len(), 2 * expected_figures(3).len() + 1);
    assert_eq!(check_gif(&dir.join("animation.gif")), 1);
    cleanup(&dir);
}

#[test]
fn a_missing_column_is_named() {
    let dir = temp_dir("column");
    write_synthetic_run(
        &dir,
        Synth {
            n_servicers: 2,
            duration_s: 1.0,
        },
    );
    let p = dir.join("trajectory.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, text.replacen("att_err_rad", "attitude_error", 1)).unwrap();
    let err = render_run(&dir, &paper_context(), &PlotOptions::default()).unwrap_err();
    match &err {
        PlotError::Read(RunFileError::MissingColumn { path, column }) => {
            assert_eq!(path, &p);
            assert_eq!(column, "att_err_rad");
        }
        e => panic!("unexpected error {e:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("trajectory.csv") && msg.contains("att_err_rad"),
        "{msg}"
    );
    cleanup(&dir);
}

#[test]
fn a_missing_file_is_named() {
    let dir = temp_dir("file");
    write_synthetic_run(
        &dir,
        Synth {
            n_servicers: 1,
            duration_s: 1.0,
        },
    );
    std::fs::remove_file(dir.join("target.csv")).unwrap();
    let err = render_run(&dir, &paper_context(), &PlotOptions::default()).unwrap_err();
    assert!(
        matches!(&err, PlotError::Read(RunFileError::Io { path, .. }) if path.ends_with("target.csv"))
    );
    let msg = err.to_string();
    assert!(msg.contains("target.csv"), "{msg}");
    // A bad number names the file, the line and the column.
    write_synthetic_run(
        &dir,
        Synth {
            n_servicers: 1,
            duration_s: 1.0,
        },
    );
    let p = dir.join("target.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<&str> = lines[3].split(',').collect();
    cells[1] = "abc"; // phi_x_rad
    lines[3] = cells.join(",");
    std::fs::write(&p, lines.join("\n")).unwrap();
    let msg = render_run(&dir, &paper_context(), &PlotOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("target.csv") && msg.contains("line 4") && msg.contains("phi_x_rad"),
        "{msg}"
    );
    cleanup(&dir);
}

/// The size of the paper's run: 3 servicers, 40 s at 10 Hz. Prints the timings; run with
/// `cargo test --release -p rvdock-cli paper_sized -- --ignored --nocapture`.
#[test]
#[ignore = "timing run; use --release"]
fn paper_sized_run_timings() {
    let dir = temp_dir("paper");
    write_synthetic_run(
        &dir,
        Synth {
            n_servicers: 3,
            duration_s: 40.0,
        },
    );
    let rep = render_run(&dir, &paper_context(), &PlotOptions::default()).unwrap();
    let gif = std::fs::metadata(dir.join("animation.gif")).unwrap().len();
    let frames = check_gif(&dir.join("animation.gif"));
    eprintln!(
        "figures {:.2} s, animation {:.2} s ({frames} frames), GIF {:.2} MB, dir {}",
        rep.figures_s,
        rep.animation_s,
        gif as f64 / 1e6,
        dir.display()
    );
    assert!(gif < 5_000_000);
    cleanup(&dir);
}

#[test]
fn the_figures_say_what_they_clip_and_where_a_keep_out_was_entered() {
    let dir = temp_dir("notes");
    let mut rows = synthetic_run(Synth {
        n_servicers: 2,
        duration_s: 4.0,
    });
    // Attitude errors far below the axis floor late in the run; servicer 1 at the centre of
    // obstacle 1 (ρ = 1.6 m) at one sample: clearance −1.6 m.
    let ctx = paper_context();
    let (c, _) = ctx.obstacles[0];
    for r in rows.0.iter_mut() {
        if r.t_s > 3.0 {
            r.att_err_rad = 1e-12;
        }
    }
    let k = rows
        .0
        .iter()
        .position(|r| r.id == 1 && r.t_s > 2.0)
        .unwrap();
    let t_inside = rows.0[k].t_s;
    (rows.0[k].x_m, rows.0[k].y_m, rows.0[k].z_m) = (c[0], c[1], c[2]);
    write_rows(&dir, &rows);
    let opts = PlotOptions {
        animation: false,
        ..PlotOptions::default()
    };
    render_run(&dir, &ctx, &opts).unwrap();
    let errors = std::fs::read_to_string(dir.join("figures/errors.svg")).unwrap();
    assert!(errors.contains("are drawn on the axis floor"));
    let sep = std::fs::read_to_string(dir.join("figures/separations.svg")).unwrap();
    assert!(sep.contains("keep-out entered"));
    let min = format!("min -1600 mm (S1, t = {} s)", timeseries::fmt_num(t_inside));
    assert!(sep.contains(&min), "{min} not in separations.svg");
    cleanup(&dir);
}

#[test]
fn with_many_servicers_the_separations_show_each_closest_neighbour_and_the_closest_pair() {
    let dir = temp_dir("many");
    let rows = synthetic_run(Synth {
        n_servicers: 6,
        duration_s: 4.0,
    });
    write_rows(&dir, &rows);
    let opts = PlotOptions {
        animation: false,
        ..PlotOptions::default()
    };
    render_run(&dir, &paper_context(), &opts).unwrap();
    let sep = std::fs::read_to_string(dir.join("figures/separations.svg")).unwrap();
    // The oracle: the smallest ‖r_i − r_j‖ − r_CAS over every pair and sample, by brute force.
    let (mut best, mut at) = (f64::INFINITY, (0.0, 0, 0));
    for a in &rows.0 {
        for b in rows.0.iter().filter(|b| b.t_s == a.t_s && b.id > a.id) {
            let d = ((a.x_m - b.x_m).powi(2) + (a.y_m - b.y_m).powi(2) + (a.z_m - b.z_m).powi(2))
                .sqrt();
            if d - 1.0 < best {
                (best, at) = (d - 1.0, (a.t_s, a.id, b.id));
            }
        }
    }
    let min = format!(
        "closest pair: min ‖r_i − r_j‖ − r_CAS: min {} mm (S{}–S{}, t = {} s)",
        timeseries::fmt_mm(1e3 * best),
        at.1,
        at.2,
        timeseries::fmt_num(at.0)
    );
    assert!(sep.contains(&min), "{min} not in separations.svg");
    for id in 1..=6 {
        assert!(sep.contains(&format!("servicer {id} to its closest neighbour")));
    }
    assert!(
        !sep.contains("‖r_1 − r_2‖"),
        "15 pairs are not drawn one by one"
    );
    cleanup(&dir);
}

/// Decoded RGB pixels of a PNG.
fn pixels(path: &Path) -> Vec<[u8; 3]> {
    let bytes = std::fs::read(path).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

#[test]
fn a_campaign_where_no_run_docked_says_so() {
    use rvdock::mc::{RunRecord, RunStatus};
    let ctx = CampaignContext {
        scenario: "synthetic".into(),
        servicers: 2,
        servicer_safety_distance_m: 1.0,
    };
    let bar = style::servicer_color(1);
    let is_bar = |p: &[u8; 3]| *p == [bar.0, bar.1, bar.2];
    let reddish = |p: &[u8; 3]| p[0] > 150 && p[1] < 110 && p[2] < 110;

    let failed: Vec<RunRecord> = (0..5)
        .map(|k| RunRecord::failed(k, k as u64, RunStatus::SimFailed, 2, 0, "x".into()))
        .collect();
    let dir = temp_dir("mc-none");
    let files = render_campaign(&dir, &ctx, &failed).unwrap();
    assert_eq!(files.len(), 4);
    let px = pixels(&dir.join("figures/mc_docking_time.png"));
    assert!(!px.iter().any(is_bar), "bars drawn for no value");
    assert!(px.iter().filter(|p| reddish(p)).count() > 500, "no message");
    cleanup(&dir);

    let docked: Vec<RunRecord> = failed
        .into_iter()
        .enumerate()
        .map(|(k, mut r)| {
            r.status = RunStatus::Ok;
            r.docked_all = true;
            r.t_dock_s = Some(20.0 + k as f64);
            r.min_servicer_separation_m = Some(1.1 + 0.1 * k as f64);
            r
        })
        .collect();
    let dir = temp_dir("mc-docked");
    render_campaign(&dir, &ctx, &docked).unwrap();
    let px = pixels(&dir.join("figures/mc_docking_time.png"));
    assert!(px.iter().filter(|p| is_bar(p)).count() > 10_000);
    assert!(px.iter().filter(|p| reddish(p)).count() < 50);
    cleanup(&dir);
}
