//! Generation spec loader: TOML text → validated `GenerationSpec`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rotordx::dataset::GenerationSpec;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = GenerationSpec::from_toml_str(text, "fuzz.toml");
});
