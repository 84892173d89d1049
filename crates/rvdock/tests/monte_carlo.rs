//! Monte Carlo campaigns (docs/monte-carlo.md): determinism for any thread count and sharding, the
//! all-zero campaign is the nominal run, the statistics of the draws, the Wilson interval
//! against its defining equation and published values, the runs.csv round trip, merging.
//!
//! The campaign tests use runs of a fraction of a second; the long campaign over
//! `scenarios/paper-mc.toml` is `#[ignore]`d (run it with `cargo test --release -- --ignored`).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use rvdock::math::so3;
use rvdock::mc::{
    self, campaign_meta, draw, merge, read_campaign, run_campaign, run_one, run_seed,
    wilson_interval, write_campaign, RunRecord, RunStatus, Shard, Z95,
};
use rvdock::plant::{exact_own_state, exact_target_view, NavigationNoise, SensorChain, Truth};
use rvdock::scenario::{DispersionSection, Scenario, ScenarioError, PAPER_TOML};
use rvdock::sim::{self, Perturbations, RunResult};

const PAPER_MC: &str = include_str!("../../../scenarios/paper-mc.toml");

/// `text` with `[sim] duration_s` replaced.
fn scenario(text: &str, duration_s: f64) -> Scenario {
    let mut file: rvdock::scenario::ScenarioFile = toml::from_str(text).expect("parses");
    file.sim.duration_s = duration_s;
    Scenario::from_parsed(file, Path::new("test.toml")).expect("valid")
}

fn with_dispersion(mut sc: Scenario, d: DispersionSection) -> Scenario {
    sc.file.dispersion = d;
    Scenario::from_parsed(sc.file, Path::new("test.toml")).expect("valid")
}

