//! The navigation filter (`agent::filter`) in the closed loop: is it consistent, and how
//! accurate is it?
//!
//! # The consistency test
//!
//! A seeded Monte Carlo of the paper scenario with the `scenarios/paper-mc.toml` dispersions
//! (initial conditions, navigation noise, and, in one campaign, the mass, inertia and
//! actuator errors; in the other none of those), every servicer with `[navigation] filter =
//! "kalman"` and its default tuning. A [`Monitor`] outside the agents reads the truth and each
//! agent's filter at every MPC tick (every 0.1 s):
//!
//! - **NEES** `ε = eᵀ P⁻¹ e` of three 6-dof blocks against the truth: the relative position
//!   and velocity; the own attitude error `log(R̂ᵀ R)` and rate; the target's attitude error
//!   and rate (`P` the filter's marginal covariance of the block).
//! - **NIS** `yᵀ S⁻¹ y` of every update of every sensor, as the filter reports it
//!   (relative navigation 6 dof at 10 Hz, gyro 3 dof at 100 Hz, star tracker and pose sensor
//!   3 dof at 10 Hz), grouped by the tick the measurement was taken.
//!
//! With `N` independent filters (runs × servicers) and a consistent filter, the average
//! `ε̄_k` over the `N` filters at time `k` satisfies `N ε̄_k ~ χ²(N · dof)`. At every time the
//! average is compared with the two-sided 95 % interval `[χ²_{0.025}(N dof)/N,
//! χ²_{0.975}(N dof)/N]` (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to
//! Tracking and Navigation*, § 5.4). A consistent filter leaves about 5 % of the times
//! outside. The innovations of a consistent filter are white, so the NIS share is a sharp
//! test. The NEES of successive times are not independent (an estimation error, of a bias
//! say, lasts for seconds), so their share outside varies much more from campaign to
//! campaign; but the average of `ε̄_k` over the times has at most the variance of one `ε̄_k`,
//! so it must lie in the same interval, whatever the correlation. The test asserts, from
//! `t = 1 s` (the first second holds the acquisition of the target's rate from its first two
//! pose fixes) to the end:
//!
//! - for the NIS of each sensor: at least 85 % of the times inside the 95 % interval, and the
//!   average over the times inside it (the target pose sensor is the lowest, 91 to 93 %: its
//!   innovations are a little smaller than the filter expects while it learns `ω̇_d`);
//! - for the NEES of each block: the average over the times inside the 99 % interval
//!   (`[χ²_{0.005}, χ²_{0.995}]`), and at least 40 % of the times inside the 95 % one.
//!
//! The NEES bounds are the looser ones because one figure sits near the lower edge: without
//! actuator errors, the own-attitude NEES of the closed loop averages about 5.5 (seeds 1 to 7
//! of the 30-run campaign: 5.1 to 5.7), 8 % below its 6 degrees of freedom (the filter is that
//! much conservative there), while the same filter fed by an open-loop truth of the same
//! dynamics is consistent (5.9 over 200 runs). A filter whose covariance were off by a factor
//! 1.3 fails the bounds (for `N = 90`, dof 6, the 95 % interval is `[5.31, 6.74]`, the 99 % one
//! `[5.09, 6.99]`; the NIS intervals for dof 3 are `[2.50, 3.54]`). The χ² quantiles come from
//! the regularized incomplete gamma function ([`chi2_quantile`], checked against the closed
//! form of two degrees of freedom).
//!
//! `filter_is_consistent_over_a_short_campaign` runs 30 runs of each campaign (about 25 s in
//! release). The longer campaign, 50 runs of each, prints every figure and the estimation
//! accuracy at the end of the runs (the servicers are docked):
//!
//! ```sh
//! cargo test -p rvdock --release --test navigation_filter -- --ignored --nocapture
//! ```

use std::path::Path;

use nalgebra::{SMatrix, SVector};
use rvdock::agent::filter::Sensor;
use rvdock::math::so3;
use rvdock::mc::{draw, run_seed};
use rvdock::plant::{exact_own_state, exact_target_view};
use rvdock::scenario::{FilterKind, Scenario, ScenarioFile};
use rvdock::sim::{Monitor, Simulation};

const PAPER_MC: &str = include_str!("../../../scenarios/paper-mc.toml");

/// `ln Γ(a)` for `a > 0`: Stirling's series (to `x⁻⁷`, error below `1/(1188 x⁹)`) at
/// `x = a + n ≥ 16` and the recurrence `Γ(a) = Γ(a + n)/(a (a + 1) … (a + n − 1))`.
fn ln_gamma(a: f64) -> f64 {
    let mut shift = 0.0;
    let mut x = a;
    while x < 16.0 {
        shift -= x.ln();
        x += 1.0;
    }
    let x2 = x * x;
    shift + (x - 0.5) * x.ln() - x + 0.5 * (2.0 * std::f64::consts::PI).ln() + 1.0 / (12.0 * x)
        - 1.0 / (360.0 * x * x2)
        + 1.0 / (1260.0 * x2 * x2 * x)
        - 1.0 / (1680.0 * x2 * x2 * x2 * x)
}

