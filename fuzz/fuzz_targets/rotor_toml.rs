//! Rotor model loader: TOML text → `RotorSpec` → validated `Model`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rotordx::model::RotorSpec;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(spec) = RotorSpec::from_toml_str(text, "fuzz.toml") {
        let _ = spec.validate();
    }
});
