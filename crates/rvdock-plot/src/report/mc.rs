//! `mc_report.html`: one campaign on one page.
//!
//! The statistics are [`rvdock::mc::summarize`] of the campaign's `runs.csv` (read with
//! [`rvdock::mc::read_campaign`]): `mc_summary.json` is that same pure function of the rows
//! and the campaign identity, so the page recomputes it, and says so if the file on disk
//! disagrees.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rvdock::mc::{read_campaign, summarize, CampaignDir, McSummary, Quantiles, Rate, RunStatus};
use rvdock::scenario::Scenario;

use super::svg::histogram;
use super::{f, figures, figures_html, page_html, td_ok, ReportError};
use crate::page::{self, escape};

fn pct(r: &Rate) -> String {
    format!(
        "{} of {} = {:.1} % (95 % Wilson {:.1} – {:.1} %)",
        r.k,
        r.n,
        100.0 * r.rate,
        100.0 * r.wilson95[0],
        100.0 * r.wilson95[1]
    )
}

fn q(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.4}"))
}

fn quantile_row(name: &str, unit: &str, q_: &Quantiles) -> String {
    format!(
        "<tr><th>{} ({})</th><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        escape(name),
        escape(unit),
        q_.n,
        q(q_.min),
        q(q_.p01),
        q(q_.p05),
        q(q_.p50),
        q(q_.p95),
        q(q_.p99),
        q(q_.max),
        q(q_.mean)
    )
}

/// The command that re-runs run `seed` of the campaign in `dir`.
fn rerun(dir: &Path, seed: u64) -> String {
    format!(
        "rvdock run --seed {seed} --dispersed {}",
        dir.join("scenario.toml").display()
    )
}

