//! `report.html` of a run and `mc_report.html` of a campaign: one self-contained page each,
//! with no external resource, that a reviewer can mail.
//!
//! A run's page ([`write_run_report`]) holds the summary tables of `summary.json` (overall,
//! per servicer, per pair, the fault events), the worst cases with the time to look at them in
//! `viewer.html` (`viewer.html#t=SECONDS`, when the viewer sits beside the report), the command
//! that re-runs the run, and every figure of `figures/` (SVG, or PNG where a figure has no
//! SVG), embedded as `data:` URIs.
//!
//! A campaign's page ([`write_mc_report`], module [`mc`]) holds the campaign statistics, the
//! quantile table, histograms of the docking time, the minimum separation and the minimum
//! safety margin (drawn here as SVG), the failure table with each run's re-run command
//! (`rvdock run --seed SEED --dispersed SCENARIO`), and the campaign figures
//! (`figures/mc_*.png`).

pub mod mc;
mod svg;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::page::{self, escape};
use crate::rundir::{RunDirError, RunView};

pub use mc::{mc_report_html, write_mc_report};

const STYLE: &str = include_str!("../../assets/report/report.css");

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The run could not be read.
    #[error(transparent)]
    Run(#[from] RunDirError),
    /// The campaign could not be read.
    #[error(transparent)]
    Campaign(#[from] rvdock::mc::CampaignIoError),
    /// A file (a figure, `mc_summary.json`, the scenario) could not be read or is not valid.
    #[error("{}: {reason}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The page could not be written.
    #[error(transparent)]
    Write(#[from] page::PageWriteError),
}

/// An embedded figure.
pub(crate) struct Figure {
    /// File name in `figures/`.
    pub name: String,
    /// `data:` URI.
    pub uri: String,
}

/// The figures of `dir/figures` whose names start with `prefix`: each stem once, as SVG when
/// there is one, else PNG; ordered by `order` (stems listed first, in that order), then by name.
/// No `figures/` directory gives none.
pub(crate) fn figures(
    dir: &Path,
    prefix: &str,
    order: &[&str],
) -> Result<Vec<Figure>, ReportError> {
    let fig_dir = dir.join("figures");
    let entries = match std::fs::read_dir(&fig_dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => {
            return Err(ReportError::File {
                path: fig_dir,
                reason: e.to_string(),
            })
        }
    };
    let mut stems: std::collections::BTreeMap<String, (Option<PathBuf>, Option<PathBuf>)> =
        Default::default();
    for e in entries.flatten() {
        let path = e.path();
        let (Some(stem), Some(ext)) = (
            path.file_stem().and_then(|s| s.to_str()),
            path.extension().and_then(|s| s.to_str()),
        ) else {
            continue;
        };
        if !stem.starts_with(prefix) || stem.starts_with('.') {
            continue;
        }
        let slot = stems.entry(stem.to_owned()).or_default();
        match ext {
            "svg" => slot.0 = Some(path),
            "png" => slot.1 = Some(path),
            _ => {}
        }
    }
    let rank = |stem: &str| {
        order
            .iter()
            .position(|o| stem.starts_with(o))
            .unwrap_or(order.len())
    };
    let mut keys: Vec<String> = stems.keys().cloned().collect();
    keys.sort_by(|a, b| rank(a).cmp(&rank(b)).then(a.cmp(b)));
    let mut out = Vec::new();
    for stem in keys {
        let (svg, png) = &stems[&stem];
        let (path, mime) = match (svg, png) {
            (Some(p), _) => (p, "image/svg+xml"),
            (None, Some(p)) => (p, "image/png"),
            (None, None) => continue,
        };
        let bytes = std::fs::read(path).map_err(|e| ReportError::File {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        out.push(Figure {
            name: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            uri: page::data_uri(mime, &bytes),
        });
    }
    Ok(out)
}

/// The figure section of a page.
pub(crate) fn figures_html(figs: &[Figure], missing: &str) -> String {
    let mut s = String::from("<section id=\"figures\"><h2>Figures</h2>\n");
    if figs.is_empty() {
        let _ = writeln!(s, "<p class=\"note\">{}</p>", escape(missing));
    }
    for f in figs {
        let _ = writeln!(
            s,
            "<figure><img src=\"{}\" alt=\"{}\" loading=\"eager\"><figcaption>figures/{}</figcaption></figure>",
            f.uri,
            escape(&f.name),
            escape(&f.name)
        );
    }
    s.push_str("</section>\n");
    s
}

/// A complete page around `body`.
pub(crate) fn page_html(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<meta name=\"generator\" content=\"rvdock-plot report\">\n<title>{}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(title)
    )
}

/// A number with `d` decimals, `—` when not finite.
pub(crate) fn f(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "—".into()
    }
}

/// An optional time, `never` when absent.
pub(crate) fn ft(v: Option<f64>) -> String {
    v.map_or_else(|| "never".into(), |t| format!("{t:.1} s"))
}

/// A `<td>` whose class says whether the value is within its limit.
pub(crate) fn td_ok(text: &str, ok: bool) -> String {
    format!(
        "<td class=\"{}\">{}</td>",
        if ok { "ok" } else { "bad" },
        escape(text)
    )
}

/// A link into the viewer beside the report at time `t`.
fn at(t: f64) -> String {
    if t.is_finite() {
        format!("<a href=\"viewer.html#t={t:.3}\">t = {t:.2} s</a>")
    } else {
        "—".into()
    }
}

/// The run's page (see the module docs). `dir` is where the run's files and figures are.
pub fn run_report_html(dir: &Path, run: &RunView) -> Result<String, ReportError> {
    let sc = &run.scenario;
    let s = &run.summary;
    let c = &sc.controller;
    let r_cas = c.servicer_safety_distance_m;
    let mut b = String::new();
    let _ = writeln!(
        b,
        "<header><h1>rvdock run report: {}</h1><p>{} truth · {} servicer(s) · {} obstacle(s) · {} s at Δt = {} s · <span class=\"{}\">{}</span></p></header>",
        escape(&s.scenario),
        escape(&s.truth),
        s.servicers.len(),
        sc.obstacles.len(),
        sc.sim.duration_s,
        sc.sim.mpc_dt_s,
        if s.docked_all { "ok" } else { "bad" },
        if s.docked_all { "every servicer docked" } else { "not every servicer docked" }
    );

    // Re-run.
    let dispersion = dir.join("dispersion.json");
    let rerun = match std::fs::read_to_string(&dispersion)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("seed").and_then(|s| s.as_u64()))
    {
        Some(seed) => format!(
            "rvdock run --seed {seed} --dispersed SCENARIO   # SCENARIO: the campaign's scenario file (its [dispersion])"
        ),
        None => format!(
            "rvdock run {}/scenario.toml --out {} --force",
            dir.display(),
            dir.display()
        ),
    };
    let _ = writeln!(
        b,
        "<section><h2>Re-run</h2><pre class=\"cmd\">{}</pre><p class=\"note\">Interactive replay: <a href=\"viewer.html\">viewer.html</a> (beside this page).</p></section>",
        escape(&rerun)
    );

    // Overall.
    b.push_str("<section><h2>Summary</h2><table class=\"kv\">\n");
    let row = |b: &mut String, k: &str, v: String| {
        let _ = writeln!(b, "<tr><th>{}</th>{v}</tr>", escape(k));
    };
    row(
        &mut b,
        "every servicer docked",
        td_ok(&s.docked_all.to_string(), s.docked_all),
    );
    if let Some(d) = s.min_servicer_separation_m {
        row(
            &mut b,
            "minimum servicer separation",
            td_ok(
                &format!("{} m (r_CAS = {r_cas} m)", f(d, 4)),
                d >= r_cas * (1.0 - 1e-6),
            ),
        );
    }
    for (o, d) in s.min_obstacle_clearance_m.iter().enumerate() {
        row(
            &mut b,
            &format!("obstacle {} clearance", o + 1),
            td_ok(&format!("{} m", f(*d, 4)), *d >= 0.0),
        );
    }
    row(
        &mut b,
        "target clearance ‖r‖ − r_hold",
        td_ok(
            &format!("{} m", f(s.min_target_clearance_m, 4)),
            s.min_target_clearance_m >= 0.0,
        ),
    );
    let v = &s.violations;
    let named: Vec<String> = v
        .named()
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(k, n)| format!("{k} {n}"))
        .collect();
    row(
        &mut b,
        "violations (samples)",
        td_ok(
            &if named.is_empty() {
                "none".into()
            } else {
                named.join(", ")
            },
            v.total() == 0,
        ),
    );
    row(
        &mut b,
        "saturated integrator steps",
        format!("<td>{}</td>", s.saturated_steps),
    );
    let m = &s.mpc;
    row(
        &mut b,
        "MPC",
        format!(
            "<td>{} solves ({}), {} failures ({} to the shifted plan, {} to zero), {} rescued by the reference solver; solve median {} µs, p99 {} µs, max {} µs; median {} iterations; {} soft-slack events, max slack {}</td>",
            m.solves,
            escape(&m.solver),
            m.failures,
            m.fallback_shifted,
            m.fallback_zero,
            m.reference_solves,
            f(m.solve_us_median, 1),
            f(m.solve_us_p99, 1),
            f(m.solve_us_max, 1),
            f(m.iterations_median, 0),
            m.soft_slack_events,
            if m.max_slack.is_finite() { format!("{:.2e}", m.max_slack) } else { "—".into() }
        ),
    );
    row(
        &mut b,
        "wall time",
        format!("<td>{} s</td>", f(s.wall_s, 3)),
    );
    b.push_str("</table></section>\n");

    // Per servicer.
    let tol = &sc.success;
    b.push_str("<section><h2>Servicers</h2><div class=\"scroll\"><table class=\"grid\">\n<tr><th>id</th><th>docked</th><th>t_dock</th><th>t ‖Δr‖</th><th>t ‖Δṙ‖</th><th>t ‖Δφ‖</th><th>t ‖Δω‖</th><th>final ‖Δr‖ (m)</th><th>final ‖Δṙ‖ (m/s)</th><th>final ‖Δφ‖ (rad)</th><th>final ‖Δω‖ (rad/s)</th><th>Δv (m/s)</th><th>max |f_i| (N)</th><th>max |τ_i| (N m)</th><th>max |v_i| (m/s)</th><th>max |ω_i| (rad/s)</th><th>violations</th></tr>\n");
    for (i, v) in s.servicers.iter().enumerate() {
        let cfg = sc.servicers.get(i);
        let f_max = cfg.map_or(f64::INFINITY, |c| c.max_force_n);
        let t_max = cfg.map_or(f64::INFINITY, |c| c.max_torque_nm);
        let lim = |x: f64, l: f64| x <= l * (1.0 + 1e-6);
        let _ = writeln!(
            b,
            "<tr><td>{}</td>{}<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{}{}{}{}<td>{}</td>{}{}{}{}{}</tr>",
            v.id,
            td_ok(&v.docked.to_string(), v.docked),
            ft(v.t_dock_s()),
            ft(v.t_pos_conv_s),
            ft(v.t_vel_conv_s),
            ft(v.t_att_conv_s),
            ft(v.t_angvel_conv_s),
            td_ok(&format!("{:.2e}", v.final_pos_err_m), v.final_pos_err_m <= tol.position_tol_m),
            td_ok(&format!("{:.2e}", v.final_vel_err_mps), v.final_vel_err_mps <= tol.velocity_tol_mps),
            td_ok(&format!("{:.2e}", v.final_att_err_rad), v.final_att_err_rad <= tol.attitude_tol_rad),
            td_ok(
                &format!("{:.2e}", v.final_angvel_err_radps),
                v.final_angvel_err_radps <= tol.angular_velocity_tol_radps
            ),
            f(v.delta_v_mps, 3),
            td_ok(&f(v.max_abs_force_n, 2), lim(v.max_abs_force_n, f_max)),
            td_ok(&f(v.max_abs_torque_nm, 2), lim(v.max_abs_torque_nm, t_max)),
            td_ok(&f(v.max_abs_velocity_mps, 4), lim(v.max_abs_velocity_mps, c.max_velocity_mps)),
            td_ok(
                &f(v.max_abs_angular_velocity_radps, 4),
                lim(v.max_abs_angular_velocity_radps, c.max_angular_velocity_radps)
            ),
            td_ok(&v.violations.total().to_string(), v.violations.total() == 0),
        );
    }
    b.push_str("</table></div>\n");
    let _ = writeln!(
        b,
        "<p class=\"note\">Tolerances: ‖Δr‖ ≤ {} m, ‖Δṙ‖ ≤ {} m/s, ‖Δφ‖ ≤ {:.4} rad, ‖Δω‖ ≤ {} rad/s; limits f_max, τ_max per servicer, v_max = {} m/s, ω_max = {} rad/s per axis. t_dock is the latest of the four convergence times.</p></section>",
        tol.position_tol_m,
        tol.velocity_tol_mps,
        tol.attitude_tol_rad,
        tol.angular_velocity_tol_radps,
        c.max_velocity_mps,
        c.max_angular_velocity_radps
    );

    // Pairs.
    if !s.servicer_pairs.is_empty() {
        b.push_str("<section><h2>Closest approaches</h2><table class=\"grid\">\n<tr><th>pair</th><th>min separation (m)</th><th>margin to r_CAS (m)</th><th>when</th><th>steps closer than r_CAS</th></tr>\n");
        for p in &s.servicer_pairs {
            let _ = writeln!(
                b,
                "<tr><td>S{}–S{}</td><td>{}</td>{}<td>{}</td>{}</tr>",
                p.ids[0],
                p.ids[1],
                f(p.min_separation_m, 4),
                td_ok(
                    &f(p.min_separation_m - r_cas, 4),
                    p.min_separation_m >= r_cas * (1.0 - 1e-6)
                ),
                at(p.t_s),
                td_ok(&p.violations.to_string(), p.violations == 0)
            );
        }
        b.push_str("</table></section>\n");
    }

    // Worst cases: the smallest margins and the slowest servicer.
    b.push_str("<section><h2>Worst cases</h2><table class=\"grid\">\n<tr><th>what</th><th>value</th><th>where to look</th></tr>\n");
    if let Some(p) = s
        .servicer_pairs
        .iter()
        .min_by(|a, b| a.min_separation_m.total_cmp(&b.min_separation_m))
    {
        let _ = writeln!(
            b,
            "<tr><td>smallest separation margin, S{}–S{}</td>{}<td>{}</td></tr>",
            p.ids[0],
            p.ids[1],
            td_ok(
                &format!("{} m", f(p.min_separation_m - r_cas, 4)),
                p.min_separation_m >= r_cas
            ),
            at(p.t_s)
        );
    }
    if let Some((o, d)) = s
        .min_obstacle_clearance_m
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
    {
        let _ = writeln!(
            b,
            "<tr><td>smallest obstacle clearance, obstacle {}</td>{}<td>figures/view3d, figures/separations</td></tr>",
            o + 1,
            td_ok(&format!("{} m", f(*d, 4)), *d >= 0.0)
        );
    }
    let _ = writeln!(
        b,
        "<tr><td>smallest target clearance</td>{}<td>figures/inputs_s*</td></tr>",
        td_ok(
            &format!("{} m", f(s.min_target_clearance_m, 4)),
            s.min_target_clearance_m >= 0.0
        )
    );
    if let Some(v) = s.servicers.iter().max_by(|a, b| {
        let key = |v: &crate::rundir::ServicerFigures| v.t_dock_s().unwrap_or(f64::INFINITY);
        key(a).total_cmp(&key(b))
    }) {
        let _ = writeln!(
            b,
            "<tr><td>last to dock, servicer {}</td>{}<td>{}</td></tr>",
            v.id,
            td_ok(&ft(v.t_dock_s()), v.docked),
            v.t_dock_s().map_or_else(|| at(sc.sim.duration_s), at)
        );
    }
    b.push_str("</table></section>\n");

    // Faults.
    let fa = &s.faults;
    if fa.injected || !fa.events.is_empty() {
        let _ = writeln!(
            b,
            "<section><h2>Faults</h2><p>{} events{}; actuator-clipped steps {}, non-finite commands blocked {}, neighbour drift detections {}.</p>",
            fa.events.len(),
            if fa.events_dropped > 0 {
                format!(" (and {} more, counted only)", fa.events_dropped)
            } else {
                String::new()
            },
            fa.actuator_clipped_steps,
            fa.nonfinite_commands_blocked,
            fa.drift_detections
        );
        const MAX_ROWS: usize = 200;
        b.push_str("<div class=\"scroll\"><table class=\"grid\">\n<tr><th>t</th><th>servicer</th><th>event</th><th>detail</th></tr>\n");
        for e in fa.events.iter().take(MAX_ROWS) {
            let _ = writeln!(
                b,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"text\">{}</td></tr>",
                at(e.t_s),
                if e.servicer == 0 {
                    "all".into()
                } else {
                    e.servicer.to_string()
                },
                escape(&e.kind),
                escape(&e.detail)
            );
        }
        b.push_str("</table></div>\n");
        if fa.events.len() > MAX_ROWS {
            let _ = writeln!(
                b,
                "<p class=\"note\">The first {MAX_ROWS} of {} events; summary.json has them all.</p>",
                fa.events.len()
            );
        }
        b.push_str("</section>\n");
    }

    let figs = figures(
        dir,
        "",
        &[
            "errors",
            "separations",
            "view3d",
            "tracking_s",
            "inputs_s",
            "estimation_s",
        ],
    )?;
    b.push_str(&figures_html(
        &figs,
        "No figures: the run was made with --no-figures (rvdock plot DIR draws them, then rvdock view DIR rewrites this page).",
    ));
    Ok(page_html(&format!("rvdock run report: {}", s.scenario), &b))
}

/// Write `dir/report.html` for `run`, whose figures are in `dir/figures`; returns its path.
pub fn write_run_report(dir: &Path, run: &RunView) -> Result<PathBuf, ReportError> {
    let html = run_report_html(dir, run)?;
    let path = dir.join("report.html");
    page::write_page(&path, &html)?;
    Ok(path)
}

#[cfg(test)]
mod tests;
