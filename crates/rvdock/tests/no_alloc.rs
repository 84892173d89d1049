//! No allocation in the MPC step after set-up (issue 4).
//!
//! This test binary installs a counting global allocator. The counter is armed per thread, and
//! only around `agent.plan(&obs)` and `agent.command(&own, &view)`: the truth, the measurement
//! and the test's own bookkeeping may allocate, the controller may not. After a few MPC steps
//! of warm-up (the backends size their workspaces on the first solve), the paper scenario is
//! run to the end in closed loop, every plan and every inner-loop command counted, and the
//! count must be zero. A second phase drops one neighbour's message (its rows switch off) and
//! a third runs a variant with four servicers.
//!
//! To find where an allocation comes from, run
//! `RVDOCK_ALLOC_TRACE=1 cargo test --test no_alloc -- --nocapture`: the first allocations
//! made while armed print a backtrace.
//!
//! `GlobalAlloc` is an unsafe trait, hence the one exception to the workspace's
//! `unsafe_code = "deny"`: the allocator only counts and forwards to `System`.
#![allow(unsafe_code)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::ClosedLoop;
use rvdock::agent::Observation;
use rvdock::control::MpcStatus;
use rvdock::scenario::Scenario;
use rvdock::sim::measure;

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
    plans: u64,
    commands: u64,
    plan_allocations: u64,
    command_allocations: u64,
    statuses: Vec<MpcStatus>,
}

/// The closed loop of `lp` for `steps` MPC steps, every plan and command counted; with
/// `drop_first_message`, each agent's first neighbour slot is empty.
fn counted_steps(lp: &mut ClosedLoop, steps: usize, drop_first_message: bool, tally: &mut Tally) {
    let ns = lp.agents.len();
    let mut slots = vec![None; ns - 1];
    for _ in 0..steps {
        let t = lp.time_s();
        let view = measure::target_view(&lp.truth);
        for i in 0..ns {
            lp.fill_slots(i, &mut slots);
            if drop_first_message {
                slots[0] = None;
            }
            let obs = Observation {
                time_s: t,
                own: measure::own_state(&lp.truth, i),
                target: view,
                neighbours: &slots,
            };
            let agent = &mut lp.agents[i];
            let (out, n) = counted(|| agent.plan(&obs));
            tally.plans += 1;
            tally.plan_allocations += n;
            if !tally.statuses.contains(&out.status) {
                tally.statuses.push(out.status);
            }
        }
        // The inner loops at the integrator rate, each command counted.
        let dt = lp.sc.sim.integrator_dt_s;
        let mut forces = vec![nalgebra::Vector3::zeros(); ns];
        let mut torques = vec![nalgebra::Vector3::zeros(); ns];
        for _ in 0..lp.sc.sim.substeps {
            let view = measure::target_view(&lp.truth);
            for i in 0..ns {
                let own = measure::own_state(&lp.truth, i);
                let agent = &lp.agents[i];
                let (c, n) = counted(|| agent.command(&own, &view));
                tally.commands += 1;
                tally.command_allocations += n;
                let b = &lp.truth.bodies[i];
                forces[i] = rvdock::sim::truth::saturate(&c.force_body_n, b.max_force_n).0;
                torques[i] = rvdock::sim::truth::saturate(&c.torque_body_nm, b.max_torque_nm).0;
            }
            lp.truth.step(&forces, &torques, dt);
        }
        lp.step += 1;
    }
}

/// Warm-up MPC steps before counting starts.
const WARM_UP: usize = 5;

#[test]
fn mpc_step_allocates_nothing_after_set_up() {
    let sc = Scenario::paper();
    let steps = sc.sim.mpc_steps;
    let mut lp = ClosedLoop::new(sc);
    lp.run_to(WARM_UP as f64 * lp.sc.sim.mpc_dt_s);

    let mut tally = Tally::default();
    // The rest of the paper run: approach, keep-outs, shrinking holding radius, docking.
    counted_steps(&mut lp, steps - WARM_UP, false, &mut tally);
    // The same agents with one neighbour's message missing: its rows are switched off.
    counted_steps(&mut lp, 20, true, &mut tally);
    assert!(tally.plans >= 1000 && tally.commands >= 10_000, "{tally:?}");
    assert!(
        tally.statuses.contains(&MpcStatus::Solved),
        "the counted steps must include solves: {tally:?}"
    );
    assert_eq!(
        (tally.plan_allocations, tally.command_allocations),
        (0, 0),
        "allocations in the MPC step ({} plans) or the inner loop ({} commands); \
         rerun with RVDOCK_ALLOC_TRACE=1 -- --nocapture for backtraces",
        tally.plans,
        tally.commands
    );
}

#[test]
fn four_servicers_allocate_nothing_after_set_up() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/variants/four-servicers.toml"
    );
    let sc = Scenario::from_file(std::path::Path::new(path)).expect("the variant loads");
    let mut lp = ClosedLoop::new(sc);
    lp.run_to(WARM_UP as f64 * lp.sc.sim.mpc_dt_s);
    let mut tally = Tally::default();
    counted_steps(&mut lp, 100, false, &mut tally);
    assert_eq!(
        (tally.plan_allocations, tally.command_allocations),
        (0, 0),
        "{tally:?}"
    );
}

/// The counter counts: a `Vec` made while armed is seen (so a zero above is not vacuous).
#[test]
fn the_counter_sees_an_allocation() {
    let (v, n) = counted(|| vec![1u8; 64]);
    assert_eq!(v.len(), 64);
    assert!(n >= 1);
}

/// The count is taken on the path under test: an agent whose backend allocates (a
/// `Recorder`, which copies every QP) is caught in `plan`.
#[test]
fn an_allocating_backend_is_caught_in_plan() {
    use rvdock::agent::ServicerAgent;
    use rvdock::qp::record::Recorder;
    use rvdock::qp::SolverKind;
    use std::sync::{Arc, Mutex};

    let sc = Scenario::paper();
    let mut lp = ClosedLoop::new(sc.clone());
    lp.run_to(WARM_UP as f64 * sc.sim.mpc_dt_s);
    let log = Arc::new(Mutex::new(Vec::new()));
    let n = lp.truth.orbit.mean_motion_radps();
    let mut agent = ServicerAgent::with_solver(
        &sc.servicers[0],
        &sc.controller,
        &sc.obstacles,
        sc.servicers.len() - 1,
        n,
        sc.sim.mpc_dt_s,
        Box::new(Recorder::new(
            SolverKind::ActiveSet.build(),
            1,
            Arc::clone(&log),
        )),
    )
    .unwrap();
    let (own, view, slots) = lp.observe(0);
    let obs = Observation {
        time_s: lp.time_s(),
        own,
        target: view,
        neighbours: &slots,
    };
    for _ in 0..WARM_UP {
        agent.plan(&obs);
    }
    let (_, n) = counted(|| agent.plan(&obs));
    assert!(n >= 1, "a recorded QP copy must be counted");
}
