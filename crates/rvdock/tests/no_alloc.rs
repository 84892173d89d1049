//! No allocation in the closed loop after set-up.
//!
//! This test binary installs a counting global allocator. The counter is armed per thread,
//! around each `Simulation::step` (one integrator step: sensing, the message exchange, the
//! MPC, the inner loops, the actuator chains, the truth, and the recorder and metrics of a
//! real run). After a few MPC steps of warm-up (the backends size their workspaces on the
//! first solves), the paper scenario is run to the end and the count must be zero. A second
//! case loses every neighbour message (the MPC plans with aged messages), a third runs a
//! variant with four servicers, and a fourth the navigation filter on raw sensors with
//! latencies (`[navigation] filter = "kalman"`). Fault events are logged as text and do allocate; the counted
//! runs have none after the warm-up.
//!
//! To find where an allocation comes from, run
//! `RVDOCK_ALLOC_TRACE=1 cargo test --test no_alloc -- --nocapture`: the first allocations
//! made while armed print a backtrace.
//!
//! `GlobalAlloc` is an unsafe trait, hence the one exception to the workspace's
//! `unsafe_code = "deny"`: the allocator only counts and forwards to `System`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use rvdock::control::MpcStatus;
use rvdock::scenario::Scenario;
use rvdock::sim::{Metrics, Monitor, Recorder, Simulation};

struct Counting;

static TRACES_LEFT: AtomicUsize = AtomicUsize::new(3);

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    /// Allocations made on this thread while armed (per thread, so that tests running in
    /// parallel do not see each other's).
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note(layout: Layout) {
    if !ARMED.try_with(Cell::get).unwrap_or(false) {
        return;
    }
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    if std::env::var_os("RVDOCK_ALLOC_TRACE").is_some()
        && TRACES_LEFT
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
            .is_ok()
    {
        // Disarmed while the backtrace itself allocates.
        ARMED.with(|a| a.set(false));
        eprintln!(
            "allocation of {} bytes in the MPC step:\n{}",
            layout.size(),
            std::backtrace::Backtrace::force_capture()
        );
        ARMED.with(|a| a.set(true));
    }
}

// SAFETY: every call forwards to `System` with the caller's arguments unchanged; `note` only
// touches an atomic and const-initialized thread-local `Cell`s (no destructor, no lazy
// allocation).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout);
        // SAFETY: as for `System.alloc`, the caller upholds `GlobalAlloc::alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout);
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(layout);
        // SAFETY: `ptr` was allocated by `System` through this allocator with `layout`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` through this allocator with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn counted<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let before = ALLOCATIONS.with(Cell::get);
    ARMED.with(|a| a.set(true));
    let out = f();
    ARMED.with(|a| a.set(false));
    (out, ALLOCATIONS.with(Cell::get) - before)
}

/// What the counted phase saw.
#[derive(Debug, Default)]
struct Tally {
    steps: u64,
    plans: u64,
    allocations: u64,
    statuses: Vec<MpcStatus>,
}

/// Counts the MPC solves and their outcomes.
#[derive(Default)]
struct Outcomes {
    plans: u64,
    statuses: Vec<MpcStatus>,
}

impl Monitor for Outcomes {
    fn on_sample(&mut self, sim: &Simulation) {
        for i in 0..sim.servicers() {
            if let Some(o) = sim.report(i).outcome {
                self.plans += 1;
                if !self.statuses.contains(&o.status) {
                    self.statuses.push(o.status);
                }
            }
        }
    }
}

/// Warm-up integrator steps before counting starts (5 MPC steps: the backends size their
/// workspaces on the first solves).
const WARM_UP_STEPS: usize = 50;

/// Run `sc` to the end with the recorder and the metrics of a real run, counting the
/// allocations of every `Simulation::step` after the warm-up.
fn counted_run(sc: &Scenario) -> Tally {
    let mut sim = Simulation::new(sc).expect("the scenario builds");
    let mut monitors = ((Recorder::new(sc), Metrics::new(sc)), Outcomes::default());
    for _ in 0..WARM_UP_STEPS {
        sim.step(&mut monitors);
    }
    let plans_before = monitors.1.plans;
    let mut tally = Tally::default();
    loop {
        let (more, n) = counted(|| sim.step(&mut monitors));
        tally.steps += 1;
        tally.allocations += n;
        if !more {
            break;
        }
    }
    tally.plans = monitors.1.plans - plans_before;
    tally.statuses = std::mem::take(&mut monitors.1.statuses);
    tally
}

