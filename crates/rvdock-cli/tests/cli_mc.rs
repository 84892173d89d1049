//! `rvdock mc` end to end: outputs, identical rows for any --jobs and any --shard with
//! `mc merge`, figures, and `rvdock run --seed S --dispersed` re-running one campaign run.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rvdock"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-climc-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `scenarios/paper-mc.toml` shortened to `duration_s`.
fn short_mc(dir: &Path, duration_s: f64) -> PathBuf {
    let text = include_str!("../../../scenarios/paper-mc.toml")
        .replace("duration_s = 40.0", &format!("duration_s = {duration_s}"));
    let p = dir.join("short-mc.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{:?}\nstdout: {}\nstderr: {}",
        cmd,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // stderr is not a terminal here: no progress bar may leak into it.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("runs  "),
        "progress bar drawn to a pipe: {err}"
    );
    String::from_utf8(out.stdout).unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn mc_is_identical_for_any_jobs_and_sharding_and_reruns_a_seed() {
    let dir = tmp("det");
    let sc = short_mc(&dir, 0.3);
    let whole = dir.join("whole");
    let mc = |out: &Path, extra: &[&str]| {
        let mut c = bin();
        c.arg("mc")
            .arg(&sc)
            .args(["--runs", "5", "--seed", "42", "--out"])
            .arg(out)
            .args(extra);
        ok(&mut c)
    };
    let text = mc(&whole, &["--jobs", "1"]);
    assert!(text.contains("5 runs"), "{text}");
    for f in [
        "runs.csv",
        "mc_summary.json",
        "campaign.json",
        "scenario.toml",
        "figures/mc_docking_time.png",
        "figures/mc_min_separation.png",
        "figures/mc_distance_vs_time.png",
        "figures/mc_servicer_success.png",
    ] {
        assert!(whole.join(f).is_file(), "{f} missing");
    }
    let csv = read(&whole.join("runs.csv"));
    assert_eq!(csv.lines().count(), 6);
    let summary: serde_json::Value =
        serde_json::from_str(&read(&whole.join("mc_summary.json"))).unwrap();
    for key in [
        "success",
        "runs_with_collision",
        "runs_with_violation",
        "docking_time_s",
        "min_servicer_separation_m",
        "min_obstacle_clearance_m",
        "delta_v_mps",
        "worst_run",
    ] {
        assert!(summary.get(key).is_some(), "{key}");
    }
    assert_eq!(summary["success"]["wilson95"].as_array().unwrap().len(), 2);
    for q in ["p50", "p95", "p99", "max"] {
        assert!(summary["delta_v_mps"][q].is_number(), "{q}");
    }

    let two = dir.join("two");
    mc(&two, &["--jobs", "2", "--no-figures"]);
    assert_eq!(read(&two.join("runs.csv")), csv);
    assert_eq!(
        read(&two.join("mc_summary.json")),
        read(&whole.join("mc_summary.json"))
    );

    let s1 = dir.join("s1");
    let s2 = dir.join("s2");
    mc(&s1, &["--shard", "1/2", "--no-figures"]);
    mc(&s2, &["--shard", "2/2", "--jobs", "1", "--no-figures"]);
    let merged = dir.join("merged");
    ok(bin()
        .args(["mc", "merge"])
        .arg(&s2)
        .arg(&s1)
        .arg("--out")
        .arg(&merged));
    assert_eq!(read(&merged.join("runs.csv")), csv);
    assert_eq!(
        read(&merged.join("mc_summary.json")),
        read(&whole.join("mc_summary.json"))
    );
    assert!(merged.join("figures/mc_servicer_success.png").is_file());

    // A missing shard is refused.
    let out = bin()
        .args(["mc", "merge"])
        .arg(&s1)
        .arg("--out")
        .arg(dir.join("partial"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));

    // Re-run the third run by its seed: the same row, with the full outputs.
    let row = csv.lines().nth(3).unwrap();
    let seed = row.split(',').nth(1).unwrap();
    let one = dir.join("one");
    ok(bin()
        .args(["run", "--seed", seed, "--dispersed"])
        .arg(&sc)
        .arg("--out")
        .arg(&one)
        .arg("--no-figures"));
    for f in [
        "summary.json",
        "trajectory.csv",
        "dispersion.json",
        "scenario.toml",
    ] {
        assert!(one.join(f).is_file(), "{f} missing");
    }
    let s: serde_json::Value = serde_json::from_str(&read(&one.join("summary.json"))).unwrap();
    let d: serde_json::Value = serde_json::from_str(&read(&one.join("dispersion.json"))).unwrap();
    assert_eq!(d["seed"].as_u64().unwrap().to_string(), seed);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let field = |name: &str| {
        row.split(',')
            .nth(header.iter().position(|h| *h == name).unwrap())
            .unwrap()
    };
    let dv: f64 = s["servicers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["delta_v_mps"].as_f64().unwrap())
        .sum();
    assert_eq!(dv, field("delta_v_mps").parse::<f64>().unwrap());
    assert_eq!(
        s["min_servicer_separation_m"].as_f64().unwrap(),
        field("min_servicer_separation_m").parse::<f64>().unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mc_rejects_bad_arguments_cleanly() {
    let dir = tmp("bad");
    let sc = short_mc(&dir, 0.2);
    for args in [
        vec!["--shard", "0/2"],
        vec!["--shard", "3/2"],
        vec!["--runs", "0"],
    ] {
        let out = bin()
            .arg("mc")
            .arg(&sc)
            .args(&args)
            .arg("--out")
            .arg(dir.join("x"))
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
    }
    // --seed and --dispersed go together.
    let out = bin()
        .args(["run", "--seed", "3"])
        .arg(&sc)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let _ = std::fs::remove_dir_all(&dir);
}