/// The campaign's page for the campaign read from `dir`.
pub fn mc_report_html(dir: &Path, campaign: &CampaignDir) -> Result<String, ReportError> {
    let meta = &campaign.meta;
    let sp = dir.join("scenario.toml");
    let sc =
        Scenario::from_toml_str(&campaign.scenario_toml, &sp).map_err(|e| ReportError::File {
            path: sp.clone(),
            reason: e.to_string(),
        })?;
    let r_cas = sc.controller.servicer_safety_distance_m;
    let records = &campaign.records;
    let s: McSummary = summarize(
        &meta.scenario,
        meta.seed,
        meta.runs_requested,
        meta.servicers,
        records,
    );
    let mut b = String::new();
    let _ = writeln!(
        b,
        "<header><h1>rvdock campaign report: {}</h1><p>seed {} · {} of {} runs{} · {} servicer(s) · {} obstacle(s) · rvdock {} · {} s wall on {} thread(s)</p></header>",
        escape(&s.scenario),
        s.seed,
        s.runs,
        s.runs_requested,
        meta.shard
            .map(|[k, m]| format!(" (shard {k} of {m})"))
            .unwrap_or_default(),
        meta.servicers,
        meta.obstacles,
        escape(&meta.rvdock_version),
        f(meta.wall_s, 1),
        meta.jobs
    );
    // The file on disk against the recomputation.
    let mp = dir.join("mc_summary.json");
    if let Ok(text) = std::fs::read_to_string(&mp) {
        let on_disk: Result<serde_json::Value, _> = serde_json::from_str(&text);
        let here = serde_json::to_value(&s).map_err(|e| ReportError::File {
            path: mp.clone(),
            reason: e.to_string(),
        })?;
        if on_disk.as_ref().ok() != Some(&here) {
            let _ = writeln!(
                b,
                "<p class=\"warn\">mc_summary.json differs from the statistics of runs.csv (it may come from another version or have been edited): this page shows runs.csv's.</p>"
            );
        }
    }

    b.push_str("<section><h2>Summary</h2><table class=\"kv\">\n");
    let row = |b: &mut String, k: &str, v: String| {
        let _ = writeln!(b, "<tr><th>{}</th>{v}</tr>", escape(k));
    };
    row(
        &mut b,
        "every servicer docked",
        td_ok(&pct(&s.success), s.success.k == s.success.n),
    );
    row(
        &mut b,
        "docked with no violation and no MPC failure",
        td_ok(
            &pct(&s.clean_success),
            s.clean_success.k == s.clean_success.n,
        ),
    );
    for (i, r) in s.servicer_success.iter().enumerate() {
        row(
            &mut b,
            &format!("servicer {} docked", i + 1),
            td_ok(&pct(r), r.k == r.n),
        );
    }
    row(
        &mut b,
        "runs with a keep-out violation (servicer, obstacle, target)",
        td_ok(
            &s.runs_with_collision.to_string(),
            s.runs_with_collision == 0,
        ),
    );
    let k = &s.runs_with_violation_by_kind;
    row(
        &mut b,
        "runs with any violation",
        td_ok(
            &format!(
                "{} (force {}, torque {}, velocity {}, angular velocity {}, target {}, servicer {}, obstacle {})",
                s.runs_with_violation,
                k.force,
                k.torque,
                k.velocity,
                k.angular_velocity,
                k.target,
                k.servicer,
                k.obstacle
            ),
            s.runs_with_violation == 0,
        ),
    );
    row(
        &mut b,
        "runs with an MPC failure",
        td_ok(
            &format!(
                "{} ({} failed solves)",
                s.runs_with_mpc_failure, s.mpc_failures
            ),
            s.runs_with_mpc_failure == 0,
        ),
    );
    row(
        &mut b,
        "runs that could not be drawn or simulated",
        td_ok(&s.runs_failed_to_run.to_string(), s.runs_failed_to_run == 0),
    );
    b.push_str("</table></section>\n");

    b.push_str("<section><h2>Distributions</h2><div class=\"scroll\"><table class=\"grid\">\n<tr><th>quantity</th><th>runs</th><th>min</th><th>p01</th><th>p05</th><th>p50</th><th>p95</th><th>p99</th><th>max</th><th>mean</th></tr>\n");
    b.push_str(&quantile_row("docking time", "s", &s.docking_time_s));
    b.push_str(&quantile_row(
        "min servicer separation",
        "m",
        &s.min_servicer_separation_m,
    ));
    b.push_str(&quantile_row(
        "min obstacle clearance",
        "m",
        &s.min_obstacle_clearance_m,
    ));
    b.push_str(&quantile_row(
        "min target clearance",
        "m",
        &s.min_target_clearance_m,
    ));
    b.push_str(&quantile_row("total Δv", "m/s", &s.delta_v_mps));
    b.push_str(&quantile_row("max |v_i|", "m/s", &s.max_abs_velocity_mps));
    b.push_str(&quantile_row(
        "max |ω_i|",
        "rad/s",
        &s.max_abs_angular_velocity_radps,
    ));
    b.push_str("</table></div>\n<div class=\"hists\">\n");
    let ok: Vec<_> = records
        .iter()
        .filter(|r| r.status == RunStatus::Ok)
        .collect();
    let docking: Vec<f64> = ok.iter().filter_map(|r| r.t_dock_s).collect();
    let sep: Vec<f64> = ok
        .iter()
        .filter_map(|r| r.min_servicer_separation_m)
        .collect();
    let margin: Vec<f64> = ok.iter().map(|r| r.min_safety_margin_m).collect();
    b.push_str(&histogram(
        "Docking time (runs where every servicer docked)",
        "t_dock (s)",
        &docking,
        None,
    ));
    b.push_str(&histogram(
        "Minimum servicer separation",
        "separation (m)",
        &sep,
        Some((r_cas, "r_CAS")),
    ));
    b.push_str(&histogram(
        "Minimum safety margin (separation − r_CAS, obstacle and target clearances)",
        "margin (m)",
        &margin,
        Some((0.0, "0")),
    ));
    b.push_str("</div></section>\n");

    // Worst cases and failures.
    b.push_str("<section><h2>Worst cases</h2>\n");
    match &s.worst_run {
        Some(w) => {
            let _ = writeln!(
                b,
                "<p>Worst run <b>{}</b> (seed {}): {}; smallest safety margin {} m.</p><pre class=\"cmd\">{}</pre>",
                w.run,
                w.seed,
                escape(&w.reason),
                f(w.min_safety_margin_m, 4),
                escape(&rerun(dir, w.seed))
            );
        }
        None => b.push_str("<p>No runs.</p>\n"),
    }
    let _ = writeln!(
        b,
        "<h3>Failures</h3><p class=\"note\">Every run that did not dock cleanly ({} listed{}), worst first: keep-out violation, then not docked, then other violations; within a class by the smallest safety margin.</p>",
        s.failed_runs.len(),
        if s.failed_runs.len() >= rvdock::mc::stats::MAX_LISTED {
            format!(", the first {}", rvdock::mc::stats::MAX_LISTED)
        } else {
            String::new()
        }
    );
    if s.failed_runs.is_empty() {
        b.push_str("<p class=\"ok\">None: every run docked cleanly.</p>\n");
    } else {
        b.push_str("<div class=\"scroll tall\"><table class=\"grid\">\n<tr><th>run</th><th>seed</th><th>why</th><th>margin (m)</th><th>re-run</th></tr>\n");
        for r in &s.failed_runs {
            let _ = writeln!(
                b,
                "<tr><td>{}</td><td>{}</td><td class=\"text\">{}</td>{}<td><code>{}</code></td></tr>",
                r.run,
                r.seed,
                escape(&r.reason),
                td_ok(&f(r.min_safety_margin_m, 4), r.min_safety_margin_m >= 0.0),
                escape(&rerun(dir, r.seed))
            );
        }
        b.push_str("</table></div>\n");
    }
    b.push_str("</section>\n");

    let figs = figures(
        dir,
        "mc_",
        &[
            "mc_servicer_success",
            "mc_docking_time",
            "mc_min_separation",
            "mc_distance_vs_time",
        ],
    )?;
    b.push_str(&figures_html(
        &figs,
        "No campaign figures: the campaign was made with --no-figures.",
    ));
    Ok(page_html(
        &format!("rvdock campaign report: {}", s.scenario),
        &b,
    ))
}

/// Write `dir/mc_report.html` for the campaign in `dir`; returns its path.
pub fn write_mc_report(dir: &Path) -> Result<PathBuf, ReportError> {
    let campaign = read_campaign(dir)?;
    let html = mc_report_html(dir, &campaign)?;
    let path = dir.join("mc_report.html");
    page::write_page(&path, &html)?;
    Ok(path)
}
