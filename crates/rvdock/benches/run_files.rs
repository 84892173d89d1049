//! Criterion benches of the run files (`cargo bench -p rvdock --bench run_files`).
//!
//! `trajectory_csv/*`: the 1203 `trajectory.csv` rows of the paper run, written as CSV text
//! - `csv_text`: rvdock's writer ([`rvdock::runfile::csv_text`]: one record per row straight
//!   into a byte buffer, with the exact integer formatting of the number cells);
//! - `csv_crate`: the same rows through `csv::Writer::serialize`, the `csv` crate's own path,
//!   which `csv_text` must reproduce byte for byte (checked before timing).
//!
//! The pair is why the run files are not written by the `csv` crate: the bench shows the
//! margin.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::time::Duration;

use rvdock::runfile::{column_names, csv_text, TrajectoryRow};
use rvdock::scenario::Scenario;

fn csv_crate(rows: &[TrajectoryRow]) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.write_record(column_names::<TrajectoryRow>())
        .expect("in memory");
    for r in rows {
        w.serialize(r).expect("a flat row");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("UTF-8")
}

fn trajectory_csv(c: &mut Criterion) {
    let run = rvdock::sim::run(&Scenario::paper()).expect("the paper run");
    let rows: Vec<TrajectoryRow> = run.samples.iter().map(TrajectoryRow::from).collect();
    assert_eq!(csv_text(&rows), csv_crate(&rows), "the same bytes");
    let mut g = c.benchmark_group("trajectory_csv");
    g.bench_function("csv_text", |b| b.iter(|| csv_text(black_box(&rows))));
    g.bench_function("csv_crate", |b| b.iter(|| csv_crate(black_box(&rows))));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = trajectory_csv
}
criterion_main!(benches);
