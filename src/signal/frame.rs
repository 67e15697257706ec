//! The probe frame: where the two journal probes point, and the rotation of a record into
//! the vertical/horizontal frame the features and models are defined in.
//!
//! A proximity probe at angle a from vertical (+y), positive towards +z, reads the shaft's
//! displacement projected on its axis. Two probes at a₁ ≠ a₂ (mod 180°) span the plane:
//!
//! ```text
//! u₁ = y cos a₁ + z sin a₁             [u₁]   [cos a₁  sin a₁] [y]
//! u₂ = y cos a₂ + z sin a₂             [u₂] = [cos a₂  sin a₂] [z]
//!
//! y = ( sin a₂ · u₁ − sin a₁ · u₂) / D,   z = (−cos a₂ · u₁ + cos a₁ · u₂) / D,
//! D = sin(a₂ − a₁)
//! ```
//! The vertical/horizontal pair is (0°, 90°) (D = 1, the identity); API 670 X/Y probes
//! mounted 45° either side of the vertical are (45°, −45°). The noise of the rotated record
//! grows as 1/|D|, so probes closer than [`MIN_SEPARATION_DEG`] (mod 180°) are refused.

use super::{Channel, Signal, SignalError};

/// Least angle (degrees, mod 180°) between the two probes: at 20° the rotation amplifies
/// the probes' noise by 1/sin 20° ≈ 2.9; closer probes hardly see two directions.
pub const MIN_SEPARATION_DEG: f64 = 20.0;

/// The measuring axes of the first (vertical-role) and second (horizontal-role) channel, in
/// degrees from vertical (+y), positive towards +z. Made by [`ProbeFrame::from_degrees`],
/// which refuses axes that do not span the plane.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProbeFrame {
    /// Axis of the first channel (degrees).
    pub first_deg: f64,
    /// Axis of the second channel (degrees).
    pub second_deg: f64,
}

impl ProbeFrame {
    /// The vertical/horizontal frame of the training machines (0°, 90°).
    pub const VERTICAL_HORIZONTAL: ProbeFrame = ProbeFrame {
        first_deg: 0.0,
        second_deg: 90.0,
    };

    /// API 670 X/Y probes, 45° either side of the vertical (45°, −45°).
    pub const API_670: ProbeFrame = ProbeFrame {
        first_deg: 45.0,
        second_deg: -45.0,
    };

    /// A frame from the two probe angles (degrees from vertical towards +z). Fails when an
    /// angle is not finite or the two axes are less than [`MIN_SEPARATION_DEG`] apart
    /// (mod 180°: a probe and one pointing the opposite way see one direction).
    pub fn from_degrees(first_deg: f64, second_deg: f64) -> Result<Self, SignalError> {
        if !(first_deg.is_finite() && second_deg.is_finite()) {
            return Err(SignalError::Invalid(format!(
                "probe angles must be finite degrees, got {first_deg}, {second_deg}"
            )));
        }
        let sep = (second_deg - first_deg).rem_euclid(180.0);
        let sep = sep.min(180.0 - sep);
        if sep < MIN_SEPARATION_DEG {
            return Err(SignalError::Invalid(format!(
                "probe angles {first_deg}° and {second_deg}° are {sep:.1}° apart (mod 180°): two probes must be at least {MIN_SEPARATION_DEG}° apart to span the plane (90° ideally; API 670 X/Y probes are 45,-45)"
            )));
        }
        Ok(Self {
            first_deg,
            second_deg,
        })
    }

    /// Whether this is the vertical/horizontal frame (to round-off): rotating is then the
    /// identity and is skipped, so the record keeps its bits.
    pub fn is_vertical_horizontal(&self) -> bool {
        let close =
            |a: f64, b: f64| ((a - b).rem_euclid(360.0)).min((b - a).rem_euclid(360.0)) < 1e-9;
        close(self.first_deg, 0.0) && close(self.second_deg, 90.0)
    }

    /// (y, z) of one sample from the two probe readings (module docs).
    pub fn to_vertical_horizontal(&self, u1: f64, u2: f64) -> (f64, f64) {
        let (s1, c1) = self.first_deg.to_radians().sin_cos();
        let (s2, c2) = self.second_deg.to_radians().sin_cos();
        let d = s2 * c1 - c2 * s1;
        ((s2 * u1 - s1 * u2) / d, (-c2 * u1 + c1 * u2) / d)
    }

