//! Outputs are safe: an existing output directory is never silently mixed with a new run,
//! `--force` replaces only rvdock's own files, nothing is written outside `--out`, no
//! temporary file is left behind, and a closed stdout does not crash the command.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rvdock"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 0.2 s paper scenario in `dir/short.toml`.
fn short(dir: &Path) -> PathBuf {
    let text = rvdock::scenario::PAPER_TOML.replace("duration_s = 40.0", "duration_s = 0.2");
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(sc: &Path, out: &Path, force: bool) -> std::process::Output {
    let mut c = bin();
    c.arg("run").arg(sc).arg("--out").arg(out);
    if force {
        c.arg("--force");
    }
    c.output().unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_run_writes_only_its_files_inside_out() {
    let dir = tmp("only");
    let sc = short(&dir);
    let out = dir.join("nested/run");
    let o = run(&sc, &out, false);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A plain run (no --dispersed, no --ccsds) writes every run file but dispersion.json, and
    // the figures.
    let mut expected: Vec<String> = rvdock::sim::RUN_FILES
        .iter()
        .chain(rvdock::sim::RUN_DIRS)
        .filter(|s| **s != "dispersion.json" && **s != "ccsds")
        .map(|s| s.to_string())
        .collect();
    expected.sort();
    assert_eq!(
        names(&out),
        expected,
        "exactly the run files, no temporaries"
    );
    assert_eq!(
        names(&dir),
        ["nested", "short.toml"],
        "nothing beside --out"
    );
    assert_eq!(names(&dir.join("nested")), ["run"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_existing_run_is_not_mixed_without_force() {
    let dir = tmp("mixed");
    let sc = short(&dir);
    let out = dir.join("run");
    assert!(run(&sc, &out, false).status.success());
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let o = run(&sc, &out, false);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr.contains("the output directory exists and is not empty; pass --force"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        before,
        "untouched"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn force_replaces_the_run_and_keeps_foreign_files() {
    let dir = tmp("force");
    let sc = short(&dir);
    let out = dir.join("run");
    assert!(run(&sc, &out, false).status.success());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // A stale temporary of a crashed writer is ours and is removed.
    std::fs::write(out.join(".summary.json.tmp-12345"), "half").unwrap();
    let o = run(&sc, &out, true);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("notes.txt is not an rvdock output and was left in the output directory"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!out.join(".summary.json.tmp-12345").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn force_never_writes_into_a_directory_that_holds_no_run() {
    let dir = tmp("foreign");
    let sc = short(&dir);
    let out = dir.join("home");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("thesis.tex"), "precious").unwrap();
    let o = run(&sc, &out, true);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr.contains("holds no rvdock output"), "{stderr}");
    assert_eq!(names(&out), ["thesis.tex"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_output_path_that_is_a_file_is_refused() {
    let dir = tmp("file");
    let sc = short(&dir);
    let out = dir.join("plain");
    std::fs::write(&out, "x").unwrap();
    let o = run(&sc, &out, true);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr.contains("exists and is not a directory"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_empty_existing_directory_is_used() {
    let dir = tmp("empty");
    let sc = short(&dir);
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    assert!(run(&sc, &out, false).status.success());
    assert!(out.join("summary.json").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_stdout_does_not_panic() {
    for args in [&["scenario"][..], &["model", "--json"][..]] {
        let mut child = bin()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader goes away at once, as `| head -0` would
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(o.status.success(), "{args:?}: {:?} {stderr}", o.status);
    }
}
