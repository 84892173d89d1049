//! Sets `RVDOCK_VERSION` for `rvdock --version`: the package version and, when the sources
//! are a git checkout and `git` is installed, the short revision (`0.1.0 (git 53a08e6)`).
//! From a source tarball, or without git, it is the package version alone.

use std::path::{Path, PathBuf};
use std::process::Command;

/// `git -C dir args…`, its trimmed stdout when it succeeds.
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_owned();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let version = std::env::var("CARGO_PKG_VERSION").unwrap_or_default();
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    // The revision of this workspace's own repository only: sources unpacked inside some other
    // checkout (a vendored tarball) must not take that checkout's revision.
    let root = dir.join("../..").canonicalize().ok();
    let ours = git(&dir, &["rev-parse", "--show-toplevel"])
        .and_then(|t| PathBuf::from(t).canonicalize().ok())
        .is_some_and(|t| Some(t) == root);
    let rev = ours
        .then(|| git(&dir, &["rev-parse", "--short", "HEAD"]))
        .flatten();
    if rev.is_some() {
        // Rebuild when HEAD moves: HEAD itself (a branch switch, a detached checkout) and the
        // branch it points to (a commit). Only paths that exist: a missing one would make
        // cargo re-run this script on every build.
        let abs = |p: String| {
            let p = PathBuf::from(p);
            if p.is_absolute() {
                p
            } else {
                dir.join(p)
            }
        };
        let mut watch = Vec::new();
        if let Some(head) = git(&dir, &["rev-parse", "--git-path", "HEAD"]) {
            watch.push(abs(head));
        }
        if let Some(branch) = git(&dir, &["symbolic-ref", "-q", "HEAD"]) {
            if let Some(p) = git(&dir, &["rev-parse", "--git-path", &branch]) {
                watch.push(abs(p));
            }
        }
        if let Some(p) = git(&dir, &["rev-parse", "--git-path", "packed-refs"]) {
            watch.push(abs(p));
        }
        for p in watch.iter().filter(|p| p.exists()) {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
    let full = match rev {
        Some(r) => format!("{version} (git {r})"),
        None => version,
    };
    println!("cargo:rustc-env=RVDOCK_VERSION={full}");
}
