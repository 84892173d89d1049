//! The scenario loader must never panic, and every accepted file must write itself back as
//! TOML that loads to the same scenario.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rvdock::scenario::Scenario;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(sc) = Scenario::from_toml_str(text, Path::new("fuzz.toml")) {
        let back = sc.try_to_toml().expect("an accepted scenario writes as TOML");
        let again = Scenario::from_toml_str(&back, Path::new("fuzz.toml"))
            .expect("the written form loads");
        assert_eq!(again.servicers, sc.servicers);
        assert_eq!(again.controller, sc.controller);
    }
});
