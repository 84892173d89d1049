//! The pages and the CCSDS messages through the command: `rvdock run` writes viewer.html and
//! report.html, `rvdock view` rewrites them, `rvdock run --ccsds` and `rvdock export ccsds`
//! write OEM/AEM files that `rvdock_ccsds`'s reader reads back and that agree with
//! trajectory.csv, and `rvdock mc` writes mc_report.html.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nalgebra::Vector3;
use rvdock::runfile::RunFiles;
use rvdock::time::UtcEpoch;
use rvdock_ccsds::{Aem, Oem};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rvdock"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-pages-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario cut to `duration_s`, with `[orbit]` lines added, in `dir/short.toml`.
fn short(dir: &Path, duration_s: f64, orbit: &str) -> PathBuf {
    let text = rvdock::scenario::PAPER_TOML
        .replace("duration_s = 40.0", &format!("duration_s = {duration_s}"))
        .replace("[orbit]", &format!("[orbit]\n{orbit}"));
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn ok(o: Output) -> (String, String) {
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(o.status.success(), "stdout:\n{out}\nstderr:\n{err}");
    (out, err)
}

/// The JSON the viewer page embeds.
fn viewer_json(path: &Path) -> serde_json::Value {
    let html = std::fs::read_to_string(path).unwrap();
    let open = "<script type=\"application/json\" id=\"rvdock-data\">";
    let a = html.find(open).expect("the data element") + open.len();
    let b = a + html[a..].find("</script>").unwrap();
    serde_json::from_str(&html[a..b]).unwrap()
}

#[test]
fn run_writes_the_pages_and_view_rewrites_them() {
    let dir = tmp("view");
    let sc = short(&dir, 1.0, "");
    let out = dir.join("run");
    let (stdout, _) = ok(bin()
        .args(["run", "--no-figures", "--out"])
        .arg(&out)
        .arg(&sc)
        .output()
        .unwrap());
    assert!(stdout.contains("pages: viewer.html ("), "{stdout}");
    let files = RunFiles::read(&out).unwrap();
    let data = viewer_json(&out.join("viewer.html"));
    assert_eq!(data["format"], "rvdock-viewer/1");
    assert_eq!(data["t_s"].as_array().unwrap().len(), files.target.len());
    let servicers = data["servicers"].as_array().unwrap();
    assert_eq!(servicers.len(), 3);
    // The first frame's positions are trajectory.csv's (7 significant digits).
    for (i, s) in servicers.iter().enumerate() {
        let row = files.trajectory.iter().find(|r| r.id == i + 1).unwrap();
        let p = &s["position_m"][0];
        for (k, want) in [row.x_m, row.y_m, row.z_m].into_iter().enumerate() {
            let got = p[k].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("rvdock run report: paper") && report.contains("viewer.html"));
    assert!(
        report.contains("No figures"),
        "--no-figures: a report without figures"
    );

    // `rvdock view` writes them again and prints their paths; --quiet prints nothing.
    std::fs::remove_file(out.join("viewer.html")).unwrap();
    std::fs::remove_file(out.join("report.html")).unwrap();
    let (stdout, _) = ok(bin().arg("view").arg(&out).output().unwrap());
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    for (line, name) in lines.iter().zip(["viewer.html", "report.html"]) {
        let path = out.join(name);
        assert!(
            line.starts_with(&format!("wrote {}", path.display())),
            "{line}"
        );
        assert!(path.is_file());
    }
    // From the files rather than memory: the same frames and events (the numbers agree to
    // the files' ten digits, the page's seven).
    let again = viewer_json(&out.join("viewer.html"));
    for key in ["format", "t_s", "labels", "events", "obstacles", "keep_out"] {
        assert_eq!(again[key], data[key], "{key}");
    }
    let (stdout, stderr) = ok(bin().arg("--quiet").arg("view").arg(&out).output().unwrap());
    assert!(stdout.is_empty() && stderr.is_empty(), "{stdout}{stderr}");

    // A directory that holds no run is an error naming the file.
    let e = bin().arg("view").arg(&dir).output().unwrap();
    assert_eq!(e.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&e.stderr);
    assert!(stderr.contains("scenario.toml"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each OEM of `dir`, read by `rvdock_ccsds`.
fn oem(dir: &Path, name: &str) -> Oem {
    Oem::from_kvn(&std::fs::read_to_string(dir.join(name)).unwrap())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn run_ccsds_writes_messages_that_read_back_and_agree_with_the_trajectory() {
    let dir = tmp("ccsds");
    let sc = short(&dir, 2.0, "epoch = \"2016-12-31T23:59:59Z\"");
    let out = dir.join("run");
    let (stdout, _) = ok(bin()
        .args(["run", "--no-figures", "--ccsds", "--out"])
        .arg(&out)
        .arg(&sc)
        .output()
        .unwrap());
    assert!(
        stdout.contains("ccsds: 8 messages in") && stdout.contains("2016-12-31T23:59:59Z"),
        "{stdout}"
    );
    let files = RunFiles::read(&out).unwrap();
    let msgs = out.join("ccsds");
    let epoch = UtcEpoch::parse("2016-12-31T23:59:59Z").unwrap();
    let target = oem(&msgs, "target.oem").segments.remove(0);
    assert_eq!(target.metadata.ref_frame, "EME2000");
    assert_eq!(target.states.len(), files.target.len());
    // Over the leap second: t = 1 s is 23:59:60, t = 2 s is the next day's 00:00:00.
    assert_eq!(target.states[10].epoch.to_string(), "2016-12-31T23:59:60Z");
    assert_eq!(target.states[20].epoch.to_string(), "2017-01-01T00:00:00Z");
    for (s, row) in target.states.iter().zip(&files.target) {
        assert!((s.epoch.seconds_since(&epoch) - row.t_s).abs() < 1e-9);
        let (r, v) = row.eci_state().unwrap();
        assert!((s.position_m - r).amax() < 1e-3 && (s.velocity_mps - v).amax() < 1e-6);
    }
    for id in 1..=3 {
        let states = oem(&msgs, &format!("servicer_{id}.oem"))
            .segments
            .remove(0)
            .states;
        let rows: Vec<_> = files.trajectory.iter().filter(|r| r.id == id).collect();
        assert_eq!(states.len(), rows.len());
        // Back to LVLH: R_OI (r_I − r_T) is trajectory.csv's r, to 1 mm.
        for ((s, t), row) in states.iter().zip(&target.states).zip(rows) {
            let k = files.target.iter().position(|x| x.t_s == row.t_s).unwrap();
            let r_oi = files.target[k].r_oi().unwrap();
            let lvlh: Vector3<f64> = r_oi * (s.position_m - t.position_m);
            assert!(
                (lvlh - row.position_m()).amax() < 1e-3,
                "servicer {id} at {}: {lvlh} vs {}",
                row.t_s,
                row.position_m()
            );
        }
        let aem = Aem::from_kvn(
            &std::fs::read_to_string(msgs.join(format!("servicer_{id}.aem"))).unwrap(),
        )
        .unwrap();
        assert_eq!(aem.segments[0].states.len(), rows_len(&files, id));
        assert!(!msgs.join(format!("servicer_{id}_lvlh.oem")).exists());
    }

    // `--force` without `--ccsds` removes the earlier messages with the rest of the run.
    ok(bin()
        .args(["run", "--no-figures", "--force", "--out"])
        .arg(&out)
        .arg(&sc)
        .output()
        .unwrap());
    assert!(!msgs.exists(), "ccsds/ of the earlier run is removed");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn rows_len(files: &RunFiles, id: usize) -> usize {
    files.trajectory.iter().filter(|r| r.id == id).count()
}

#[test]
fn export_ccsds_writes_reproducible_relative_messages() {
    let dir = tmp("export");
    let sc = short(&dir, 0.5, "");
    let out = dir.join("run");
    ok(bin()
        .args(["run", "--no-figures", "--out"])
        .arg(&out)
        .arg(&sc)
        .output()
        .unwrap());
    let export = |to: &Path, relative: bool| {
        let mut c = bin();
        c.args(["export", "ccsds"]).arg(&out).arg("--out").arg(to);
        c.args(["--creation-date", "2026-01-02T03:04:05Z"]);
        if relative {
            c.arg("--relative");
        }
        ok(c.output().unwrap()).0
    };
    let (a, b) = (dir.join("a"), dir.join("b"));
    let stdout = export(&a, true);
    assert!(stdout.starts_with("ccsds: 11 messages in"), "{stdout}");
    assert_eq!(stdout.lines().count(), 12, "{stdout}");
    export(&b, true);
    let files = RunFiles::read(&out).unwrap();
    for name in std::fs::read_dir(&a).unwrap() {
        let name = name.unwrap().file_name();
        let text = std::fs::read_to_string(a.join(&name)).unwrap();
        assert_eq!(
            text,
            std::fs::read_to_string(b.join(&name)).unwrap(),
            "{name:?}"
        );
        assert!(text.contains("CREATION_DATE        = 2026-01-02T03:04:05.000000000"));
    }
    for id in 1..=3 {
        let rel = oem(&a, &format!("servicer_{id}_lvlh.oem"))
            .segments
            .remove(0);
        assert_eq!(rel.metadata.ref_frame, "RSW_ROTATING");
        let rows = files.trajectory.iter().filter(|r| r.id == id);
        for (s, row) in rel.states.iter().zip(rows) {
            assert!((s.position_m - row.position_m()).amax() < 1e-3);
        }
    }
    // Again without --relative: the relative messages of the earlier export go.
    export(&a, false);
    assert!(!a.join("servicer_1_lvlh.oem").exists() && a.join("servicer_1.oem").exists());

    // A directory of other files is refused; a bad date names the option.
    std::fs::write(dir.join("c.txt"), "mine").unwrap();
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let o = bin()
        .args(["export", "ccsds"])
        .arg(&out)
        .arg("--out")
        .arg(&foreign)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds no rvdock output"));
    let o = bin()
        .args(["export", "ccsds", "--creation-date", "2026-13-01T00:00:00Z"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2)
            && stderr.contains("--creation-date")
            && stderr.contains("month 13"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_campaign_and_its_merge_write_the_campaign_page() {
    let dir = tmp("mc");
    let sc = short(&dir, 0.5, "");
    let out = dir.join("mc");
    let (stdout, _) = ok(bin()
        .args(["mc", "--runs", "2", "--jobs", "1", "--no-figures", "--out"])
        .arg(&out)
        .arg(&sc)
        .output()
        .unwrap());
    assert!(
        stdout.contains("page: ") && stdout.contains("mc_report.html"),
        "{stdout}"
    );
    let page = std::fs::read_to_string(out.join("mc_report.html")).unwrap();
    assert!(
        page.contains("rvdock campaign report"),
        "{}",
        &page[..200.min(page.len())]
    );
    let merged = dir.join("merged");
    ok(bin()
        .args(["mc", "merge", "--no-figures", "--out"])
        .arg(&merged)
        .arg(&out)
        .output()
        .unwrap());
    assert!(merged.join("mc_report.html").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}
