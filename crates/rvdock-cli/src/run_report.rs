//! The console report of `rvdock run`: a per-servicer table and the run's safety figures, in
//! the units a GNC engineer reads them (s, m/s, N, N m, rad/s; clearances in mm).

use std::path::Path;

use rvdock::scenario::Scenario;
use rvdock::sim::Summary;

use crate::console::{count, duration, fixed, mm, num, opt, sig, Align, Table, NONE};

/// Which servicers docked, as a phrase.
fn docked_phrase(s: &Summary) -> String {
    let ids = |docked: bool| -> Vec<String> {
        s.servicers
            .iter()
            .filter(|v| v.docked == docked)
            .map(|v| v.id.to_string())
            .collect()
    };
    let (yes, no) = (ids(true), ids(false));
    if no.is_empty() {
        "every servicer docked".to_owned()
    } else if yes.is_empty() {
        "no servicer docked".to_owned()
    } else {
        format!(
            "servicer{} {} docked, {} did not",
            if yes.len() > 1 { "s" } else { "" },
            yes.join(", "),
            no.join(", ")
        )
    }
}

/// The whole report of a finished run written to `dir`.
pub fn run_report(sc: &Scenario, s: &Summary, dir: &Path) -> String {
    let mut out = format!(
        "{}: {} ({} truth, {} simulated in {} wall)\n\n",
        s.scenario,
        docked_phrase(s),
        s.truth,
        duration(sc.sim.duration_s),
        duration(s.wall_s)
    );
    let mut t = Table::new()
        .column("servicer", "", Align::Left)
        .column("docked", "", Align::Left)
        .column("t_pos", "s", Align::Right)
        .column("t_vel", "s", Align::Right)
        .column("t_att", "s", Align::Right)
        .column("t_rate", "s", Align::Right)
        .column("Δv", "m/s", Align::Right)
        .column("max |f|", "N", Align::Right)
        .column("max |τ|", "N m", Align::Right)
        .column("max |v|", "m/s", Align::Right)
        .column("max |ω|", "rad/s", Align::Right);
    for v in &s.servicers {
        t.row(vec![
            v.id.to_string(),
            if v.docked { "yes" } else { "no" }.to_owned(),
            opt(v.t_pos_conv_s, 1),
            opt(v.t_vel_conv_s, 1),
            opt(v.t_att_conv_s, 1),
            opt(v.t_angvel_conv_s, 1),
            fixed(v.delta_v_mps, 3),
            fixed(v.max_abs_force_n, 1),
            fixed(v.max_abs_torque_nm, 1),
            fixed(v.max_abs_velocity_mps, 3),
            fixed(v.max_abs_angular_velocity_radps, 3),
        ]);
    }
    out.push_str(&t.render("  "));
    let tol = &sc.success;
    out.push_str(&format!(
        "  t_pos … t_rate: when each error enters its tolerance for good ({} cm, {} cm/s, {}°, {} rad/s);\n  max |f| … max |ω|: largest component (body force and torque, LVLH velocity, body rate)\n\n",
        num(100.0 * tol.position_tol_m, 3),
        num(100.0 * tol.velocity_tol_mps, 3),
        num(tol.attitude_tol_rad.to_degrees(), 3),
        num(tol.angular_velocity_tol_radps, 3),
    ));

    let mut facts = Table::new()
        .column("", "", Align::Left)
        .column("", "", Align::Left)
        .headless();
    let r_cas = sc.controller.servicer_safety_distance_m;
    let closest = s
        .servicer_pairs
        .iter()
        .min_by(|a, b| a.min_separation_m.total_cmp(&b.min_separation_m));
    facts.row(vec![
        "closest servicers".into(),
        match (s.min_servicer_separation_m, closest) {
            (Some(d), Some(p)) => format!(
                "{} m (servicers {} and {} at {} s; r_CAS = {} m)",
                fixed(d, 3),
                p.ids[0],
                p.ids[1],
                fixed(p.t_s, 1),
                num(r_cas, 3)
            ),
            (Some(d), None) => format!("{} m (r_CAS = {} m)", fixed(d, 3), num(r_cas, 3)),
            _ => format!("{NONE} (one servicer)"),
        },
    ]);
    if !s.min_obstacle_clearance_m.is_empty() {
        let c: Vec<String> = s
            .min_obstacle_clearance_m
            .iter()
            .map(|&c| format!("{} mm", mm(c)))
            .collect();
        facts.row(vec![
            "obstacle clearance".into(),
            format!("{} (per obstacle; negative: inside)", c.join(", ")),
        ]);
    }
    facts.row(vec![
        "target clearance".into(),
        format!(
            "{} mm (‖r‖ − r_hold, smallest over servicers and time)",
            mm(s.min_target_clearance_m)
        ),
    ]);
    facts.row(vec!["violations".into(), s.violations.phrase()]);
    let m = &s.mpc;
    facts.row(vec![
        "MPC".into(),
        format!(
            "{}, {} ({}); QP solve median {} µs, p99 {} µs; largest slack {}",
            count(m.solves, "solve", "solves"),
            count(m.failures, "failure", "failures"),
            m.solver,
            sig(m.solve_us_median, 3),
            sig(m.solve_us_p99, 3),
            num(m.max_slack, 3)
        ),
    ]);
    let f = &s.faults;
    if f.injected {
        let mut parts = vec![count(
            f.events.len() as u64 + f.events_dropped,
            "event",
            "events",
        )];
        if f.messages.sent > 0 {
            parts.push(format!(
                "{} of {} messages lost, oldest neighbour state used {} s",
                f.messages.lost,
                f.messages.sent,
                fixed(f.messages.max_age_used_s, 1)
            ));
        }
        for (n, what) in [
            (f.nav.dead_reckoned_steps, "steps dead-reckoned"),
            (f.nav.rejected_steps, "measurements rejected"),
            (f.nav.lost_steps, "steps without navigation"),
            (f.actuator_clipped_steps, "actuator-clipped steps"),
            (f.nonfinite_commands_blocked, "non-finite commands blocked"),
            (f.drift_detections, "drift detections"),
        ] {
            if n > 0 {
                parts.push(format!("{n} {what}"));
            }
        }
        for (i, t) in f.control_stopped_at_s.iter().enumerate() {
            if let Some(t) = t {
                parts.push(format!("servicer {} stopped at {} s", i + 1, fixed(*t, 1)));
            }
        }
        facts.row(vec!["faults".into(), parts.join("; ")]);
    }
    out.push_str(&facts.render("  "));
    out.push_str(&format!(
        "\nwrote {}: summary.json, trajectory.csv, target.csv, scenario.toml\n",
        dir.display()
    ));
    out
}
