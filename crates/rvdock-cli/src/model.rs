//! `rvdock model`: the MPC's prediction model of a scenario (the error model of paper eq.
//! 19–21 discretized by ZOH, its weights and DARE terminal weight, each servicer's initial
//! docking reference), as matrices for people or as JSON.

use rvdock::scenario::Scenario;
use serde_json::{json, Value};

use crate::console::{self, fixed, num, Align, Table};

/// The model of `sc`, as the JSON object of `rvdock model --json` and as the matrices' rows.
struct Model {
    json: Value,
    matrices: Vec<(&'static str, &'static str, Vec<Vec<f64>>)>,
    dt_s: f64,
    n_radps: f64,
    refs: Vec<(usize, [f64; 3], [f64; 3])>,
}

fn build(sc: &Scenario) -> Result<Model, String> {
    let model = sc.error_model().map_err(|e| e.to_string())?;
    let truth = rvdock::plant::Truth::new(sc);
    let view = rvdock::plant::exact_target_view(&truth);
    let rows = |m: &dyn Fn(usize, usize) -> f64, r: usize, c: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| (0..c).map(|j| m(i, j)).collect()).collect()
    };
    let refs: Vec<(usize, [f64; 3], [f64; 3])> = sc
        .servicers
        .iter()
        .map(|s| {
            let rf = view.docking_reference(&s.docking_port_m);
            (s.id, rf.position_m.into(), rf.velocity_mps.into())
        })
        .collect();
    let matrices = vec![
        ("A_d", "Ad", rows(&|i, j| model.ad[(i, j)], 12, 12)),
        ("B_d", "Bd", rows(&|i, j| model.bd[(i, j)], 12, 6)),
        ("Q", "Q", rows(&|i, j| model.q[(i, j)], 12, 12)),
        ("R", "R", rows(&|i, j| model.r[(i, j)], 6, 6)),
        ("P", "P", rows(&|i, j| model.p[(i, j)], 12, 12)),
    ];
    let n_radps = truth.orbit.mean_motion_radps();
    let mut j = json!({ "dt_s": model.dt_s, "n": n_radps });
    for (_, key, m) in &matrices {
        j[*key] = json!(m);
    }
    j["servicers"] = json!(refs
        .iter()
        .map(|(id, r, v)| json!({ "id": id, "r_d_m": r, "rdot_d_mps": v }))
        .collect::<Vec<_>>());
    Ok(Model {
        json: j,
        matrices,
        dt_s: model.dt_s,
        n_radps,
        refs,
    })
}

/// A matrix with one power-of-ten factor taken out, four decimals, exact zeros as `·`.
fn matrix_text(name: &str, m: &[Vec<f64>]) -> String {
    let amax = m.iter().flatten().fold(
        0.0_f64,
        |a, v| if v.is_finite() { a.max(v.abs()) } else { a },
    );
    // One power of ten out, unless the largest entry already reads well (0.1 … 10).
    let exp = match amax.log10().floor() as i32 {
        _ if amax == 0.0 => 0,
        -1 => 0,
        e => e,
    };
    let scale = 10f64.powi(exp);
    let cols = m.first().map_or(0, Vec::len);
    let mut out = if exp == 0 {
        format!("{name} ({} × {cols}):\n", m.len())
    } else {
        format!("{name} ({} × {cols}) = 1e{exp} ×\n", m.len())
    };
    for row in m {
        let cells: Vec<String> = row
            .iter()
            .map(|&v| {
                if v == 0.0 {
                    format!("{:>8}", "·")
                } else {
                    format!("{:>8.4}", v / scale)
                }
            })
            .collect();
        out.push_str(&format!("  {}\n", cells.join(" ")));
    }
    out
}

/// `rvdock model`.
pub fn cmd_model(sc: &Scenario, json: bool) -> Result<(), String> {
    let m = build(sc)?;
    if json {
        return console::print_json(&m.json);
    }
    let mut out = format!(
        "prediction model of {}: Δt = {} s, orbit mean motion n = {} rad/s\n\
         state e = (Δr, Δṙ, Δφ, Δω) in LVLH and body axes (12), input u = (α, β) (6);\n\
         e⁺ = A_d e + B_d u, stage cost eᵀQe + uᵀRu, terminal cost eᵀPe (P from the DARE)\n\n",
        sc.name,
        num(m.dt_s, 3),
        num(m.n_radps, 5)
    );
    for (name, _, rows) in &m.matrices {
        out.push_str(&matrix_text(name, rows));
        out.push('\n');
    }
    let mut t = Table::new().column("servicer", "", Align::Left);
    for (name, unit) in [
        ("r_d x", "m"),
        ("r_d y", "m"),
        ("r_d z", "m"),
        ("ṙ_d x", "m/s"),
        ("ṙ_d y", "m/s"),
        ("ṙ_d z", "m/s"),
    ] {
        t = t.column(name, unit, Align::Right);
    }
    for (id, r, v) in &m.refs {
        let mut row = vec![id.to_string()];
        row.extend(r.iter().chain(v).map(|x| fixed(*x, 4)));
        t.row(row);
    }
    out.push_str("initial docking references (LVLH, t = 0):\n");
    out.push_str(&t.render("  "));
    say!("{}", out.trim_end());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_matrix_reads_back_to_its_entries() {
        let m = vec![vec![1.0e-4, 0.0], vec![-2.5e-4, 3.0e-5]];
        let text = matrix_text("B_d", &m);
        assert!(text.starts_with("B_d (2 × 2) = 1e-4 ×\n"), "{text}");
        let rows: Vec<Vec<&str>> = text
            .lines()
            .skip(1)
            .map(|l| l.split_whitespace().collect())
            .collect();
        assert_eq!(rows, vec![vec!["1.0000", "·"], vec!["-2.5000", "0.3000"]]);
    }
}
