//! Recording every QP a run solves, for benchmarks and for re-solving with other solvers.
//!
//! [`Recorder`] wraps any backend; each call stores a copy of the problem, the solution and the
//! outcome. [`write_jsonl`] writes them in the export format read by
//! `bench/compare_solvers.py`: one JSON object per line,
//!
//! ```text
//! {"servicer": 1, "step": 0, "n": 66, "m": 330,
//!  "H": [[…], …] (n×n, row-major), "f": […], "A": [[…], …] (m×n, row-major),
//!  "lb": […], "ub": […] (null = unbounded), "soft": [true, …],
//!  "soft_l1_weight": ρ₁, "soft_l2_weight": ρ₂,
//!  "x": […] (the recorded solution), "status": "solved", "iterations": 12}
//! ```
//!
//! The problem is that of [`super`]'s module docs.

use nalgebra::DVector;
use std::io::Write;
use std::sync::{Arc, Mutex};

use super::{QpOutcome, QpProblem, QpSolver, QpStatus};

/// One recorded solve.
#[derive(Debug, Clone)]
pub struct RecordedQp {
    /// 1-based servicer id.
    pub servicer: usize,
    /// 0-based MPC step of that servicer.
    pub step: usize,
    /// The problem.
    pub qp: QpProblem,
    /// The solution the backend returned.
    pub x: DVector<f64>,
    /// Its outcome.
    pub outcome: QpOutcome,
}

/// A backend that records what it solves into a shared log.
pub struct Recorder {
    inner: Box<dyn QpSolver>,
    servicer: usize,
    step: usize,
    log: Arc<Mutex<Vec<RecordedQp>>>,
}

impl Recorder {
    /// Record servicer `servicer`'s (1-based) solves by `inner` into `log`.
    pub fn new(
        inner: Box<dyn QpSolver>,
        servicer: usize,
        log: Arc<Mutex<Vec<RecordedQp>>>,
    ) -> Self {
        Self {
            inner,
            servicer,
            step: 0,
            log,
        }
    }
}

impl QpSolver for Recorder {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn solve(&mut self, qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome {
        let outcome = self.inner.solve(qp, x);
        // A whole `a` in the record, for the readers of the export.
        let mut qp = qp.clone();
        qp.fill_dense_a();
        let rec = RecordedQp {
            servicer: self.servicer,
            step: self.step,
            qp,
            x: x.clone(),
            outcome,
        };
        self.step += 1;
        if let Ok(mut log) = self.log.lock() {
            log.push(rec);
        }
        outcome
    }
}

fn status_str(s: QpStatus) -> &'static str {
    match s {
        QpStatus::Solved => "solved",
        QpStatus::MaxIterations => "max_iterations",
        QpStatus::Infeasible => "infeasible",
        QpStatus::NumericalError => "numerical_error",
    }
}

fn finite_or_null(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::Value::from(v)
    } else {
        serde_json::Value::Null
    }
}

/// One recorded QP as a JSON object (the format of the module docs).
pub fn to_json(r: &RecordedQp) -> serde_json::Value {
    let q = &r.qp;
    let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    serde_json::json!({
        "servicer": r.servicer,
        "step": r.step,
        "n": q.n(),
        "m": q.m(),
        "H": rows(&q.h),
        "f": q.f.iter().copied().collect::<Vec<f64>>(),
        "A": rows(&q.a),
        "lb": q.lb.iter().map(|&v| finite_or_null(v)).collect::<Vec<_>>(),
        "ub": q.ub.iter().map(|&v| finite_or_null(v)).collect::<Vec<_>>(),
        "soft": q.soft,
        "soft_l1_weight": q.soft_l1_weight,
        "soft_l2_weight": q.soft_l2_weight,
        "x": r.x.iter().copied().collect::<Vec<f64>>(),
        "status": status_str(r.outcome.status),
        "iterations": r.outcome.iterations,
    })
}

/// Write recorded QPs as JSON lines.
pub fn write_jsonl(out: &mut impl Write, qps: &[RecordedQp]) -> std::io::Result<()> {
    for r in qps {
        serde_json::to_writer(&mut *out, &to_json(r))?;
        out.write_all(b"\n")?;
    }
    Ok(())
}
