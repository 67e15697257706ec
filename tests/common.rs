//! Shared helpers for the integration tests: spec builders and a seeded RNG.

use rotordx::model::*;

/// SplitMix64: a tiny deterministic generator for seeded property tests.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

pub const STEEL_E: f64 = 2.07e11;
pub const STEEL_NU: f64 = 0.3;
pub const STEEL_RHO: f64 = 7850.0;

/// A uniform shaft of `n_el` elements on two grounded, zero-stiffness bearings at the ends
/// (the tests then constrain DOFs explicitly).
pub fn uniform_shaft(
    length: f64,
    diameter: f64,
    n_el: usize,
    rho: f64,
    kappa: Option<f64>,
) -> RotorSpec {
    let x: Vec<f64> = (0..=n_el)
        .map(|i| length * i as f64 / n_el as f64)
        .collect();
    let bearing = |node: usize| BearingSpec {
        name: None,
        node,
        pedestal: None,
        kyy_n_m: 0.0,
        kzz_n_m: 0.0,
        kyz_n_m: 0.0,
        kzy_n_m: 0.0,
        cyy_ns_m: 0.0,
        czz_ns_m: 0.0,
        cyz_ns_m: 0.0,
        czy_ns_m: 0.0,
    };
    RotorSpec {
        schema_version: 1,
        name: "test shaft".into(),
        description: None,
        materials: vec![MaterialSpec {
            name: "steel".into(),
            youngs_modulus_pa: STEEL_E,
            poisson_ratio: STEEL_NU,
            density_kg_m3: rho,
        }],
        nodes: NodesSpec {
            x_m: x,
            labels: Default::default(),
        },
        shaft: vec![ShaftSegmentSpec {
            from_node: 1,
            to_node: n_el + 1,
            outer_diameter_m: diameter,
            inner_diameter_m: 0.0,
            material: "steel".into(),
            shear_coefficient: kappa,
        }],
        discs: vec![],
        pedestals: vec![],
        bearings: vec![bearing(1), bearing(n_el + 1)],
        unbalances: vec![],
        probes: vec![],
        gravity_m_s2: None,
    }
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
