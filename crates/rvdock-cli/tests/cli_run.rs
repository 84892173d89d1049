//! `rvdock run` end to end: the files, columns and summary keys of a run (docs/outputs.md).

use std::path::PathBuf;
use std::process::Command;

use rvdock::runfile::{column_names, RunFiles, TrajectoryRow};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rvdock"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario shortened to `duration_s`, written next to the outputs.
fn short_scenario(dir: &std::path::Path, duration_s: f64, extra: &str) -> PathBuf {
    let out = bin().arg("scenario").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let text = text.replace("duration_s = 40.0", &format!("duration_s = {duration_s}"));
    let text = text.replace("control = \"mpc\"                # or \"none\"", extra);
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn run_writes_every_spec_output() {
    let dir = tmp("run");
    let sc = short_scenario(&dir, 1.0, "control = \"mpc\"");
    let out_dir = dir.join("out");
    let out = bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out_dir)
        .arg("--no-figures")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    for key in [
        "scenario",
        "docked_all",
        "wall_s",
        "servicers",
        "min_servicer_separation_m",
        "min_obstacle_clearance_m",
        "min_target_clearance_m",
        "violations",
        "mpc",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    for key in [
        "force",
        "torque",
        "velocity",
        "angular_velocity",
        "target",
        "servicer",
        "obstacle",
    ] {
        assert!(
            summary["violations"].get(key).is_some(),
            "violations lacks {key}"
        );
    }
    for key in [
        "solves",
        "failures",
        "solve_us_median",
        "solve_us_p99",
        "solve_us_max",
        "iterations_median",
    ] {
        assert!(summary["mpc"].get(key).is_some(), "mpc lacks {key}");
    }
    let s1 = &summary["servicers"][0];
    for key in [
        "id",
        "docked",
        "t_pos_conv_s",
        "t_vel_conv_s",
        "t_att_conv_s",
        "t_angvel_conv_s",
        "final_pos_err_m",
        "final_vel_err_mps",
        "final_att_err_rad",
        "final_angvel_err_radps",
        "delta_v_mps",
        "max_abs_force_n",
        "max_abs_torque_nm",
        "max_abs_velocity_mps",
        "max_abs_angular_velocity_radps",
    ] {
        assert!(s1.get(key).is_some(), "servicer entry lacks {key}");
    }
    assert_eq!(s1["id"], 1);
    assert_eq!(summary["mpc"]["solves"], 33);

    // trajectory.csv and target.csv read back as the rows of rvdock::runfile.
    let files = RunFiles::read(&out_dir).unwrap();
    let rows = &files.trajectory;
    assert_eq!(rows.len(), 11 * 3, "t = 0, 0.1, …, 1.0 for 3 servicers");
    assert!((rows.last().unwrap().t_s - 1.0).abs() < 1e-9);
    // The first row is servicer 1 at its initial state.
    assert_eq!(rows[0].id, 1);
    assert!((rows[0].x_m + 8.0).abs() < 1e-9);
    let header = std::fs::read_to_string(out_dir.join("trajectory.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert_eq!(header, column_names::<TrajectoryRow>().join(","));

    assert_eq!(files.target.len(), 11);
    // The rotation vector and quaternion agree (|q| = 1, angle = |φ|).
    let r = &files.target[0];
    let phi = r.rotation_vector_rad().norm();
    assert!((2.0 * r.qw.abs().min(1.0).acos() - phi).abs() < 1e-6);
    assert!((phi - (2.3f64 * 2.3 + 4.0).sqrt()).abs() < 1e-9);
}

#[test]
fn free_drift_applies_no_input() {
    let dir = tmp("drift");
    let sc = short_scenario(&dir, 1.0, "control = \"none\"");
    let out_dir = dir.join("out");
    let out = bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out_dir)
        .arg("--no-figures")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["mpc"]["solves"], 0);
    assert_eq!(summary["servicers"][0]["delta_v_mps"], 0.0);
    assert_eq!(summary["servicers"][0]["max_abs_force_n"], 0.0);
}

#[test]
fn bad_scenario_fails_cleanly() {
    let dir = tmp("bad");
    let p = dir.join("bad.toml");
    std::fs::write(&p, "[sim]\nduration_s = -1.0\n[[servicers]]\ninitial_position_m = [-8.0, 15.0, 16.0]\ndocking_port_m = [0.0, 0.0, 1.0]\n").unwrap();
    let out = bin()
        .arg("run")
        .arg(&p)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("sim.duration_s") && err.contains("> 0"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn model_json_has_the_prediction_model() {
    let out = bin().args(["model", "--json"]).output().unwrap();
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["Ad"].as_array().unwrap().len(), 12);
    assert_eq!(j["Bd"][0].as_array().unwrap().len(), 6);
    for k in ["Q", "R", "P", "n", "servicers"] {
        assert!(j.get(k).is_some(), "{k}");
    }
    let n = j["n"].as_f64().unwrap();
    assert!((n - (3.986004418e14f64 / 7178160.0f64.powi(3)).sqrt()).abs() < 1e-15);
    assert_eq!(j["servicers"].as_array().unwrap().len(), 3);
}

/// Bytes of a file, with a message naming it if it is missing.
fn bytes(p: &std::path::Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// PNG width and height from the IHDR chunk.
fn png_size(b: &[u8]) -> (u32, u32) {
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn run_draws_every_figure_and_the_animation() {
    let dir = tmp("figs");
    let sc = short_scenario(&dir, 3.0, "control = \"mpc\"");
    let out_dir = dir.join("out");
    let out = bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("figures:"), "{stdout}");
    let mut names: Vec<String> = vec!["errors".into(), "separations".into(), "view3d".into()];
    for id in 1..=3 {
        names.push(format!("tracking_s{id}"));
        names.push(format!("inputs_s{id}"));
    }
    for n in &names {
        let png = bytes(&out_dir.join("figures").join(format!("{n}.png")));
        let (w, h) = png_size(&png);
        assert!(w >= 600 && h >= 400, "{n}.png is {w}×{h}");
        assert!(
            png.len() > 20_000,
            "{n}.png is only {} bytes: blank?",
            png.len()
        );
        let svg =
            String::from_utf8(bytes(&out_dir.join("figures").join(format!("{n}.svg")))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("</svg>"),
            "{n}.svg is not an SVG"
        );
        assert!(
            svg.len() > 20_000 && svg.matches("<text").count() > 10,
            "{n}.svg looks empty"
        );
    }
    let gif = bytes(&out_dir.join("animation.gif"));
    assert!(gif.starts_with(b"GIF89a"), "not a GIF");
    let (w, h) = (
        u16::from_le_bytes([gif[6], gif[7]]),
        u16::from_le_bytes([gif[8], gif[9]]),
    );
    assert!(w >= 320 && h >= 240, "GIF {w}×{h}");
    // One frame per MPC step at least: 31 image descriptors (0x2C) after graphic controls.
    let frames = gif.windows(2).filter(|p| p == &[0x21, 0xF9]).count();
    assert!(frames >= 31, "{frames} frames");
    assert!(
        gif.len() > 50_000 && gif.len() < 5_000_000,
        "GIF of {} bytes",
        gif.len()
    );

    // `rvdock plot DIR` redraws from the CSV files alone.
    std::fs::remove_dir_all(out_dir.join("figures")).unwrap();
    let out = bin()
        .arg("plot")
        .arg(&out_dir)
        .arg("--no-animation")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for n in &names {
        png_size(&bytes(&out_dir.join("figures").join(format!("{n}.png"))));
    }
}
