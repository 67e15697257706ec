//! The seeded generator of the splits: the crate's SplitMix64 ([`crate::rng::Rng`]).

/// SplitMix64 seeded with the raw seed (`SplitMix64::from_seed`).
pub type SplitMix64 = crate::rng::Rng;
