//! `rvdock bench` end to end on a shortened paper scenario: its JSON keys, the
//! export files, and the scaling mode.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rvdock"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario shortened to `duration_s`.
fn short_scenario(dir: &Path, duration_s: f64) -> PathBuf {
    let out = bin().arg("scenario").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let text = text.replace("duration_s = 40.0", &format!("duration_s = {duration_s}"));
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn json_of(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    serde_json::from_str(text.trim()).unwrap()
}

#[test]
fn bench_json_has_every_key_and_exports_the_qps() {
    let dir = tmp("json");
    let sc = short_scenario(&dir, 0.5);
    let export = dir.join("export");
    let out = bin()
        .arg("bench")
        .arg(&sc)
        .args(["--json", "--repeats", "1", "--export"])
        .arg(&export)
        .output()
        .unwrap();
    let j = json_of(&out);
    // 6 MPC steps (t = 0 … 0.5 s) of 3 servicers.
    assert_eq!(j["qps"], 18);
    assert_eq!(j["n"], 66);
    for backend in ["active_set", "clarabel"] {
        let b = &j["backends"][backend];
        for key in [
            "step_us_median",
            "step_us_p99",
            "step_us_max",
            "assembly_us_median",
            "solve_us_median",
            "iterations_median",
            "max_solution_diff",
            "run_wall_ms",
        ] {
            assert!(b[key].is_number(), "{backend} lacks {key}: {b}");
        }
        assert!(b["step_us_p99"].as_f64() >= b["step_us_median"].as_f64());
        assert!(b["step_us_max"].as_f64() >= b["step_us_p99"].as_f64());
    }
    // Both backends solve the same QPs; the active set to the polished minimizer.
    assert!(
        j["backends"]["active_set"]["max_solution_diff"]
            .as_f64()
            .unwrap()
            < 1e-3
    );
    assert!(
        j["backends"]["active_set"]["max_solution_diff_exact"]
            .as_f64()
            .unwrap()
            < 1e-8
    );

    let lines: Vec<String> = std::fs::read_to_string(export.join("qps.jsonl"))
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(lines.len(), 18);
    let first: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    for key in [
        "H",
        "f",
        "A",
        "lb",
        "ub",
        "soft",
        "soft_l1_weight",
        "soft_l2_weight",
        "x",
    ] {
        assert!(first.get(key).is_some(), "qps.jsonl lacks {key}");
    }
    let rv: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(export.join("rvdock.json")).unwrap())
            .unwrap();
    for key in [
        "active_set_resolve_us",
        "clarabel_resolve_us",
        "active_set_resolve_cold_cache_us",
        "step_us",
    ] {
        assert_eq!(
            rv["per_qp"][key].as_array().map(Vec::len),
            Some(18),
            "per_qp.{key}"
        );
    }
    assert!(export.join("README.md").exists());
}

#[test]
fn bench_table_names_both_backends() {
    let dir = tmp("table");
    let sc = short_scenario(&dir, 0.2);
    let out = bin()
        .arg("bench")
        .arg(&sc)
        .args(["--repeats", "1"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("active_set") && text.contains("clarabel"),
        "{text}"
    );
}

#[test]
fn scaling_reports_each_count_and_fits() {
    let dir = tmp("scaling");
    let sc = short_scenario(&dir, 0.3);
    let out = bin()
        .arg("bench")
        .arg(&sc)
        .args([
            "--scaling",
            "--max-servicers",
            "3",
            "--repeats",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    let j = json_of(&out);
    let points = j["scaling"]["points"].as_array().unwrap();
    assert_eq!(points.len(), 3);
    for (k, p) in points.iter().enumerate() {
        assert_eq!(p["neighbours"], k);
        // 11 steps × (18 rate and input rows + target + one per neighbour).
        assert_eq!(p["m"], 11 * (19 + k));
        assert!(p["step_us_median"].as_f64().unwrap() > 0.0);
    }
    assert!(j["scaling"]["fits"]["step_us_median"]["linear"]["slope"].is_number());
}