/// The χ² CDF `P(ν/2, x/2)` by the series of the regularized lower incomplete gamma function.
fn chi2_cdf(x: f64, nu: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let (a, y) = (0.5 * nu, 0.5 * x);
    let mut term = 1.0 / a;
    let mut sum = term;
    let mut n = 0.0;
    while term > 1e-17 * sum {
        n += 1.0;
        term *= y / (a + n);
        sum += term;
    }
    (-y + a * y.ln() - ln_gamma(a) + sum.ln()).exp()
}

/// The `p`-quantile of χ²(ν), by bisection on [`chi2_cdf`].
fn chi2_quantile(p: f64, nu: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, nu + 20.0 * (2.0 * nu).sqrt() + 50.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The quantiles against the closed form of two degrees of freedom, `−2 ln(1 − p)`, and
/// the median of a large ν against the Wilson–Hilferty approximation.
#[test]
fn chi2_quantiles_are_right() {
    for p in [0.025, 0.5, 0.975, 0.9999] {
        let want = -2.0 * (1.0f64 - p).ln();
        assert!((chi2_quantile(p, 2.0) - want).abs() < 1e-9 * want, "{p}");
    }
    let nu: f64 = 900.0;
    let wh = nu * (1.0 - 2.0 / (9.0 * nu)).powi(3);
    assert!(
        (chi2_quantile(0.5, nu) - wh).abs() < 1e-3,
        "{}",
        chi2_quantile(0.5, nu)
    );
}

/// NEES blocks.
const BLOCKS: [&str; 3] = [
    "relative r, ṙ",
    "own attitude, rate",
    "target attitude, rate",
];
/// NIS sensors, in [`Sensor::ALL`] order.
const SENSORS: [&str; 4] = ["relative navigation", "gyro", "star tracker", "target pose"];

/// What one campaign gathered.
#[derive(Default)]
struct Campaign {
    /// Per MPC tick and block: the sum of the NEES and their count.
    nees: Vec<[(f64, usize); 3]>,
    /// Per sensor, per sample tick: the sum of the NIS, their count, and the dof.
    nis: [Vec<(f64, usize, usize)>; 4],
    /// At the last tick of every run, per servicer: |e| and σ of r, ṙ, attitude, rate, target
    /// attitude, target rate.
    last: Vec<[(f64, f64); 6]>,
}

fn nees6(e: &SVector<f64, 6>, p: &SMatrix<f64, 6, 6>) -> f64 {
    p.cholesky().map_or(f64::INFINITY, |c| e.dot(&c.solve(e)))
}

/// The monitor of one run: reads the truth and every filter.
struct Probe<'a> {
    c: &'a mut Campaign,
    k: usize,
    /// The index of the last MPC tick.
    last_k: usize,
}