/// A summary and samples with every wall-clock field zeroed.
fn untimed(mut r: RunResult) -> RunResult {
    r.summary.wall_s = 0.0;
    let m = &mut r.summary.mpc;
    m.solve_us_median = 0.0;
    m.solve_us_p99 = 0.0;
    m.solve_us_max = 0.0;
    m.assembly_us_median = 0.0;
    for s in &mut r.samples {
        s.solve_us = 0.0;
        s.assembly_us = 0.0;
        s.plan_us = 0.0;
    }
    r
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-mc-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `scenarios/paper-mc.toml` holds the 1-σ dispersions that docs/monte-carlo.md lists.
#[test]
fn paper_mc_has_the_documented_dispersions() {
    let sc = Scenario::from_toml_str(PAPER_MC, Path::new("paper-mc.toml")).expect("valid");
    let d = sc.dispersion();
    assert_eq!(d.initial_position_m, 0.5);
    assert_eq!(d.initial_velocity_mps, 0.01);
    assert_eq!(d.initial_attitude_rad, 0.2);
    assert_eq!(d.initial_angular_velocity_radps, 0.01);
    assert_eq!(d.target_angular_velocity_radps, 0.02);
    assert_eq!(d.inertia_fraction, 0.10);
    assert_eq!(d.mass_fraction, 0.05);
    assert_eq!(d.nav_position_m, 0.01);
    assert_eq!(d.nav_velocity_mps, 0.001);
    assert_eq!(d.nav_attitude_rad, 0.001);
    assert_eq!(d.nav_angular_velocity_radps, 0.0005);
    assert_eq!(d.actuator_force_scale, 0.02);
    assert_eq!(d.actuator_torque_scale, 0.02);
    assert!((d.actuator_misalignment_rad - 0.5f64.to_radians()).abs() < 1e-15);
    // Everything but [dispersion], the name and the robust GNC (docs/robust-gnc.md) is the
    // paper scenario.
    let paper = Scenario::paper();
    let mut f = sc.file.clone();
    f.dispersion = DispersionSection::default();
    f.name = paper.file.name.clone();
    assert_eq!(f.navigation.filter, rvdock::scenario::FilterKind::Kalman);
    assert!(f.corridor.is_some());
    assert_eq!(f.controller.nav_sigma_margin, 2.0);
    assert_eq!(f.controller.braking_deceleration_mps2, Some(0.4));
    assert_eq!(
        f.controller.neighbour_prediction,
        rvdock::scenario::schema::NeighbourPredictionKind::Saturated
    );
    assert_eq!(f.controller.soft_priority, 10.0);
    assert_eq!(
        f.navigation.kalman.target_rate_prior_radps,
        Some(paper.file.target.angular_velocity_radps)
    );
    f.navigation = paper.file.navigation.clone();
    f.controller.soft_priority = 1.0;
    f.corridor = None;
    f.controller.nav_sigma_margin = 0.0;
    f.controller.braking_deceleration_mps2 = None;
    f.controller.neighbour_prediction =
        rvdock::scenario::schema::NeighbourPredictionKind::Stabilized;
    assert_eq!(f, paper.file);
}

#[test]
fn dispersion_entries_are_validated_with_field_value_and_reason() {
    for (entry, value, needle) in [
        ("mass_fraction", "-0.1", "≥ 0"),
        ("nav_position_m", "inf", "finite"),
        ("inertia_fraction", "0.5", "at most 0.3"),
        ("actuator_misalignment_rad", "4.0", "at most π"),
    ] {
        let text = format!("{PAPER_TOML}\n[dispersion]\n{entry} = {value}\n");
        let e = Scenario::from_toml_str(&text, Path::new("bad.toml")).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(&e, ScenarioError::Invalid { field, .. } if field == &format!("dispersion.{entry}")),
            "{msg}"
        );
        assert!(msg.contains("bad.toml") && msg.contains(needle), "{msg}");
    }
    let text = format!("{PAPER_TOML}\n[dispersion]\nmass_fractoin = 0.1\n");
    let msg = Scenario::from_toml_str(&text, Path::new("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("mass_fractoin"), "{msg}");
    // The section is optional and left out of the TOML written back when it is all zero.
    assert!(Scenario::paper().dispersion().is_zero());
    assert!(!Scenario::paper().to_toml().contains("[dispersion]"));
    let sc = Scenario::from_toml_str(PAPER_MC, Path::new("paper-mc.toml")).unwrap();
    let back = Scenario::from_toml_str(&sc.to_toml(), Path::new("back.toml")).unwrap();
    assert_eq!(back.dispersion(), sc.dispersion());
}

#[test]
fn no_perturbation_is_bitwise_the_nominal_run() {
    let sc = scenario(PAPER_TOML, 0.5);
    let a = untimed(sim::run(&sc).unwrap());
    let b = untimed(sim::run_perturbed(&sc, &Perturbations::none(&sc)).unwrap());
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.target, b.target);
    assert_eq!(a.summary, b.summary);
}

#[test]
fn all_zero_campaign_reproduces_the_nominal_run_in_every_run() {
    let sc = scenario(PAPER_TOML, 0.6);
    assert!(sc.dispersion().is_zero());
    let nominal = untimed(sim::run(&sc).unwrap());
    let r_cas = sc.controller.servicer_safety_distance_m;
    let nominal_row = RunRecord::from_run(0, 0, 0, r_cas, &nominal);
    for k in 0..3 {
        let seed = run_seed(11, k);
        let (d, run) = mc::simulate_seed(&sc, seed).unwrap();
        assert_eq!(
            d.scenario, sc,
            "run {k}: the dispersed scenario is the base"
        );
        let run = untimed(run);
        assert_eq!(run.samples, nominal.samples, "run {k}");
        assert_eq!(run.summary, nominal.summary, "run {k}");
        let row = run_one(&sc, 11, k as usize);
        let mut expect = nominal_row.clone();
        expect.index = k as usize;
        expect.seed = seed;
        assert_eq!(row.csv_row(), expect.csv_row(), "run {k}");
    }
}

/// Every dispersion on (navigation noise included): a short campaign is identical for one
/// and two threads, and the merge of three shards is byte-identical to the whole.
#[test]
fn campaign_is_identical_for_any_jobs_and_any_sharding() {
    let sc = scenario(PAPER_MC, 0.4);
    let n = 6;
    let seed = 2024;
    let one = run_campaign(&sc, seed, 0..n, 1, &|_| {}).unwrap();
    let two = run_campaign(&sc, seed, 0..n, 2, &|_| {}).unwrap();
    let rows = |v: &[RunRecord]| v.iter().map(RunRecord::csv_row).collect::<Vec<_>>();
    assert_eq!(rows(&one), rows(&two));
    assert!(one.iter().all(|r| r.status == RunStatus::Ok));
    // The runs differ from each other (the dispersions are on).
    assert_ne!(one[0].delta_v_mps, one[1].delta_v_mps);

    let toml = sc.to_toml();
    let whole = tmp("whole");
    write_campaign(
        &whole,
        &toml,
        &campaign_meta(&sc, seed, n, None, 0..n),
        &one,
    )
    .unwrap();
    let mut dirs = Vec::new();
    for k in [3, 1, 2] {
        let shard = Shard::new(k, 3).unwrap();
        let range = shard.range(n);
        let part = run_campaign(&sc, seed, range.clone(), 2, &|_| {}).unwrap();
        let d = tmp(&format!("shard{k}"));
        write_campaign(
            &d,
            &toml,
            &campaign_meta(&sc, seed, n, Some([k, 3]), range),
            &part,
        )
        .unwrap();
        dirs.push(d);
    }
    let merged = merge(&dirs, false).unwrap();
    let out = tmp("merged");
    write_campaign(&out, &merged.scenario_toml, &merged.meta, &merged.records).unwrap();
    for f in ["runs.csv", "mc_summary.json", "scenario.toml"] {
        assert_eq!(
            std::fs::read_to_string(whole.join(f)).unwrap(),
            std::fs::read_to_string(out.join(f)).unwrap(),
            "{f}"
        );
    }
    // Merge refuses duplicates and, unless allowed, gaps.
    let dup = vec![dirs[0].clone(), dirs[0].clone()];
    assert!(merge(&dup, false)
        .unwrap_err()
        .to_string()
        .contains("twice"));
    let gap = vec![dirs[0].clone(), dirs[1].clone()];
    assert!(merge(&gap, false)
        .unwrap_err()
        .to_string()
        .contains("missing"));
    assert_eq!(merge(&gap, true).unwrap().records.len(), 4);
    // ... and directories of another campaign.
    let other = tmp("other");
    write_campaign(
        &other,
        &toml,
        &campaign_meta(&sc, seed + 1, n, None, 0..2),
        &one[..2],
    )
    .unwrap();
    let mixed = vec![dirs[0].clone(), other.clone()];
    assert!(merge(&mixed, true)
        .unwrap_err()
        .to_string()
        .contains("seeds"));
    for d in dirs.iter().chain([&whole, &out, &other]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn runs_csv_round_trips_exactly() {
    let sc = scenario(PAPER_MC, 0.3);
    let mut rows = run_campaign(&sc, 5, 0..2, 1, &|_| {}).unwrap();
    rows.push(RunRecord::failed(
        2,
        77,
        RunStatus::DrawFailed,
        3,
        3,
        "a reason, with a comma\nand a newline".into(),
    ));
    let d = tmp("roundtrip");
    let meta = campaign_meta(&sc, 5, 3, None, 0..3);
    write_campaign(&d, &sc.to_toml(), &meta, &rows).unwrap();
    let back = read_campaign(&d).unwrap();
    assert_eq!(back.meta, meta);
    assert_eq!(back.records.len(), 3);
    for (a, b) in rows.iter().zip(&back.records) {
        assert_eq!(a.csv_row(), b.csv_row());
        assert_eq!(a.t_dock_s, b.t_dock_s);
        assert_eq!(
            a.min_safety_margin_m.to_bits(),
            b.min_safety_margin_m.to_bits()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn seeds_and_streams_are_pinned() {
    // A change here changes every campaign: it must be deliberate.
    let s: Vec<u64> = (0..3).map(|k| run_seed(1, k)).collect();
    let again: Vec<u64> = (0..3).map(|k| run_seed(1, k)).collect();
    assert_eq!(s, again);
    assert_eq!(s, PINNED_RUN_SEEDS);
    let mut rng = mc::seed::stream(42, mc::seed::Stream::Initial);
    let z: Vec<f64> = (0..3).map(|_| mc::seed::normal(&mut rng)).collect();
    assert_eq!(z, PINNED_NORMALS);
    // Distinct runs and purposes get distinct streams.
    assert_ne!(run_seed(1, 0), run_seed(2, 0));
    assert_ne!(
        mc::seed::stream_seed(9, mc::seed::Stream::Initial),
        mc::seed::stream_seed(9, mc::seed::Stream::Bodies)
    );
}

const PINNED_RUN_SEEDS: [u64; 3] = [
    10597403551382543892,
    15655174069228407320,
    8796330592058205219,
];
const PINNED_NORMALS: [f64; 3] = [0.9096220367813208, -0.8278670087433911, -0.5092494235475046];

#[test]
fn shards_partition_the_campaign() {
    for n in [0usize, 1, 5, 6, 7, 100, 1001] {
        for m in 1..=9 {
            let mut next = 0;
            for k in 1..=m {
                let r = Shard::new(k, m).unwrap().range(n);
                assert_eq!(r.start, next);
                assert!(r.len() == n / m || r.len() == n / m + 1);
                next = r.end;
            }
            assert_eq!(next, n);
        }
    }
    assert_eq!("3/8".parse::<Shard>().unwrap(), Shard::new(3, 8).unwrap());
    for bad in ["0/4", "5/4", "1/0", "a/b", "3", "-1/4"] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
}

#[test]
fn wilson_interval_satisfies_its_defining_equation_and_published_values() {
    // Newcombe (1998), Table I, method 3 (score interval without continuity correction).
    for (k, n, lo, hi) in [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ] {
        let (l, h) = wilson_interval(k, n, Z95);
        assert!(
            (l - lo).abs() < 5e-5 && (h - hi).abs() < 5e-5,
            "{k}/{n}: {l} {h}"
        );
    }
    // The bounds are the roots p of (p̂ − p)² = z² p (1 − p) / n.
    for (k, n) in [(0u64, 1u64), (3, 10), (997, 1000), (1000, 1000), (50, 100)] {
        let p_hat = k as f64 / n as f64;
        let (l, h) = wilson_interval(k, n, Z95);
        for p in [l, h] {
            let resid = (p_hat - p).powi(2) - Z95 * Z95 * p * (1.0 - p) / n as f64;
            assert!(resid.abs() < 1e-12, "{k}/{n}: p = {p}, residual {resid}");
        }
        assert!(l <= p_hat && p_hat <= h);
    }
    // Closed forms at the ends: k = n gives [n/(n + z²), 1], k = 0 gives [0, z²/(n + z²)].
    let z2 = Z95 * Z95;
    let (l, h) = wilson_interval(1000, 1000, Z95);
    assert!((l - 1000.0 / (1000.0 + z2)).abs() < 1e-14 && h == 1.0);
    let (l, h) = wilson_interval(0, 1000, Z95);
    assert!(l == 0.0 && (h - z2 / (1000.0 + z2)).abs() < 1e-14);
    // Symmetry k ↔ n − k.
    let (l, h) = wilson_interval(7, 40, Z95);
    let (l2, h2) = wilson_interval(33, 40, Z95);
    assert!((l - (1.0 - h2)).abs() < 1e-14 && (h - (1.0 - l2)).abs() < 1e-14);
    assert_eq!(wilson_interval(0, 0, Z95), (0.0, 1.0));
}

#[test]
fn quantiles_are_nearest_rank() {
    let q = mc::Quantiles::of((1..=100).map(f64::from).chain([f64::NAN]));
    assert_eq!(q.n, 100);
    assert_eq!(q.p50, Some(50.0));
    assert_eq!(q.p95, Some(95.0));
    assert_eq!(q.p99, Some(99.0));
    assert_eq!(q.max, Some(100.0));
    assert_eq!(q.min, Some(1.0));
    assert_eq!(q.mean, Some(50.5));
    assert_eq!(mc::Quantiles::of([]).p50, None);
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt())
}

/// Mean within 4 standard errors of 0 (or `mu`), standard deviation within 4 of its own
/// standard errors (`σ/sqrt(2n)`) of `sigma`.
fn check_normal(name: &str, v: &[f64], mu: f64, sigma: f64) {
    let n = v.len() as f64;
    let (m, s) = mean_sd(v);
    assert!(
        (m - mu).abs() < 4.0 * sigma / n.sqrt(),
        "{name}: mean {m}, expected {mu} (n = {n})"
    );
    assert!(
        (s - sigma).abs() < 4.0 * sigma / (2.0 * n).sqrt(),
        "{name}: σ {s}, expected {sigma} (n = {n})"
    );
}

#[test]
fn dispersion_draws_have_the_requested_statistics() {
    // Small position σ so that no initial draw is rejected (rejection would condition it).
    let d = DispersionSection {
        initial_position_m: 0.05,
        initial_velocity_mps: 0.01,
        initial_attitude_rad: 0.02,
        initial_angular_velocity_radps: 0.01,
        target_angular_velocity_radps: 0.02,
        target_attitude_rad: 0.03,
        mass_fraction: 0.05,
        inertia_fraction: 0.1,
        actuator_force_scale: 0.02,
        actuator_torque_scale: 0.03,
        actuator_misalignment_rad: 0.01,
        obstacle_center_m: 0.04,
        ..Default::default()
    };
    let base = with_dispersion(Scenario::paper(), d);
    let nominal = Scenario::paper();
    let mut c: std::collections::BTreeMap<&str, Vec<f64>> = Default::default();
    let mut mis_angle = Vec::new();
    let draws = 1500;
    for k in 0..draws {
        let r = draw(&base, run_seed(3, k)).unwrap();
        assert_eq!(r.record.redraws, 0);
        let sc = &r.scenario;
        for (i, (s, s0)) in sc.servicers.iter().zip(&nominal.servicers).enumerate() {
            let p = &r.perturbations.servicers[i];
            c.entry("position")
                .or_default()
                .extend((s.initial_position_m - s0.initial_position_m).iter());
            c.entry("velocity")
                .or_default()
                .extend((s.initial_velocity_mps - s0.initial_velocity_mps).iter());
            let dphi = so3::log(
                &(so3::exp(&s0.initial_rotation_vector_rad).inverse()
                    * so3::exp(&s.initial_rotation_vector_rad)),
            );
            c.entry("attitude").or_default().extend(dphi.iter());
            c.entry("rate").or_default().extend(
                (s.initial_angular_velocity_radps - s0.initial_angular_velocity_radps).iter(),
            );
            // The controller keeps the nominal mass properties; the truth gets its own.
            assert_eq!(s.mass_kg, s0.mass_kg);
            assert_eq!(s.inertia_kgm2, s0.inertia_kgm2);
            c.entry("mass")
                .or_default()
                .push(p.mass_kg / s0.mass_kg - 1.0);
            for a in 0..3 {
                c.entry("inertia")
                    .or_default()
                    .push(p.inertia_kgm2[(a, a)] / s0.inertia_kgm2[(a, a)] - 1.0);
            }
            let ds = &r.record.servicers[i];
            c.entry("force scale")
                .or_default()
                .extend(ds.force_scale.iter().map(|x| x - 1.0));
            c.entry("torque scale")
                .or_default()
                .extend(ds.torque_scale.iter().map(|x| x - 1.0));
            for th in [ds.force_misalignment_rad, ds.torque_misalignment_rad] {
                mis_angle.push(Vector3::from(th).norm());
            }
            // E = exp(θ^×) diag(1 + s).
            let e = so3::exp(&Vector3::from(ds.force_misalignment_rad)).into_inner()
                * Matrix3::from_diagonal(&Vector3::from(ds.force_scale));
            assert!((e - p.force_error.unwrap()).abs().max() < 1e-15);
        }
        let t = &sc.target;
        c.entry("target rate")
            .or_default()
            .extend((t.angular_velocity_radps - nominal.target.angular_velocity_radps).iter());
        let dphi = so3::log(
            &(so3::exp(&nominal.target.initial_rotation_vector_rad).inverse()
                * so3::exp(&t.initial_rotation_vector_rad)),
        );
        c.entry("target attitude").or_default().extend(dphi.iter());
        for (o, o0) in sc.obstacles.iter().zip(&nominal.obstacles) {
            c.entry("obstacle")
                .or_default()
                .extend((o.center_m - o0.center_m).iter());
        }
    }
    for (name, sigma) in [
        ("position", 0.05),
        ("velocity", 0.01),
        ("attitude", 0.02),
        ("rate", 0.01),
        ("target rate", 0.02),
        ("target attitude", 0.03),
        ("mass", 0.05),
        ("inertia", 0.1),
        ("force scale", 0.02),
        ("torque scale", 0.03),
        ("obstacle", 0.04),
    ] {
        check_normal(name, &c[name], 0.0, sigma);
    }
    // Misalignment: angle uniform in [0, a]: mean a/2, sd a/sqrt(12), never beyond a.
    let a = 0.01;
    assert!(mis_angle
        .iter()
        .all(|&x| (0.0..=a * (1.0 + 1e-12)).contains(&x)));
    let (m, s) = mean_sd(&mis_angle);
    let n = mis_angle.len() as f64;
    let sd = a / 12f64.sqrt();
    assert!((m - a / 2.0).abs() < 4.0 * sd / n.sqrt(), "mean {m}");
    assert!((s - sd).abs() < 0.05 * sd, "sd {s}");
}

#[test]
fn true_inertia_stays_physical_even_for_wide_dispersions() {
    // A nearly flat body (J1 + J2 barely above J3) and the widest accepted σ: many raw draws
    // break the triangle inequality, and every accepted one must be physical. Both the
    // diagonal path and the principal-frame path of a full inertia.
    let flat = "inertia_kgm2 = [50.0, 50.0, 99.0]";
    let r = so3::exp(&Vector3::new(0.3, -0.5, 0.2)).into_inner();
    let j = r * Matrix3::from_diagonal(&Vector3::new(50.0, 50.0, 99.0)) * r.transpose();
    let j = 0.5 * (j + j.transpose());
    let full = format!(
        "inertia_kgm2 = [[{}, {}, {}], [{}, {}, {}], [{}, {}, {}]]",
        j[(0, 0)],
        j[(0, 1)],
        j[(0, 2)],
        j[(1, 0)],
        j[(1, 1)],
        j[(1, 2)],
        j[(2, 0)],
        j[(2, 1)],
        j[(2, 2)]
    );
    for spec in [flat.to_owned(), full] {
        let text = PAPER_TOML.replace("inertia_kgm2 = [85.0, 94.0, 92.0]", &spec)
            + "\n[dispersion]\ninertia_fraction = 0.3\nmass_fraction = 0.3\n";
        let sc = Scenario::from_toml_str(&text, Path::new("flat.toml")).unwrap();
        let j0 = sc.servicers[0].inertia_kgm2;
        let l0 = j0.symmetric_eigenvalues();
        for k in 0..400 {
            let d = draw(&sc, run_seed(8, k)).unwrap();
            for p in &d.perturbations.servicers {
                assert!(p.mass_kg > 0.0);
                let jt = p.inertia_kgm2;
                assert!((jt - jt.transpose()).abs().max() < 1e-12 * jt.abs().max());
                let mut l: Vec<f64> = jt.symmetric_eigenvalues().iter().copied().collect();
                l.sort_by(f64::total_cmp);
                assert!(l[0] > 0.0 && l[0] + l[1] >= l[2] * (1.0 - 1e-12), "{l:?}");
                // The principal axes are kept: J₀'s eigenvectors still diagonalize J.
                let e = j0.symmetric_eigen().eigenvectors;
                let m = e.transpose() * jt * e;
                let off = m - Matrix3::from_diagonal(&m.diagonal());
                assert!(off.abs().max() < 1e-9 * l0.max(), "{m}");
            }
        }
    }
}

#[test]
fn impossible_initial_conditions_are_a_failed_run_not_a_panic() {
    // A target-rate σ of 50 rad/s against ω_max = 0.5: valid draws are practically impossible.
    let d = DispersionSection {
        target_angular_velocity_radps: 50.0,
        ..Default::default()
    };
    let sc = with_dispersion(scenario(PAPER_TOML, 0.2), d);
    let row = run_one(&sc, 1, 0);
    assert_eq!(row.status, RunStatus::DrawFailed);
    assert_eq!(row.redraws, mc::dispersion::MAX_ATTEMPTS);
    assert!(
        row.error.contains("target.angular_velocity_radps"),
        "{}",
        row.error
    );
    assert!(!row.docked_all);
    let s = mc::summarize("t", 1, 1, 3, &[row]);
    assert_eq!(s.runs_failed_to_run, 1);
    assert_eq!(s.success.k, 0);
    assert!(s.worst_run.unwrap().reason.starts_with("draw_failed"));
}

#[test]
fn navigation_noise_has_the_requested_statistics_and_reaches_every_measurement() {
    let sc = Scenario::paper();
    let truth = Truth::new(&sc);
    let noise = NavigationNoise {
        position_m: 0.01,
        velocity_mps: 0.001,
        attitude_rad: 0.002,
        angular_velocity_radps: 0.0005,
    };
    let (state, stream) = mc::seed::stream_seed(5, mc::seed::Stream::Navigation);
    let mut sensors =
        SensorChain::exact(3, Vec::new()).with_noise(noise, rand_pcg::Pcg64::new(state, stream));
    let exact_view = exact_target_view(&truth);
    let mut c: [Vec<f64>; 6] = Default::default();
    for _ in 0..2000 {
        sensors.refresh(&truth);
        for i in 0..3 {
            let exact = exact_own_state(&truth, i);
            let (m, v) = sensors.sample(&truth, i);
            c[0].extend((m.position_m - exact.position_m).iter());
            c[1].extend((m.velocity_mps - exact.velocity_mps).iter());
            c[2].extend(so3::log(&(exact.attitude.inverse() * m.attitude)).iter());
            c[3].extend((m.angular_velocity_radps - exact.angular_velocity_radps).iter());
            c[4].extend(so3::log(&(exact_view.attitude.inverse() * v.attitude)).iter());
            c[5].extend((v.angular_velocity_radps - exact_view.angular_velocity_radps).iter());
            assert_eq!(v.lvlh, exact_view.lvlh);
            // The measurement the sensor chain delivers is this sample.
            let mut log = rvdock::sim::EventLog::default();
            let delivered = sensors
                .measure(&truth, i, 0.0, &mut log)
                .solution()
                .unwrap();
            assert_eq!(delivered.0, m);
            assert_eq!(delivered.1, v);
        }
        // Each servicer measures the target on its own.
        assert_ne!(
            sensors.sample(&truth, 0).1.attitude,
            sensors.sample(&truth, 1).1.attitude
        );
    }
    for (k, (name, s)) in [
        ("position", 0.01),
        ("velocity", 0.001),
        ("attitude", 0.002),
        ("rate", 0.0005),
        ("target attitude", 0.002),
        ("target rate", 0.0005),
    ]
    .into_iter()
    .enumerate()
    {
        check_normal(name, &c[k], 0.0, s);
    }
}

#[test]
fn actuator_errors_apply_to_the_saturated_command() {
    let d = DispersionSection {
        actuator_force_scale: 0.05,
        actuator_torque_scale: 0.05,
        actuator_misalignment_rad: 0.05,
        ..Default::default()
    };
    let sc = with_dispersion(scenario(PAPER_TOML, 0.3), d);
    let (dr, run) = mc::simulate_seed(&sc, 99).unwrap();
    for s in &run.samples {
        let p = &dr.perturbations.servicers[s.id - 1];
        let cfg = &dr.scenario.servicers[s.id - 1];
        let sat = |v: &Vector3<f64>, l: f64| v.map(|x| x.clamp(-l, l));
        let f = p.force_error.unwrap() * sat(&s.force_cmd_n, cfg.max_force_n);
        let t = p.torque_error.unwrap() * sat(&s.torque_cmd_nm, cfg.max_torque_nm);
        assert!((f - s.force_n).norm() <= 1e-12 * f.norm().max(1.0));
        assert!((t - s.torque_nm).norm() <= 1e-12 * t.norm().max(1.0));
    }
    // The actuator errors change the flight; the nominal scenario is untouched.
    let nominal = sim::run(&sc).unwrap();
    assert_ne!(
        nominal.summary.servicers[0].delta_v_mps,
        run.summary.servicers[0].delta_v_mps
    );
    assert_eq!(dr.scenario.servicers, sc.servicers);
}

/// The realistic campaign of `scenarios/paper-mc.toml` over the full paper duration, 100 runs
/// (the README reports 1000). Slow in a debug build:
/// `cargo test --release -p rvdock --test monte_carlo -- --ignored`.
#[test]
#[ignore]
fn paper_mc_campaigns_over_the_full_duration() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // The paper's ports lie on the target keep-out sphere: with 1 cm navigation noise no run
    // docks (README, Monte Carlo).
    let sc = Scenario::from_file(&root.join("scenarios/paper-mc.toml")).unwrap();
    let rows = run_campaign(&sc, 1, 0..100, 0, &|_| {}).unwrap();
    let s = mc::summarize(&sc.name, 1, 100, 3, &rows);
    assert_eq!(s.runs_failed_to_run, 0);
    assert_eq!(s.mpc_failures, 0);
    assert_eq!(s.success.k, 0);
    // With the smallest holding radius 5 cm inside the ports, nearly all dock.
    let sc = Scenario::from_file(&root.join("scenarios/variants/paper-mc-hold095.toml")).unwrap();
    let rows = run_campaign(&sc, 1, 0..100, 0, &|_| {}).unwrap();
    let s = mc::summarize(&sc.name, 1, 100, 3, &rows);
    assert_eq!(s.mpc_failures, 0);
    assert!(s.success.k >= 90, "{:?}", s.success);
    assert!(s.min_servicer_separation_m.min.unwrap() > 0.85);
}
