use base64::Engine as _;

use super::*;
use crate::viewer::tests::{short_paper, temp_dir};

/// Every `data:` URI of `<img>` elements in `html`, decoded: (media type, bytes).
fn images(html: &str) -> Vec<(String, Vec<u8>)> {
    html.match_indices("<img src=\"data:")
        .map(|(k, m)| {
            let rest = &html[k + m.len()..];
            let end = rest.find('"').unwrap();
            let (mime, b64) = rest[..end].split_once(";base64,").unwrap();
            (
                mime.to_owned(),
                base64::engine::general_purpose::STANDARD
                    .decode(b64)
                    .unwrap(),
            )
        })
        .collect()
}

#[test]
fn run_report_embeds_the_figures_svg_first_and_lists_every_servicer_and_pair() {
    let sc = short_paper(2.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let dir = temp_dir("report-run");
    rvdock::sim::write_run(&dir, &sc, &run).unwrap();
    let figs = dir.join("figures");
    std::fs::create_dir_all(&figs).unwrap();
    let svg = b"<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"4\" height=\"4\"/>";
    std::fs::write(figs.join("errors.svg"), svg).unwrap();
    std::fs::write(figs.join("errors.png"), b"not drawn: the SVG wins").unwrap();
    std::fs::write(figs.join("tracking_s1.png"), b"\x89PNG only").unwrap();
    std::fs::write(figs.join("notes.txt"), b"ignored").unwrap();
    let files = crate::read_run_dir(&dir).unwrap();
    let path = write_run_report(&dir, &files).unwrap();
    let html = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let imgs = images(&html);
    assert_eq!(imgs.len(), 2);
    assert_eq!(imgs[0], ("image/svg+xml".into(), svg.to_vec()));
    assert_eq!(imgs[1], ("image/png".into(), b"\x89PNG only".to_vec()));
    // One row per servicer, one per pair with a link into the viewer at its time.
    for s in &run.summary.servicers {
        assert!(html.contains(&format!("<tr><td>{}</td>", s.id)));
    }
    for p in &run.summary.servicer_pairs {
        assert!(html.contains(&format!("S{}–S{}", p.ids[0], p.ids[1])));
        assert!(html.contains(&format!("viewer.html#t={:.3}", p.t_s)));
    }
    assert!(html.contains("--force"));
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
}

#[test]
fn a_dispersed_run_is_re_run_by_its_seed() {
    let sc = short_paper(1.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let dir = temp_dir("report-seed");
    rvdock::sim::write_run(&dir, &sc, &run).unwrap();
    std::fs::write(
        dir.join("dispersion.json"),
        "{\"seed\": 12345678901234567890}",
    )
    .unwrap();
    let files = crate::read_run_dir(&dir).unwrap();
    let html = run_report_html(&dir, &files).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(html.contains("rvdock run --seed 12345678901234567890 --dispersed SCENARIO"));
    assert!(html.contains("No figures"));
}

#[test]
fn campaign_report_lists_every_failed_run_with_its_re_run_command() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-mc.toml");
    let mut file = rvdock::scenario::Scenario::from_file(&path).unwrap().file;
    file.sim.duration_s = 1.0; // nobody docks in 1 s: every run fails
    let sc = rvdock::scenario::Scenario::from_parsed(file, &path).unwrap();
    let records = rvdock::mc::run_campaign(&sc, 7, 0..3, 1, &|_| {}).unwrap();
    let meta = rvdock::mc::campaign_meta(&sc, 7, 3, None, 0..3);
    let dir = temp_dir("report-mc");
    let summary = rvdock::mc::write_campaign(&dir, &sc.to_toml(), &meta, &records).unwrap();
    let path = write_mc_report(&dir).unwrap();
    let html = std::fs::read_to_string(&path).unwrap();
    assert_eq!(summary.failed_runs.len(), 3);
    for r in &summary.failed_runs {
        assert!(html.contains(&format!(
            "rvdock run --seed {} --dispersed {}",
            r.seed,
            dir.join("scenario.toml").display()
        )));
    }
    assert!(html.contains("0 of 3 = 0.0 %"));
    assert!(!html.contains("mc_summary.json differs"));
    // Three histograms, each bar a title with its count; the counts add up to the runs.
    assert_eq!(html.matches("<figure class=\"hist\">").count(), 3);
    // An edited summary is flagged.
    std::fs::write(dir.join("mc_summary.json"), "{}").unwrap();
    let html = mc_report_html(&dir, &rvdock::mc::read_campaign(&dir).unwrap()).unwrap();
    assert!(html.contains("mc_summary.json differs"));
    std::fs::remove_dir_all(&dir).unwrap();
}