impl Probe<'_> {
    fn sample(&mut self, sim: &Simulation) {
        let truth = sim.plant().truth();
        let view = exact_target_view(truth);
        let k = self.k;
        if self.c.nees.len() <= k {
            self.c.nees.push(Default::default());
        }
        let last = k == self.last_k;
        for i in 0..sim.servicers() {
            let f = sim
                .agent(i)
                .and_then(|a| a.nav_filter())
                .expect("a Kalman filter");
            let (Some(tr), Some(at), Some(tg)) = (f.translation(), f.attitude(), f.target()) else {
                continue;
            };
            let own = exact_own_state(truth, i);
            let mut e = [SVector::<f64, 6>::zeros(); 3];
            e[0].fixed_rows_mut::<3>(0)
                .copy_from(&(own.position_m - tr.position_m()));
            e[0].fixed_rows_mut::<3>(3)
                .copy_from(&(own.velocity_mps - tr.velocity_mps()));
            e[1].fixed_rows_mut::<3>(0)
                .copy_from(&so3::log(&(at.attitude.inverse() * own.attitude)));
            e[1].fixed_rows_mut::<3>(3)
                .copy_from(&(own.angular_velocity_radps - at.angular_velocity_radps));
            e[2].fixed_rows_mut::<3>(0)
                .copy_from(&so3::log(&(tg.attitude.inverse() * view.attitude)));
            e[2].fixed_rows_mut::<3>(3)
                .copy_from(&(view.angular_velocity_radps - tg.angular_velocity_radps));
            let (Some(ptr), Some(pat), Some(ptg)) = (
                f.translation_covariance(),
                f.attitude_covariance(),
                f.target_covariance(),
            ) else {
                continue;
            };
            let p = [
                ptr.fixed_view::<6, 6>(0, 0).into_owned(),
                pat.fixed_view::<6, 6>(0, 0).into_owned(),
                ptg.fixed_view::<6, 6>(0, 0).into_owned(),
            ];
            for b in 0..3 {
                let slot = &mut self.c.nees[k][b];
                slot.0 += nees6(&e[b], &p[b]);
                slot.1 += 1;
            }
            if last {
                let s = f.sigmas();
                let n3 = |v: &SVector<f64, 6>, off: usize| v.fixed_rows::<3>(off).norm();
                self.c.last.push([
                    (n3(&e[0], 0), s.position_m),
                    (n3(&e[0], 3), s.velocity_mps),
                    (n3(&e[1], 0), s.attitude_rad),
                    (n3(&e[1], 3), s.angular_velocity_radps),
                    (n3(&e[2], 0), s.target_attitude_rad),
                    (n3(&e[2], 3), s.target_angular_velocity_radps),
                ]);
            }
        }
        self.k += 1;
    }

    fn innovations(&mut self, sim: &Simulation) {
        for i in 0..sim.servicers() {
            let Some(f) = sim.agent(i).and_then(|a| a.nav_filter()) else {
                continue;
            };
            for (s, inn) in f.innovations() {
                let j = Sensor::ALL.iter().position(|x| *x == s).expect("a sensor");
                let v = &mut self.c.nis[j];
                let t = inn.sample_tick as usize;
                if v.len() <= t {
                    v.resize(t + 1, (0.0, 0, inn.dof));
                }
                v[t].0 += inn.nis;
                v[t].1 += 1;
                v[t].2 = inn.dof;
            }
        }
    }
}

impl Monitor for Probe<'_> {
    fn on_sample(&mut self, sim: &Simulation) {
        let last = self.k == self.last_k;
        self.sample(sim);
        if last {
            self.innovations(sim);
        }
    }
    fn on_inputs(&mut self, sim: &Simulation) {
        self.innovations(sim);
    }
}

/// The paper-mc scenario with the Kalman filter, with or without the mass, inertia and
/// actuator errors.
fn kalman_paper_mc(actuator_errors: bool) -> Scenario {
    let mut file: ScenarioFile = toml::from_str(PAPER_MC).expect("parses");
    file.navigation.filter = FilterKind::Kalman;
    if !actuator_errors {
        let d = &mut file.dispersion;
        d.mass_fraction = 0.0;
        d.inertia_fraction = 0.0;
        d.actuator_force_scale = 0.0;
        d.actuator_torque_scale = 0.0;
        d.actuator_misalignment_rad = 0.0;
    }
    if let Ok(t) = std::env::var("NAVK") {
        file.navigation.kalman = toml::from_str(&t).expect("kalman table");
    }
    Scenario::from_parsed(file, Path::new("paper-mc-kalman.toml")).expect("valid")
}

fn campaign(base: &Scenario, runs: u64, seed: u64) -> Campaign {
    let mut c = Campaign::default();
    for k in 0..runs {
        let run = draw(base, run_seed(seed, k)).expect("draws");
        let mut sim = Simulation::builder(&run.scenario)
            .with_perturbations(&run.perturbations)
            .build()
            .expect("builds");
        sim.run_to_end(&mut Probe {
            c: &mut c,
            k: 0,
            last_k: run.scenario.sim.mpc_steps,
        });
    }
    c
}

/// One statistic of a campaign: its share of times inside the 95 % interval, its mean over
/// the times, the 95 % and 99 % intervals of the mean, dof.
#[derive(Debug, Clone, Copy)]
struct Verdict {
    inside: f64,
    mean: f64,
    interval: (f64, f64),
    interval99: (f64, f64),
    dof: usize,
    times: usize,
}

/// The share of the averages `(sum, count)` inside the two-sided 95 % interval of
/// `χ²(count · dof)/count`, over the times from `from`.
fn judge(avgs: impl Iterator<Item = (f64, usize, usize)>) -> Verdict {
    let (mut inside, mut n, mut total, mut dof_seen) = (0usize, 0usize, 0.0, 0usize);
    let mut widest = (f64::INFINITY, f64::NEG_INFINITY);
    let mut widest99 = (f64::INFINITY, f64::NEG_INFINITY);
    for (sum, count, dof) in avgs {
        if count == 0 {
            continue;
        }
        let nu = (count * dof) as f64;
        let (lo, hi) = (
            chi2_quantile(0.025, nu) / count as f64,
            chi2_quantile(0.975, nu) / count as f64,
        );
        let m = sum / count as f64;
        if (lo..=hi).contains(&m) {
            inside += 1;
        }
        widest = (widest.0.min(lo), widest.1.max(hi));
        widest99 = (
            widest99.0.min(chi2_quantile(0.005, nu) / count as f64),
            widest99.1.max(chi2_quantile(0.995, nu) / count as f64),
        );
        total += m;
        n += 1;
        dof_seen = dof;
    }
    Verdict {
        inside: inside as f64 / n.max(1) as f64,
        mean: total / n.max(1) as f64,
        interval: widest,
        interval99: widest99,
        dof: dof_seen,
        times: n,
    }
}

