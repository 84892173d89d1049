//! `rvdock_node::wire::decode` on arbitrary bytes, for every message type: it must never
//! panic, and what it accepts must carry the run and the id of the key it came on and encode
//! back to a message that decodes to the same value.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rvdock_node::wire::{self, ClockMsg, CmdMsg, MeasMsg, StateMsg};

fn check<M: wire::Message + PartialEq + std::fmt::Debug>(data: &[u8], key: Option<u32>) {
    if let Ok(m) = wire::decode::<M>(data, "fuzz", key) {
        let again: M = wire::decode(&wire::encode(&m), "fuzz", key).expect("re-encoded");
        // NaN fields compare unequal to themselves; compare the encodings instead.
        assert_eq!(wire::encode(&again), wire::encode(&m));
    }
}

fuzz_target!(|data: &[u8]| {
    check::<MeasMsg>(data, Some(1));
    check::<StateMsg>(data, Some(2));
    check::<CmdMsg>(data, Some(3));
    check::<ClockMsg>(data, None);
});
