//! Experiment JSON through parsing and validation (grids, budgets, seeds, names; the scenes it
//! names are loaded). Seed corpus: `experiments/*.json`, run from the repository root.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(e) = runner::experiment::Experiment::from_json(text, "fuzz.json", "fuzz") {
        for s in &e.schemes {
            let back = transport::parse_scheme(&s.name).expect("canonical names parse");
            assert_eq!(back.name(), s.name, "canonical names read back");
        }
    }
});