/// Every verdict of a campaign, from `t = 1 s` on: the NEES blocks, then the NIS sensors.
fn verdicts(c: &Campaign, dt_s: f64, mpc_dt_s: f64) -> ([Verdict; 3], [Verdict; 4]) {
    let from_k = (1.0 / mpc_dt_s).round() as usize;
    let nees = std::array::from_fn(|b| {
        judge(
            c.nees
                .iter()
                .skip(from_k)
                .map(|blk| (blk[b].0, blk[b].1, 6)),
        )
    });
    let from_tick = (1.0 / dt_s).round() as usize;
    let nis = std::array::from_fn(|s| judge(c.nis[s].iter().skip(from_tick).copied()));
    (nees, nis)
}

fn report(name: &str, runs: u64, base: &Scenario, c: &Campaign) -> ([Verdict; 3], [Verdict; 4]) {
    let (nees, nis) = verdicts(c, base.sim.integrator_dt_s, base.sim.mpc_dt_s);
    let n = runs as usize * base.servicers.len();
    println!(
        "{name}: {runs} runs × {} servicers (N = {n})",
        base.servicers.len()
    );
    for (v, label) in nees.iter().zip(BLOCKS) {
        println!(
            "  NEES {label:24} mean {:6.3} in [{:.3}, {:.3}] (99 %) (dof {}), {:5.1} % of {} times inside the 95 % interval",
            v.mean,
            v.interval99.0,
            v.interval99.1,
            v.dof,
            100.0 * v.inside,
            v.times
        );
    }
    for (v, label) in nis.iter().zip(SENSORS) {
        println!(
            "  NIS  {label:24} mean {:6.3} in [{:.3}, {:.3}] (95 %) (dof {}), {:5.1} % of {} times inside the 95 % interval",
            v.mean,
            v.interval.0,
            v.interval.1,
            v.dof,
            100.0 * v.inside,
            v.times
        );
    }
    (nees, nis)
}

fn assert_consistent(name: &str, nees: &[Verdict; 3], nis: &[Verdict; 4]) {
    let within = |v: &Verdict| (v.interval.0..=v.interval.1).contains(&v.mean);
    let within99 = |v: &Verdict| (v.interval99.0..=v.interval99.1).contains(&v.mean);
    for (v, label) in nees.iter().zip(BLOCKS) {
        assert!(
            within99(v) && v.inside >= 0.40,
            "{name}: NEES of {label}: {v:?}"
        );
    }
    for (v, label) in nis.iter().zip(SENSORS) {
        assert!(
            within(v) && v.inside >= 0.85,
            "{name}: NIS of {label}: {v:?}"
        );
    }
}

fn run_and_check(runs: u64) {
    for (errors, name) in [
        (true, "with mass, inertia and actuator errors"),
        (false, "without them"),
    ] {
        let base = kalman_paper_mc(errors);
        let c = campaign(&base, runs, 7);
        let (nees, nis) = report(name, runs, &base, &c);
        accuracy(&c);
        assert_consistent(name, &nees, &nis);
    }
}

/// The RMS over runs and servicers of each error and the mean σ at the end of the runs.
fn accuracy(c: &Campaign) {
    let names = [
        "position (m)",
        "velocity (m/s)",
        "attitude (rad)",
        "rate (rad/s)",
        "target attitude (rad)",
        "target rate (rad/s)",
    ];
    println!("  at the end (docked), RMS error | mean σ (worst axis):");
    for (j, name) in names.iter().enumerate() {
        let n = c.last.len().max(1) as f64;
        let rms = (c.last.iter().map(|s| s[j].0 * s[j].0).sum::<f64>() / n).sqrt();
        let sig = c.last.iter().map(|s| s[j].1).sum::<f64>() / n;
        println!("    {name:22} {rms:.3e} | {sig:.3e}");
    }
}

#[test]
fn filter_is_consistent_over_a_short_campaign() {
    run_and_check(30);
}

/// `cargo test -p rvdock --release --test navigation_filter -- --ignored --nocapture`
#[test]
#[ignore = "50 runs of each campaign (about a minute in release): run with --ignored"]
fn filter_is_consistent_over_fifty_runs() {
    run_and_check(50);
}
