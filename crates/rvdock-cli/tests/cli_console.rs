//! What `rvdock` prints: tables for people that agree with the files they summarize, one JSON
//! document with `--json` (equal to the file it mirrors), nothing with `--quiet`, errors that
//! say what failed, progress lines on a pipe, and the version with its git revision.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rvdock"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-console-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario shortened to `duration_s`.
fn short(dir: &Path, duration_s: f64) -> PathBuf {
    let text = rvdock::scenario::PAPER_TOML
        .replace("duration_s = 40.0", &format!("duration_s = {duration_s}"));
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// `scenarios/paper-mc.toml` shortened to `duration_s`.
fn short_mc(dir: &Path, duration_s: f64) -> PathBuf {
    let text = include_str!("../../../scenarios/paper-mc.toml")
        .replace("duration_s = 40.0", &format!("duration_s = {duration_s}"));
    let p = dir.join("short-mc.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn ok(cmd: &mut Command) -> Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?}\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

fn json_file(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The only JSON document on stdout, which holds nothing else.
fn json_doc(o: &Output) -> serde_json::Value {
    let text = stdout(o);
    assert_eq!(text.trim().lines().count(), 1, "one line of JSON: {text}");
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// `a` and `b` equal, except the keys `skip` (timings) at any depth.
fn same_except(a: &serde_json::Value, b: &serde_json::Value, skip: &[&str]) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys = |m: &serde_json::Map<String, Value>| -> Vec<String> {
                m.keys()
                    .filter(|k| !skip.contains(&k.as_str()))
                    .cloned()
                    .collect()
            };
            keys(x) == keys(y) && keys(x).iter().all(|k| same_except(&x[k], &y[k], skip))
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same_except(a, b, skip))
        }
        _ => a == b,
    }
}

#[test]
fn run_prints_a_table_for_people_that_agrees_with_summary_json() {
    let dir = tmp("human");
    let sc = short(&dir, 2.0);
    let out_dir = dir.join("out");
    let o = ok(bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out_dir)
        .arg("--no-figures"));
    let text = stdout(&o);
    // No Rust debug formatting: no Option, no struct dumps.
    assert!(!text.contains("Some("), "{text}");
    assert!(!text.contains("None"), "{text}");
    assert!(!text.contains("{ "), "{text}");
    assert!(!text.contains("Violations"), "{text}");
    let s = json_file(&out_dir.join("summary.json"));

    // The per-servicer table: a header, a unit line, one row per servicer whose Δv and largest
    // force are those of summary.json to the digits shown.
    let lines: Vec<&str> = text.lines().collect();
    let head = lines
        .iter()
        .position(|l| l.trim_start().starts_with("servicer  docked"))
        .unwrap_or_else(|| panic!("no table header: {text}"));
    assert!(lines[head + 1].contains("m/s") && lines[head + 1].contains("rad/s"));
    for (k, v) in s["servicers"].as_array().unwrap().iter().enumerate() {
        let cells: Vec<&str> = lines[head + 2 + k].split_whitespace().collect();
        assert_eq!(cells[0], v["id"].to_string(), "{text}");
        assert_eq!(cells[1], if v["docked"] == true { "yes" } else { "no" });
        let dv = format!("{:.3}", v["delta_v_mps"].as_f64().unwrap());
        let f = format!("{:.1}", v["max_abs_force_n"].as_f64().unwrap());
        assert!(cells.contains(&dv.as_str()), "{dv} not in {cells:?}");
        assert!(cells.contains(&f.as_str()), "{f} not in {cells:?}");
    }
    // Separation in metres, clearances in millimetres.
    let sep = format!(
        "closest servicers   {:.3} m",
        s["min_servicer_separation_m"].as_f64().unwrap()
    );
    assert!(text.contains(&sep), "{sep}: {text}");
    let mm: Vec<String> = s["min_obstacle_clearance_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| format!("{:.1} mm", 1e3 * c.as_f64().unwrap()))
        .collect();
    assert!(text.contains(&mm.join(", ")), "{mm:?}: {text}");
    let target = format!(
        "{:.1} mm",
        1e3 * s["min_target_clearance_m"].as_f64().unwrap()
    );
    assert!(text.contains(&target), "{target}: {text}");
    assert!(text.contains(&format!("wrote {}", out_dir.display())));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_json_is_summary_json_and_quiet_prints_nothing() {
    let dir = tmp("json");
    let sc = short(&dir, 0.5);
    let a = dir.join("a");
    let o = ok(bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&a)
        .args(["--no-figures", "--json"]));
    let doc = json_doc(&o);
    let file = json_file(&a.join("summary.json"));
    assert_eq!(doc, file, "--json prints summary.json");

    // --quiet: nothing on stdout or stderr, the same outputs written.
    let b = dir.join("b");
    let o = ok(bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&b)
        .args(["--no-figures", "--quiet"]));
    assert_eq!(stdout(&o), "");
    assert_eq!(stderr(&o), "");
    assert!(same_except(
        &json_file(&b.join("summary.json")),
        &file,
        &[
            "wall_s",
            "solve_us_median",
            "solve_us_p99",
            "solve_us_max",
            "assembly_us_median"
        ]
    ));
    // -q before the command works too, and leaves a --json document alone.
    let c = dir.join("c");
    let o = ok(bin()
        .args(["-q", "run"])
        .arg(&sc)
        .arg("--out")
        .arg(&c)
        .args(["--no-figures", "--json"]));
    assert_eq!(json_doc(&o), json_file(&c.join("summary.json")));
    assert_eq!(stderr(&o), "");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mc_json_quiet_force_and_the_worst_run_hint() {
    let dir = tmp("mc");
    let sc = short_mc(&dir, 0.3);
    let out = dir.join("camp");
    let mc = |extra: &[&str]| {
        let mut c = bin();
        c.arg("mc")
            .arg(&sc)
            .args([
                "--runs",
                "4",
                "--seed",
                "7",
                "--jobs",
                "1",
                "--no-figures",
                "--out",
            ])
            .arg(&out)
            .args(extra);
        c
    };
    let o = ok(&mut mc(&[]));
    let text = stdout(&o);
    assert!(!text.contains("Some(") && !text.contains("{ "), "{text}");
    assert!(!text.contains("(n = 0)"), "{text}");
    // Nothing docks in 0.3 s: said in words, not as a row of dashes.
    assert!(
        text.contains("docking time: no run in which every servicer docked"),
        "{text}"
    );
    assert!(text.contains("captured and docked"), "{text}");
    // The re-run hint names the scenario file, runnable as printed.
    let hint = format!("--dispersed {}", sc.display());
    assert!(text.contains(&hint), "{hint}: {text}");

    // A second campaign into the same directory is refused without --force.
    let o = mc(&[]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("pass --force"), "{}", stderr(&o));
    let o = ok(&mut mc(&["--force", "--json"]));
    let doc = json_doc(&o);
    assert_eq!(doc, json_file(&out.join("mc_summary.json")));
    assert_eq!(doc["runs"], 4);

    let o = ok(&mut mc(&["--force", "--quiet"]));
    assert_eq!(stdout(&o), "");
    assert_eq!(stderr(&o), "");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mc_on_a_pipe_prints_progress_lines() {
    let dir = tmp("progress");
    let sc = short_mc(&dir, 0.2);
    let o = ok(bin()
        .arg("mc")
        .arg(&sc)
        .args(["--runs", "3", "--jobs", "1", "--no-figures", "--out"])
        .arg(dir.join("c"))
        .env("RVDOCK_PROGRESS_S", "0"));
    let err = stderr(&o);
    // One line per finished run but the last (the report follows it).
    for n in 1..3 {
        assert!(err.contains(&format!("  {n}/3 runs, ")), "{err}");
    }
    assert!(!err.contains("3/3 runs"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn model_prints_matrices_or_json() {
    let o = ok(bin().arg("model"));
    let text = stdout(&o);
    for m in [
        "A_d (12 × 12)",
        "B_d (12 × 6)",
        "Q (12 × 12)",
        "R (6 × 6)",
        "P (12 × 12)",
    ] {
        assert!(text.contains(m), "{m}: {text}");
    }
    assert!(!text.contains('{'), "{text}");
    let j = json_doc(&ok(bin().args(["model", "--json"])));
    // The printed A_d rows are the JSON's, to the digits shown (one power of ten out).
    let ad = j["Ad"].as_array().unwrap();
    assert_eq!(ad.len(), 12);
    let first: Vec<f64> = text
        .lines()
        .skip_while(|l| !l.starts_with("A_d"))
        .nth(1)
        .unwrap()
        .split_whitespace()
        .map(|c| if c == "·" { 0.0 } else { c.parse().unwrap() })
        .collect();
    let scale = if text.contains("A_d (12 × 12) = 1e") {
        let e: i32 = text
            .split("A_d (12 × 12) = 1e")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        10f64.powi(e)
    } else {
        1.0
    };
    for (shown, exact) in first.iter().zip(ad[0].as_array().unwrap()) {
        assert!((shown * scale - exact.as_f64().unwrap()).abs() <= 0.5e-4 * scale);
    }
}

#[test]
fn plot_without_animation_says_so() {
    let dir = tmp("plot");
    let sc = short(&dir, 0.5);
    let out = dir.join("run");
    ok(bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .arg("--no-figures"));
    let text = stdout(&ok(bin().arg("plot").arg(&out).arg("--no-animation")));
    assert!(text.contains("(no animation)"), "{text}");
    assert!(!text.contains("animation 0.00"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_step_time_is_a_share_of_the_run_wall_time() {
    let dir = tmp("bench");
    let sc = short(&dir, 0.5);
    let text = stdout(&ok(bin().arg("bench").arg(&sc).args(["--repeats", "1"])));
    // "<backend>: N MPC steps took A ms in all, P % of the run's W ms wall time …": both wall
    // times of the same runs, so A ≤ W and P = 100 A / W.
    let mut seen = 0;
    for line in text.lines().filter(|l| l.contains("MPC steps took")) {
        let num_before = |marker: &str| -> f64 {
            let head = line.split(marker).next().unwrap();
            head.split_whitespace().last().unwrap().parse().unwrap()
        };
        let steps_ms = num_before(" ms in all");
        let share = num_before(" % of the run's");
        let wall_ms: f64 = line
            .split("of the run's ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(steps_ms <= wall_ms + 0.05, "{line}");
        assert!((share - 100.0 * steps_ms / wall_ms).abs() <= 1.0, "{line}");
        seen += 1;
    }
    assert_eq!(seen, 2, "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn output_directory_errors_say_what_failed() {
    let dir = tmp("outdir");
    let sc = short(&dir, 0.2);
    let file = dir.join("plain");
    std::fs::write(&file, "x").unwrap();
    let o = bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(file.join("sub"))
        .arg("--no-figures")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("cannot inspect the output directory") && err.contains("plain/sub"),
        "{err}"
    );
    // Linux: /proc takes no new directory, whoever runs the test.
    if cfg!(target_os = "linux") && Path::new("/proc/self").exists() {
        let o = bin()
            .arg("run")
            .arg(&sc)
            .args(["--out", "/proc/rvdock-no-such-dir", "--no-figures"])
            .output()
            .unwrap();
        let err = stderr(&o);
        assert!(
            err.starts_with("error: cannot create the output directory /proc/rvdock-no-such-dir: "),
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn version_names_the_git_revision_when_there_is_one() {
    let o = ok(bin().arg("--version"));
    let v = stdout(&o);
    assert!(
        v.starts_with(&format!("rvdock {}", env!("CARGO_PKG_VERSION"))),
        "{v}"
    );
    let git = |args: &[&str]| {
        Command::new("git")
            .arg("-C")
            .arg(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
    };
    // Only the workspace's own repository counts (not one the sources were unpacked into).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap();
    let ours = git(&["rev-parse", "--show-toplevel"])
        .and_then(|t| Path::new(&t).canonicalize().ok())
        .is_some_and(|t| t == root);
    let rev = if ours {
        git(&["rev-parse", "--short", "HEAD"])
    } else {
        None
    };
    match rev {
        Some(r) => assert!(v.contains(&format!("(git {r})")), "{v} lacks {r}"),
        None => assert_eq!(v.trim(), format!("rvdock {}", env!("CARGO_PKG_VERSION"))),
    }
}
