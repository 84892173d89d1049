//! The decoder on hostile input: it never panics, accepts only what a sender of this run
//! and this servicer wrote, and gives every valid message back bit for bit.

use proptest::prelude::*;

use rvdock::agent::Measurements;
use rvdock::sim::ControlMode;
use rvdock_node::wire::{
    self, AgentStats, Applied, ClockMsg, CmdMsg, MeasMsg, Pacing, Phase, Reject, StateBody,
    StateMsg, WireNav, SCHEMA_VERSION,
};

fn v3() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(prop::num::f64::ANY)
}

fn state() -> impl Strategy<Value = StateMsg> {
    (
        any::<u64>(),
        prop::num::f64::NORMAL,
        prop::option::of((v3(), v3(), v3(), v3())),
    )
        .prop_map(|(tick, t_s, s)| StateMsg {
            v: SCHEMA_VERSION,
            run: "run-1".into(),
            id: 2,
            tick,
            t_s,
            nav: WireNav::DeadReckoned,
            state: s.map(|(p, v, d, a)| StateBody {
                position_m: p,
                velocity_mps: v,
                docking_port_m: d,
                aim_m: a,
            }),
        })
}

fn meas() -> impl Strategy<Value = MeasMsg> {
    (
        any::<u64>(),
        prop::num::f64::ANY,
        prop::option::of((v3(), v3())),
        prop::collection::vec(any::<u32>(), 0..5),
        prop::option::of(v3()),
    )
        .prop_map(|(tick, t_s, applied, peers, pos)| MeasMsg {
            v: SCHEMA_VERSION,
            run: "run-1".into(),
            id: 2,
            tick,
            t_s,
            dt_s: 0.01,
            mpc_tick: tick % 10 == 0,
            exchange: tick % 10 == 0,
            last: false,
            mode: ControlMode::Active,
            listen: true,
            measurements: Measurements {
                position_m: pos.map(nalgebra::Vector3::from),
                ..Measurements::none()
            },
            applied: applied.map(|(f, t)| Applied {
                force_body_n: f,
                torque_body_nm: t,
            }),
            peers,
        })
}

/// Equal, NaN equal to NaN of any payload (CBOR keeps NaN, not its payload bits).
fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Any bytes, on any key: an error or a message, never a panic; what is accepted carries
    /// the run and the id its key names.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..2048)) {
        if let Ok(m) = wire::decode::<MeasMsg>(&bytes, "run-1", Some(2)) {
            prop_assert_eq!(m.v, SCHEMA_VERSION);
            prop_assert_eq!(m.run, "run-1");
            prop_assert_eq!(m.id, 2);
        }
        let _ = wire::decode::<StateMsg>(&bytes, "run-1", Some(2));
        let _ = wire::decode::<CmdMsg>(&bytes, "run-1", Some(2));
        let _ = wire::decode::<ClockMsg>(&bytes, "run-1", None);
    }

    /// A valid message cut short or with bytes changed: an error or a message of this run and
    /// servicer, never a panic.
    #[test]
    fn damaged_messages_never_panic(
        m in meas(),
        cut in any::<prop::sample::Index>(),
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..8),
    ) {
        let mut b = wire::encode(&m);
        let n = cut.index(b.len());
        prop_assert_eq!(wire::decode::<MeasMsg>(&b[..n], "run-1", Some(2)).err(), Some(Reject::Malformed));
        for (i, x) in flips {
            let k = i.index(b.len());
            b[k] ^= x;
        }
        if let Ok(d) = wire::decode::<MeasMsg>(&b, "run-1", Some(2)) {
            prop_assert_eq!(d.run, "run-1");
            prop_assert_eq!(d.id, 2);
        }
    }

    /// Every valid message comes back as it was sent, every float bit for bit.
    #[test]
    fn valid_messages_round_trip(m in meas(), s in state()) {
        let d: MeasMsg = wire::decode(&wire::encode(&m), "run-1", Some(2)).unwrap();
        prop_assert!(same_bits(d.t_s, m.t_s));
        prop_assert_eq!(d.tick, m.tick);
        prop_assert_eq!(&d.peers, &m.peers);
        match (d.applied, m.applied) {
            (Some(a), Some(b)) => {
                for k in 0..3 {
                    prop_assert!(same_bits(a.force_body_n[k], b.force_body_n[k]));
                    prop_assert!(same_bits(a.torque_body_nm[k], b.torque_body_nm[k]));
                }
            }
            (None, None) => {}
            _ => prop_assert!(false, "applied lost"),
        }
        match (d.measurements.position_m, m.measurements.position_m) {
            (Some(a), Some(b)) => for k in 0..3 { prop_assert!(same_bits(a[k], b[k])); },
            (None, None) => {}
            _ => prop_assert!(false, "position lost"),
        }
        let e: StateMsg = wire::decode(&wire::encode(&s), "run-1", Some(2)).unwrap();
        prop_assert_eq!(e.tick, s.tick);
        prop_assert_eq!(e.t_s.to_bits(), s.t_s.to_bits());
        match (e.state, s.state) {
            (Some(a), Some(b)) => for k in 0..3 {
                prop_assert!(same_bits(a.position_m[k], b.position_m[k]));
                prop_assert!(same_bits(a.velocity_mps[k], b.velocity_mps[k]));
                prop_assert!(same_bits(a.docking_port_m[k], b.docking_port_m[k]));
                prop_assert!(same_bits(a.aim_m[k], b.aim_m[k]));
            },
            (None, None) => {}
            _ => prop_assert!(false, "state lost"),
        }
    }

    /// A valid message is refused on another servicer's key, from another run, or of another
    /// schema version.
    #[test]
    fn the_header_decides(s in state(), key in 0u32..6, v in any::<u16>()) {
        let b = wire::encode(&s);
        if key != 2 {
            prop_assert_eq!(
                wire::decode::<StateMsg>(&b, "run-1", Some(key)).err(),
                Some(Reject::WrongId { key, got: 2 })
            );
        }
        prop_assert_eq!(wire::decode::<StateMsg>(&b, "run-2", Some(2)).err(), Some(Reject::WrongRun));
        if v != SCHEMA_VERSION {
            let old = StateMsg { v, ..s };
            prop_assert_eq!(
                wire::decode::<StateMsg>(&wire::encode(&old), "run-1", Some(2)).err(),
                Some(Reject::Version(v))
            );
        }
    }
}

#[test]
fn a_command_and_the_clock_round_trip() {
    let c = CmdMsg {
        v: SCHEMA_VERSION,
        run: "r".into(),
        id: 3,
        tick: 12,
        t_s: 0.12,
        nav: WireNav::Lost,
        force_body_n: [1.0, 2.0, 3.0],
        torque_body_nm: [-1.0, 0.0, 1e-300],
        report: None,
        events: vec![],
        rejected_nonfinite: 4,
        stats: AgentStats::default(),
    };
    assert_eq!(
        wire::decode::<CmdMsg>(&wire::encode(&c), "r", Some(3)),
        Ok(c)
    );
    let k = ClockMsg {
        v: SCHEMA_VERSION,
        run: "r".into(),
        id: 0,
        tick: 1,
        t_s: 0.01,
        phase: Phase::End,
        pacing: Pacing::Realtime,
    };
    assert_eq!(
        wire::decode::<ClockMsg>(&wire::encode(&k), "r", None),
        Ok(k)
    );
}
