//! Model artifact loader: any bytes give `Ok` or `Err`, never a panic.
//!
//! Odd first byte: the rest is JSON whose checksum the harness recomputes first, so
//! the fuzzer reaches the shape checks and the smoke prediction behind the checksum.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rotordx::classify::{sha256_tagged, ModelArtifact};

fuzz_target!(|data: &[u8]| {
    let Some((&mode, bytes)) = data.split_first() else {
        return;
    };
    if mode & 1 == 0 {
        let _ = ModelArtifact::from_bytes(bytes, "fuzz.json");
        return;
    }
    let Ok(mut v) = serde_json::from_slice::<serde_json::Value>(bytes) else {
        return;
    };
    let Some(obj) = v.as_object_mut() else {
        return;
    };
    obj.remove("checksum");
    let Ok(canonical) = serde_json::to_vec(&v) else {
        return;
    };
    let sum = sha256_tagged(&canonical);
    if let Some(obj) = v.as_object_mut() {
        obj.insert("checksum".into(), serde_json::Value::String(sum));
    }
    let Ok(file) = serde_json::to_vec(&v) else {
        return;
    };
    let _ = ModelArtifact::from_bytes(&file, "fuzz.json");
});