#[test]
fn simulation_step_allocates_nothing_after_set_up() {
    // The whole paper run: sensing, messages, MPC, inner loops, actuators, truth, recording
    // and metrics; approach, keep-outs, shrinking holding radius, docking.
    let sc = Scenario::paper();
    let tally = counted_run(&sc);
    assert!(tally.plans >= 1000 && tally.steps >= 3900, "{tally:?}");
    assert!(
        tally.statuses.contains(&MpcStatus::Solved),
        "the counted steps must include solves: {tally:?}"
    );
    assert_eq!(
        tally.allocations, 0,
        "allocations in {} simulation steps; rerun with RVDOCK_ALLOC_TRACE=1 -- --nocapture \
         for backtraces",
        tally.steps
    );
}

#[test]
fn aged_neighbour_messages_allocate_nothing() {
    // Every message lost from 0.2 s on (before counting starts): each servicer plans with
    // its neighbours' last messages, aged by the stabilized model (the silence that would
    // switch them to free drift, and log an event, is set beyond the run).
    let mut sc = Scenario::paper();
    sc.sim.mpc_steps = 100;
    sc.fdir.neighbour_silence_s = 100.0;
    sc.faults.comms = Some(rvdock::scenario::CommsFault {
        loss_probability: 1.0,
        start_s: 0.2,
        ..Default::default()
    });
    let tally = counted_run(&sc);
    assert!(tally.plans >= 200, "{tally:?}");
    assert_eq!(tally.allocations, 0, "{tally:?}");
}

#[test]
fn four_servicers_allocate_nothing_after_set_up() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/variants/four-servicers.toml"
    );
    let mut sc = Scenario::from_file(std::path::Path::new(path)).expect("the variant loads");
    sc.sim.mpc_steps = 100;
    let tally = counted_run(&sc);
    assert!(tally.plans >= 300, "{tally:?}");
    assert_eq!(tally.allocations, 0, "{tally:?}");
}

#[test]
fn the_navigation_filter_allocates_nothing_after_set_up() {
    // Raw sensors at their rates with latencies (the filter re-propagates from each late
    // measurement through its ring of past states) and the broadcast schedule.
    let text = format!(
        "{}\n{}",
        rvdock::scenario::PAPER_TOML,
        r#"
[navigation]
filter = "kalman"
relative_latency_s = 0.05
gyro_latency_s = 0.02
star_tracker_latency_s = 0.03
target_pose_latency_s = 0.1
broadcast_rate_hz = 5.0
broadcast_latency_s = 0.15
"#
    );
    let mut sc = Scenario::from_toml_str(&text, std::path::Path::new("kalman.toml")).unwrap();
    sc.sim.mpc_steps = 100;
    let tally = counted_run(&sc);
    assert!(tally.plans >= 200, "{tally:?}");
    assert_eq!(tally.allocations, 0, "{tally:?}");
}

/// The counter counts: a `Vec` made while armed is seen (so a zero above is not vacuous).
#[test]
fn the_counter_sees_an_allocation() {
    let (v, n) = counted(|| vec![1u8; 64]);
    assert_eq!(v.len(), 64);
    assert!(n >= 1);
}

/// The count is taken on the path under test: a servicer whose backend allocates (a
/// `Recorder`, which copies every QP) is caught in the simulation step.
#[test]
fn an_allocating_backend_is_caught_in_the_step() {
    use rvdock::qp::record::Recorder as QpRecorder;
    use rvdock::qp::{QpSolver, SolverKind};
    use std::sync::{Arc, Mutex};

    let mut sc = Scenario::paper();
    sc.sim.mpc_steps = 10;
    let log = Arc::new(Mutex::new(Vec::new()));
    let mut sim = Simulation::builder(&sc)
        .with_solvers(|i| {
            (i == 0).then(|| {
                Box::new(QpRecorder::new(
                    SolverKind::ActiveSet.build_default(),
                    1,
                    Arc::clone(&log),
                )) as Box<dyn QpSolver>
            })
        })
        .build()
        .unwrap();
    let mut monitors = (Recorder::new(&sc), Metrics::new(&sc));
    for _ in 0..WARM_UP_STEPS {
        sim.step(&mut monitors);
    }
    // The next step is an MPC tick: servicer 1's backend copies its QP.
    let (_, n) = counted(|| sim.step(&mut monitors));
    assert!(n >= 1, "a recorded QP copy must be counted");
}
