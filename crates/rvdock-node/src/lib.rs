//! rvdock's servicers and plant as separate processes over Zenoh.
//!
//! Lab testbeds run each vehicle's flight software as its own process on a middleware. This
//! crate runs rvdock the same way, with [Zenoh](https://zenoh.io) (peer mode, no broker):
//!
//! - [`agent_node`]: one servicer's [`rvdock::agent::Agent`] as a process, hearing nothing but
//!   its measurements, its neighbours' state messages and the clock;
//! - [`plant_node`]: the truth, the sensors and the actuators ([`rvdock::plant::Plant`]) as a
//!   process that drives the agents through a [`plant_node::RemoteFleet`] and records the run
//!   as `rvdock run` does;
//! - [`launch`]: one plant and one agent process per servicer, started and waited for;
//! - [`wire`]: the key expressions and the versioned CBOR messages (`docs/nodes.md`);
//! - [`link`]: the scenario's comms faults acting on the messages a node receives.
//!
//! The default feature `net` builds the Zenoh nodes and the binary; without it the crate is
//! [`wire`] and [`link`] only.
//!
//! In lockstep a run is bitwise the in-process `rvdock run` of the same scenario; in real time
//! the plant follows the wall clock and each agent its own timers.

#![warn(missing_docs)]

#[cfg(feature = "net")]
pub mod agent_node;
#[cfg(feature = "net")]
pub mod launch;
pub mod link;
#[cfg(feature = "net")]
pub mod plant_node;
#[cfg(feature = "net")]
pub mod transport;
pub mod wire;

/// `println!` that tolerates a closed stdout.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, $($t)*);
        let _ = out.flush();
    }};
}

/// Print a run's summary as `rvdock run` does, with the transport figures.
#[cfg(feature = "net")]
pub fn print_summary(s: &rvdock::sim::Summary, t: &plant_node::TransportReport) {
    say!(
        "scenario {} ({} truth, {}): docked_all = {}, wall {:.3} s",
        s.scenario,
        s.truth,
        t.pacing,
        s.docked_all,
        s.wall_s
    );
    for v in &s.servicers {
        let f = |x: Option<f64>| x.map_or("never".to_owned(), |t| format!("{t:.1} s"));
        say!(
            "  servicer {}: docked {}  pos {}  vel {}  att {}  rate {}  dv {:.3} m/s  |f|max {:.1} N  |v|max {:.3} m/s  |w|max {:.3} rad/s",
            v.id,
            v.docked,
            f(v.t_pos_conv_s),
            f(v.t_vel_conv_s),
            f(v.t_att_conv_s),
            f(v.t_angvel_conv_s),
            v.delta_v_mps,
            v.max_abs_force_n,
            v.max_abs_velocity_mps,
            v.max_abs_angular_velocity_radps
        );
    }
    let sep = s
        .min_servicer_separation_m
        .map_or("none (one servicer)".to_owned(), |d| format!("{d:.4} m"));
    let obstacles = if s.min_obstacle_clearance_m.is_empty() {
        "none".to_owned()
    } else {
        let c: Vec<String> = s
            .min_obstacle_clearance_m
            .iter()
            .map(|d| format!("{d:.4}"))
            .collect();
        format!("{} m", c.join(", "))
    };
    say!(
        "  min separation {sep}, obstacle clearance {obstacles}, target clearance {:.4} m",
        s.min_target_clearance_m
    );
    say!("  violations {}", s.violations.phrase());
    for v in &t.servicers {
        let n = &v.node;
        say!(
            "  transport {}: latency p50 {:.2} ms p99 {:.2} ms max {:.2} ms ({} commands), deadline misses plant {} node {}, silent ticks {}, meas gaps {}, state msgs {} (link-lost {}), rejected {}",
            v.id,
            v.latency.p50_ms,
            v.latency.p99_ms,
            v.latency.max_ms,
            v.latency.samples,
            v.deadline_misses,
            n.deadline_misses,
            v.silent_ticks,
            n.meas_gaps,
            n.state_received,
            n.state_lost_link,
            n.rejected.total()
        );
    }
    say!(
        "  transport: rejected at the plant {}, resent {}, plant overruns {}",
        t.rejected_at_plant.total(),
        t.resent,
        t.plant_overruns
    );
    for e in &t.events {
        say!("  {:.2} s servicer {}: {}", e.t_s, e.servicer, e.detail);
    }
}
