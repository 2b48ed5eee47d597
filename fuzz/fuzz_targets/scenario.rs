//! Arbitrary bytes, read as UTF-8, into the scenario parser: the text up to a line `--set` is
//! a scenario file, each line after it a `--set key.path=value` override. Every input must
//! be accepted or refused with an error; a panic, an abort or running out of memory is a
//! finding (libFuzzer saves the input under fuzz/artifacts/scenario/).

#![no_main]

use libfuzzer_sys::fuzz_target;
use space_elevator::scenario::{Override, Scenario};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (doc, sets) = text.split_once("\n--set\n").unwrap_or((text, ""));
    let mut overrides = Vec::new();
    for line in sets.lines() {
        match Override::parse(line) {
            Ok(o) => overrides.push(o),
            Err(e) => {
                let _ = e.to_string();
            }
        }
    }
    if let Err(e) = Scenario::from_toml(doc, "fuzz", &overrides) {
        let _ = e.to_string();
    }
});

