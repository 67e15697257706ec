//! Built-in rotor presets, compiled into the binary from `models/rotors/*.toml`.

use super::{Model, ModelError, RotorSpec};

/// Names of the available presets.
pub const NAMES: &[&str] = &["ma2011"];

const MA2011: &str = include_str!("../../models/rotors/ma2011.toml");

/// The TOML text of a preset.
pub fn text(name: &str) -> Result<&'static str, ModelError> {
    match name {
        "ma2011" => Ok(MA2011),
        other => Err(ModelError::UnknownPreset(other.to_string())),
    }
}

/// The spec of a preset.
pub fn spec(name: &str) -> Result<RotorSpec, ModelError> {
    RotorSpec::from_toml_str(text(name)?, &format!("<preset {name}>"))
}

/// The reconstructed rotor of Ma, Zhao, Teng & Wen (2011), validated.
///
/// # References
/// Ma H. et al., Shock and Vibration 18 (2011); reconstruction in `models/rotors/README.md`.
pub fn ma2011() -> Model {
    // The embedded file is tested; failing here is a build defect, not user input.
    spec("ma2011")
        .and_then(|s| s.validate())
        .expect("embedded preset ma2011 is valid")
}