    /// The two probe readings of a (y, z) displacement: the inverse of
    /// [`ProbeFrame::to_vertical_horizontal`] (for tests and for simulating a probe pair).
    pub fn to_probes(&self, y: f64, z: f64) -> (f64, f64) {
        let (s1, c1) = self.first_deg.to_radians().sin_cos();
        let (s2, c2) = self.second_deg.to_radians().sin_cos();
        (y * c1 + z * s1, y * c2 + z * s2)
    }

    /// `signal` with channels `first` and `second` replaced by the vertical and horizontal
    /// displacement they measure (names, units, other channels and the speed kept).
    pub fn rotate(
        &self,
        signal: &Signal,
        first: usize,
        second: usize,
    ) -> Result<Signal, SignalError> {
        if self.is_vertical_horizontal() {
            return Ok(signal.clone());
        }
        let n = signal.channels().len();
        if first >= n || second >= n || first == second {
            return Err(SignalError::Invalid(format!(
                "probe frame: channels {first} and {second} of a {n}-channel record"
            )));
        }
        let (a, b) = (&signal.channels()[first], &signal.channels()[second]);
        let (mut y, mut z) = (
            Vec::with_capacity(a.samples_m.len()),
            Vec::with_capacity(a.samples_m.len()),
        );
        for (&u1, &u2) in a.samples_m.iter().zip(&b.samples_m) {
            let (v, h) = self.to_vertical_horizontal(u1, u2);
            y.push(v);
            z.push(h);
        }
        let mut y = Some(y);
        let mut z = Some(z);
        let channels = signal
            .channels()
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let samples = if i == first {
                    y.take()
                } else if i == second {
                    z.take()
                } else {
                    None
                };
                match samples {
                    Some(s) => Channel {
                        samples_m: s,
                        ..c.clone()
                    },
                    None => c.clone(),
                }
            })
            .collect();
        let rotated = Signal::new(signal.fs_hz(), signal.t0_s(), channels)?;
        Ok(match signal.speed() {
            Some(s) => rotated.with_speed(*s)?,
            None => rotated,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probes_and_back_are_the_identity_and_close_axes_are_refused() {
        for (a, b) in [(45.0, -45.0), (0.0, 90.0), (30.0, 100.0), (-60.0, 10.0)] {
            let f = ProbeFrame::from_degrees(a, b).unwrap();
            for (y, z) in [(1.0, 0.0), (0.0, 1.0), (0.3, -2.0)] {
                let (u1, u2) = f.to_probes(y, z);
                let (y2, z2) = f.to_vertical_horizontal(u1, u2);
                assert!((y - y2).abs() < 1e-12 && (z - z2).abs() < 1e-12, "{a},{b}");
            }
        }
        // A vertical displacement reads cos 45° on both API probes, a horizontal one ±cos 45°.
        let (u1, u2) = ProbeFrame::API_670.to_probes(1.0, 0.0);
        assert!((u1 - 0.5f64.sqrt()).abs() < 1e-15 && (u2 - 0.5f64.sqrt()).abs() < 1e-15);
        let (u1, u2) = ProbeFrame::API_670.to_probes(0.0, 1.0);
        assert!((u1 - 0.5f64.sqrt()).abs() < 1e-15 && (u2 + 0.5f64.sqrt()).abs() < 1e-15);
        for (a, b) in [(10.0, 10.0), (0.0, 180.0), (0.0, 19.0), (45.0, 225.0 + 5.0)] {
            assert!(ProbeFrame::from_degrees(a, b).is_err(), "{a},{b}");
        }
        assert!(ProbeFrame::from_degrees(f64::NAN, 0.0).is_err());
        assert!(ProbeFrame::from_degrees(0.0, 20.0).is_ok());
        assert!(ProbeFrame::from_degrees(0.0, 90.0)
            .unwrap()
            .is_vertical_horizontal());
        assert!(!ProbeFrame::API_670.is_vertical_horizontal());
    }
}
