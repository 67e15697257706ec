//! The vector's serde form: the features as an ordered JSON object, checked against
//! this feature set on reading.

use super::{FeatureError, FeatureVector, FEATURES, FEATURE_SET_VERSION};
use crate::signal::{MotionReport, RotorSpeed};
use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The features as an ordered JSON object.
struct OrderedFeatures(Vec<(String, Option<f64>)>);

impl Serialize for OrderedFeatures {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for OrderedFeatures {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OrderedFeatures;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an object of feature name → number or null")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, Option<f64>>()? {
                    out.push((k, v));
                }
                Ok(OrderedFeatures(out))
            }
        }
        d.deserialize_map(V)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Repr {
    feature_set_version: u32,
    speed: RotorSpeed,
    motion: MotionReport,
    revolutions: usize,
    samples_per_rev: usize,
    y_channel: String,
    z_channel: Option<String>,
    features: OrderedFeatures,
}

impl Serialize for FeatureVector {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut motion = self.motion.clone();
        if !motion.k01.is_finite() {
            motion.k01 = 0.0;
        }
        if !motion.return_ratio.is_finite() {
            motion.return_ratio = f64::MAX;
        }
        Repr {
            feature_set_version: FEATURE_SET_VERSION,
            speed: self.speed,
            motion,
            revolutions: self.revolutions,
            samples_per_rev: self.samples_per_rev,
            y_channel: self.y_channel.clone(),
            z_channel: self.z_channel.clone(),
            features: OrderedFeatures(self.iter().map(|(k, v)| (k.to_string(), v)).collect()),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for FeatureVector {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let r = Repr::deserialize(d)?;
        FeatureVector::try_from(r).map_err(serde::de::Error::custom)
    }
}

impl TryFrom<Repr> for FeatureVector {
    type Error = FeatureError;
    fn try_from(r: Repr) -> Result<Self, FeatureError> {
        if r.feature_set_version != FEATURE_SET_VERSION {
            return Err(FeatureError::Mismatch(format!(
                "feature set version {} (this build: {FEATURE_SET_VERSION})",
                r.feature_set_version
            )));
        }
        if r.features.0.len() != FEATURES.len() {
            return Err(FeatureError::Mismatch(format!(
                "{} features, expected {}",
                r.features.0.len(),
                FEATURES.len()
            )));
        }
        let mut values = Vec::with_capacity(FEATURES.len());
        for (i, ((k, v), d)) in r.features.0.iter().zip(FEATURES).enumerate() {
            if k != d.name {
                return Err(FeatureError::Mismatch(format!(
                    "feature {i} is `{k}`, expected `{}`",
                    d.name
                )));
            }
            values.push(v.unwrap_or(f64::NAN));
        }
        Ok(FeatureVector {
            values,
            speed: r.speed,
            motion: r.motion,
            revolutions: r.revolutions,
            samples_per_rev: r.samples_per_rev,
            y_channel: r.y_channel,
            z_channel: r.z_channel,
        })
    }
}
