//! The malformed-scenario corpus: every file in `tests/bad_scenarios/` must make `rvdock run`
//! and `rvdock model` exit with status 1 and the file's expected message on stderr, with no
//! panic and no backtrace, and without creating the output directory.
//!
//! Each `NAME.toml` says what it must produce in `# expect: TEXT` comment lines (every one must
//! appear in stderr); a file that cannot hold a comment (not UTF-8) has a sidecar `NAME.expect`
//! whose first line is a comment and whose other lines are the expected texts. Stderr must
//! start with `error: PATH: `, naming the file.

use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> Vec<(PathBuf, Vec<String>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let sidecar = p.with_extension("expect");
            let expect: Vec<String> = if sidecar.exists() {
                std::fs::read_to_string(&sidecar)
                    .unwrap()
                    .lines()
                    .skip(1)
                    .filter(|l| !l.trim().is_empty())
                    .map(str::to_owned)
                    .collect()
            } else {
                std::fs::read_to_string(&p)
                    .unwrap()
                    .lines()
                    .filter_map(|l| l.strip_prefix("# expect: "))
                    .map(str::to_owned)
                    .collect()
            };
            assert!(!expect.is_empty(), "{}: no expected message", p.display());
            (p, expect)
        })
        .collect()
}

fn check(
    args: &[&std::ffi::OsStr],
    file: &Path,
    expect: &[String],
    out_dir: &Path,
) -> Result<(), String> {
    let out = Command::new(env!("CARGO_BIN_EXE_rvdock"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .map_err(|e| e.to_string())?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    let name = file.display();
    let mut problems = Vec::new();
    if out.status.code() != Some(1) {
        problems.push(format!("exit status {:?}, not 1", out.status.code()));
    }
    if !stderr.starts_with(&format!("error: {name}: ")) {
        problems.push("stderr does not start with `error: PATH: `".to_owned());
    }
    for e in expect {
        if !stderr.contains(e.as_str()) {
            problems.push(format!("stderr lacks `{e}`"));
        }
    }
    for bad in ["panicked", "stack backtrace", "RUST_BACKTRACE"] {
        if stderr.contains(bad) {
            problems.push(format!("stderr has `{bad}`"));
        }
    }
    if out_dir.exists() {
        problems.push(format!("{} was created", out_dir.display()));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{name} ({:?}):\n  {}\n  stderr: {stderr}",
            args[0],
            problems.join("\n  ")
        ))
    }
}

#[test]
fn every_bad_scenario_is_refused_with_its_message() {
    let cases = corpus();
    assert!(cases.len() >= 50, "the corpus has {} files", cases.len());
    let tmp = std::env::temp_dir().join(format!("rvdock-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let mut failures = Vec::new();
    for (file, expect) in &cases {
        let out_dir = tmp.join(file.file_stem().unwrap());
        let run = [
            "run".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out_dir.as_os_str(),
        ];
        if let Err(e) = check(&run, file, expect, &out_dir) {
            failures.push(e);
        }
        let model = ["model".as_ref(), file.as_os_str(), "--json".as_ref()];
        if let Err(e) = check(&model, file, expect, &out_dir) {
            failures.push(e);
        }
    }
    std::fs::remove_dir_all(&tmp).unwrap();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    eprintln!(
        "{} malformed scenarios refused by `run` and `model`",
        cases.len()
    );
}
