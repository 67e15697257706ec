//! Signal CSV reader: any bytes, with and without a unit override, give `Ok` or `Err`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rotordx::signal::{read_csv, LengthUnit, ReadOptions};

fuzz_target!(|data: &[u8]| {
    // The first byte picks the options, the rest is the file.
    let Some((&mode, bytes)) = data.split_first() else {
        return;
    };
    let unit = match mode % 4 {
        0 => None,
        1 => Some(LengthUnit::Um),
        2 => Some(LengthUnit::Mm),
        _ => Some(LengthUnit::M),
    };
    let opts = ReadOptions {
        unit,
        ..ReadOptions::default()
    };
    if let Ok(signal) = read_csv(bytes, "fuzz.csv", &opts) {
        // A signal that loaded is usable: finite samples, positive rate.
        assert!(signal.fs_hz().is_finite() && signal.fs_hz() > 0.0);
        for c in signal.channels() {
            assert!(c.samples_m.iter().all(|v| v.is_finite()));
        }
    }
});
