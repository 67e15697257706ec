//! Finite-element assembly: element matrices scattered into the global
//! [`System`] `{M, C, G, K}` over the model's [`DofMap`](crate::model::DofMap).

mod assembly;
pub mod element;

pub use assembly::*;
