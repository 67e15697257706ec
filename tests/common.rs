//! Shared helpers for the integration tests: spec builders.

use rotordx::model::*;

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
