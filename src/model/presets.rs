//! Built-in rotor presets, compiled into the binary from `models/rotors/*.toml`.
//!
//! `ma2011` is the paper's rotor; the others are the rotor families that generation specs
//! draw machines from (`[[rotor.family]]`, see `datasets/README.md`). Each file's README
//! line in `models/rotors/README.md` says what it represents and lists its critical speeds.

use super::{Model, ModelError, RotorSpec};

/// Names of the available presets, `ma2011` first.
pub const NAMES: &[&str] = &[
    "ma2011",
    "flexible_long",
    "stiff_short",
    "overhung_fan",
    "two_disc",
    "soft_foundation",
    "motor_rolling",
    "blower_flexible",
];

const MA2011: &str = include_str!("../../models/rotors/ma2011.toml");
const FLEXIBLE_LONG: &str = include_str!("../../models/rotors/flexible_long.toml");
const STIFF_SHORT: &str = include_str!("../../models/rotors/stiff_short.toml");
const OVERHUNG_FAN: &str = include_str!("../../models/rotors/overhung_fan.toml");
const TWO_DISC: &str = include_str!("../../models/rotors/two_disc.toml");
const SOFT_FOUNDATION: &str = include_str!("../../models/rotors/soft_foundation.toml");
const MOTOR_ROLLING: &str = include_str!("../../models/rotors/motor_rolling.toml");
const BLOWER_FLEXIBLE: &str = include_str!("../../models/rotors/blower_flexible.toml");

/// The TOML text of a preset.
pub fn text(name: &str) -> Result<&'static str, ModelError> {
    match name {
        "ma2011" => Ok(MA2011),
        "flexible_long" => Ok(FLEXIBLE_LONG),
        "stiff_short" => Ok(STIFF_SHORT),
        "overhung_fan" => Ok(OVERHUNG_FAN),
        "two_disc" => Ok(TWO_DISC),
        "soft_foundation" => Ok(SOFT_FOUNDATION),
        "motor_rolling" => Ok(MOTOR_ROLLING),
        "blower_flexible" => Ok(BLOWER_FLEXIBLE),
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
