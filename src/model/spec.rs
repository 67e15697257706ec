//! The raw rotor specification: a one-to-one mirror of the hand-written TOML file.
//!
//! Nothing here is checked beyond TOML syntax and key names (`deny_unknown_fields`);
//! [`RotorSpec::validate`](crate::model::RotorSpec::validate) is the only way to a
//! [`Model`](crate::model::Model). Units are SI or named in the key (`_m`, `_kg`, `_n_m`).

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Current (and only) schema version of rotor files.
pub const SCHEMA_VERSION: u32 = 1;

/// A rotor file as written by a person.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// Must equal [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Short identifier of the rotor.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Named materials referenced by shaft segments.
    pub materials: Vec<MaterialSpec>,
    /// Node positions and labels.
    pub nodes: NodesSpec,
    /// Shaft segments (each expands into one element per consecutive node pair).
    pub shaft: Vec<ShaftSegmentSpec>,
    /// Rigid discs.
    #[serde(default)]
    pub discs: Vec<DiscSpec>,
    /// Pedestal masses on foundation links.
    #[serde(default)]
    pub pedestals: Vec<PedestalSpec>,
    /// Bearings between a journal node and a pedestal (or ground).
    #[serde(default)]
    pub bearings: Vec<BearingSpec>,
    /// Unbalance masses.
    #[serde(default)]
    pub unbalances: Vec<UnbalanceSpec>,
    /// Named output channels.
    #[serde(default)]
    pub probes: Vec<ProbeSpec>,
    /// Gravity along −y (m/s²); 0 or absent means off.
    #[serde(default)]
    pub gravity_m_s2: Option<f64>,
}

/// An isotropic linear-elastic material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Name referenced by `shaft[].material`.
    pub name: String,
    /// Young's modulus E (Pa).
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν (−); G = E / (2(1+ν)).
    pub poisson_ratio: f64,
    /// Density ρ (kg/m³).
    pub density_kg_m3: f64,
}

/// Node positions along the shaft axis x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodesSpec {
    /// Axial positions (m), node 1 first, strictly increasing.
    pub x_m: Vec<f64>,
    /// Optional labels keyed by 1-based node number (as a string key in TOML).
    #[serde(default)]
    pub labels: BTreeMap<String, String>,
}

/// A shaft segment of constant cross-section from `from_node` to `to_node` (1-based).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftSegmentSpec {
    /// First node (1-based).
    pub from_node: usize,
    /// Last node (1-based), greater than `from_node`.
    pub to_node: usize,
    /// Outer diameter (m).
    pub outer_diameter_m: f64,
    /// Inner (bore) diameter (m); 0 for a solid shaft.
    #[serde(default)]
    pub inner_diameter_m: f64,
    /// Material name.
    pub material: String,
    /// Timoshenko shear coefficient κ; default: Hutchinson's value for a (hollow) circle.
    #[serde(default)]
    pub shear_coefficient: Option<f64>,
}

/// A rigid disc at a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    /// Name for reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Node (1-based).
    pub node: usize,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Polar moment of inertia I_p (kg·m²).
    pub polar_inertia_kg_m2: f64,
    /// Diametral moment of inertia I_d (kg·m²).
    pub diametral_inertia_kg_m2: f64,
}

/// A pedestal mass on foundation links in y and z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PedestalSpec {
    /// Name referenced by bearings and probes.
    pub name: String,
    /// Pedestal mass (kg).
    pub mass_kg: f64,
    /// Vertical foundation stiffness k_b (N/m).
    pub ky_n_m: f64,
    /// Horizontal foundation stiffness (N/m).
    pub kz_n_m: f64,
    /// Vertical foundation damping of the tight link (N·s/m).
    pub cy_ns_m: f64,
    /// Horizontal foundation damping (N·s/m).
    pub cz_ns_m: f64,
    /// Optional loose vertical link replacing the tight one.
    #[serde(default)]
    pub looseness: Option<LoosenessSpec>,
}

/// Piecewise-linear loose vertical link (paper Eq. 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoosenessSpec {
    /// Stiffness of the non-loosened bolts k_b1 (N/m), active on 0 ≤ y ≤ δ1.
    pub kb1_n_m: f64,
    /// Looseness clearance δ1 (m).
    pub delta1_m: f64,
    /// Damping of the loose link c_bl (N·s/m); replaces `cy_ns_m`.
    pub cbl_ns_m: f64,
    /// Force law: `continuous` (default) or `secant`.
    #[serde(default)]
    pub law: Option<String>,
}

/// An 8-coefficient bearing between a journal node and a pedestal (or ground).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingSpec {
    /// Name for reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Journal node (1-based).
    pub node: usize,
    /// Pedestal name; absent means the bearing is grounded.
    #[serde(default)]
    pub pedestal: Option<String>,
    /// k_yy (N/m).
    pub kyy_n_m: f64,
    /// k_zz (N/m).
    pub kzz_n_m: f64,
    /// k_yz (N/m), force in y per displacement in z.
    #[serde(default)]
    pub kyz_n_m: f64,
    /// k_zy (N/m).
    #[serde(default)]
    pub kzy_n_m: f64,
    /// c_yy (N·s/m).
    pub cyy_ns_m: f64,
    /// c_zz (N·s/m).
    pub czz_ns_m: f64,
    /// c_yz (N·s/m).
    #[serde(default)]
    pub cyz_ns_m: f64,
    /// c_zy (N·s/m).
    #[serde(default)]
    pub czy_ns_m: f64,
}

/// An unbalance m·r at a node, rotating with the shaft.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnbalanceSpec {
    /// Node (1-based).
    pub node: usize,
    /// Unbalance moment m·r (kg·m).
    pub mr_kg_m: f64,
    /// Phase (rad) of the unbalance at t = 0, measured from +y towards +z.
    #[serde(default)]
    pub phase_rad: f64,
}

/// A named output channel: a shaft node or a pedestal, in y or z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// Channel name (used in CSV headers as `<name>_um`).
    pub name: String,
    /// Shaft node (1-based); exactly one of `node` and `pedestal`.
    #[serde(default)]
    pub node: Option<usize>,
    /// Pedestal name.
    #[serde(default)]
    pub pedestal: Option<String>,
    /// `y` or `z`.
    pub dir: String,
}
