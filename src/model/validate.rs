//! Validation: [`RotorSpec`] → [`Model`]. Every error names the key path and the constraint.

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::dof::{Dir, DofMap, Point};
use super::spec::*;
use super::ModelError;

/// A validated isotropic material.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name.
    pub name: String,
    /// Young's modulus E (Pa).
    pub e: f64,
    /// Shear modulus G = E / (2(1+ν)) (Pa).
    pub g: f64,
    /// Poisson's ratio ν.
    pub nu: f64,
    /// Density ρ (kg/m³).
    pub rho: f64,
}

/// One Timoshenko shaft element between consecutive nodes `left` and `left + 1` (0-based).
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftElement {
    /// Left node (0-based); the right node is `left + 1`.
    pub left: usize,
    /// Length L (m).
    pub length: f64,
    /// Outer diameter (m).
    pub outer_diameter: f64,
    /// Inner diameter (m).
    pub inner_diameter: f64,
    /// Material.
    pub material: Material,
    /// Shear coefficient κ.
    pub shear_coefficient: f64,
}

/// A rigid disc.
#[derive(Debug, Clone, PartialEq)]
pub struct Disc {
    /// Name.
    pub name: String,
    /// Node (0-based).
    pub node: usize,
    /// Mass (kg).
    pub mass: f64,
    /// Polar inertia I_p (kg·m²).
    pub ip: f64,
    /// Diametral inertia I_d (kg·m²).
    pub id: f64,
}

/// Force law of the loose link (CLI and TOML names: `continuous`, `secant`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum LooseLaw {
    /// Continuous piecewise-linear force: slope k_b below 0, k_b1 on [0, δ1], k_b above δ1.
    Continuous,
    /// The paper's literal Eq. (1), F = k_bl(y)·y: discontinuous at δ1.
    Secant,
}

impl std::str::FromStr for LooseLaw {
    type Err = crate::error::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::spelling::parse(s)
            .ok_or_else(|| {
                format!(
                    "must be {}, got `{s}`",
                    crate::spelling::one_of::<Self>("`")
                )
            })
            .map_err(Into::into)
    }
}

/// Validated looseness of a pedestal's vertical link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Looseness {
    /// k_b1 (N/m).
    pub kb1: f64,
    /// δ1 (m).
    pub delta1: f64,
    /// c_bl (N·s/m).
    pub cbl: f64,
    /// Force law.
    pub law: LooseLaw,
}

/// A pedestal mass on its foundation links.
#[derive(Debug, Clone, PartialEq)]
pub struct Pedestal {
    /// Name.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Vertical foundation stiffness k_b (N/m).
    pub ky: f64,
    /// Horizontal foundation stiffness (N/m).
    pub kz: f64,
    /// Vertical damping of the tight link (N·s/m).
    pub cy: f64,
    /// Horizontal damping (N·s/m).
    pub cz: f64,
    /// Looseness of the vertical link, if any.
    pub looseness: Option<Looseness>,
}

/// A bearing with 8 coefficients; `k[i][j]` is the force in direction i per displacement in j
/// (i, j ∈ {y, z}).
#[derive(Debug, Clone, PartialEq)]
pub struct Bearing {
    /// Name.
    pub name: String,
    /// Journal node (0-based).
    pub node: usize,
    /// Pedestal index, or `None` for ground.
    pub pedestal: Option<usize>,
    /// Stiffness `[[kyy, kyz], [kzy, kzz]]` (N/m).
    pub k: [[f64; 2]; 2],
    /// Damping `[[cyy, cyz], [czy, czz]]` (N·s/m).
    pub c: [[f64; 2]; 2],
}

/// An unbalance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unbalance {
    /// Node (0-based).
    pub node: usize,
    /// m·r (kg·m).
    pub mr: f64,
    /// Phase (rad) from +y towards +z at t = 0.
    pub phase: f64,
}

/// A named output channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// Name.
    pub name: String,
    /// Point.
    pub point: Point,
    /// Direction (`Y` or `Z`).
    pub dir: Dir,
}

/// A validated rotor model: the only input of FE assembly.
#[derive(Debug, Clone)]
pub struct Model {
    /// Name.
    pub name: String,
    /// Node axial positions (m), 0-based.
    pub node_x: Vec<f64>,
    /// Node labels (empty string when none).
    pub node_labels: Vec<String>,
    /// Shaft elements in axial order.
    pub elements: Vec<ShaftElement>,
    /// Discs.
    pub discs: Vec<Disc>,
    /// Pedestals.
    pub pedestals: Vec<Pedestal>,
    /// Bearings.
    pub bearings: Vec<Bearing>,
    /// Unbalances.
    pub unbalances: Vec<Unbalance>,
    /// Probes.
    pub probes: Vec<Probe>,
    /// Gravity (m/s², along −y); 0 = off.
    pub gravity: f64,
    /// The DOF map.
    pub dofs: DofMap,
    /// The spec this model was validated from (kept for provenance and overrides).
    pub spec: RotorSpec,
}

fn invalid(key: impl Into<String>, constraint: impl Into<String>) -> ModelError {
    ModelError::Invalid {
        key: key.into(),
        constraint: constraint.into(),
    }
}

fn positive(key: &str, v: f64, unit: &str) -> Result<f64, ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, format!("must be > 0 {unit}, got {v}")))
    }
}

fn non_negative(key: &str, v: f64, unit: &str) -> Result<f64, ModelError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, format!("must be ≥ 0 {unit}, got {v}")))
    }
}

fn finite(key: &str, v: f64, unit: &str) -> Result<f64, ModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(key, format!("must be finite {unit}, got {v}")))
    }
}

fn node_index(key: &str, node: usize, n_nodes: usize) -> Result<usize, ModelError> {
    if (1..=n_nodes).contains(&node) {
        Ok(node - 1)
    } else {
        Err(invalid(
            key,
            format!("must be a node number in 1..={n_nodes}, got {node}"),
        ))
    }
}

/// Hutchinson's shear coefficient of a hollow circular section (exact for ν, ratio r = d_i/d_o):
///
/// ```text
/// κ = 6 (1+ν)² (1+r²)² / [ (7 + 12ν + 4ν²)(1+r²)² + 4 (5 + 6ν + 2ν²) r² ]
/// ```
/// (Hutchinson 2001, J. Appl. Mech. 68; for a solid circle κ = 6(1+ν)²/(7+12ν+4ν²) ≈ 0.925 at ν = 0.3;
/// Cowper's older 6(1+ν)/(7+6ν) gives 0.886; Hutchinson's comes from 3-D elasticity.)
pub fn hutchinson_shear_coefficient(nu: f64, inner_over_outer: f64) -> f64 {
    let r2 = inner_over_outer * inner_over_outer;
    let a = (1.0 + r2) * (1.0 + r2);
    6.0 * (1.0 + nu) * (1.0 + nu) * a
        / ((7.0 + 12.0 * nu + 4.0 * nu * nu) * a + 4.0 * (5.0 + 6.0 * nu + 2.0 * nu * nu) * r2)
}

impl RotorSpec {
    /// Check every constraint and build the [`Model`]. The only way to a `Model`.
    pub fn validate(&self) -> Result<Model, ModelError> {
        if self.schema_version != SCHEMA_VERSION {
            return Err(invalid(
                "schema_version",
                format!("must be {SCHEMA_VERSION}, got {}", self.schema_version),
            ));
        }
        // Materials.
        let mut materials = Vec::new();
        for (i, m) in self.materials.iter().enumerate() {
            let k = |f: &str| format!("materials[{i}].{f}");
            let e = positive(&k("youngs_modulus_pa"), m.youngs_modulus_pa, "Pa")?;
            let rho = positive(&k("density_kg_m3"), m.density_kg_m3, "kg/m³")?;
            let nu = m.poisson_ratio;
            if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
                return Err(invalid(
                    k("poisson_ratio"),
                    format!("must be in (-1, 0.5), got {nu}"),
                ));
            }
            if materials.iter().any(|x: &Material| x.name == m.name) {
                return Err(invalid(
                    k("name"),
                    format!("duplicate material `{}`", m.name),
                ));
            }
            materials.push(Material {
                name: m.name.clone(),
                e,
                g: e / (2.0 * (1.0 + nu)),
                nu,
                rho,
            });
        }
        // Nodes.
        let x = &self.nodes.x_m;
        if x.len() < 2 {
            return Err(invalid(
                "nodes.x_m",
                format!("must list at least 2 nodes, got {}", x.len()),
            ));
        }
        for (i, v) in x.iter().enumerate() {
            finite(&format!("nodes.x_m[{i}]"), *v, "m")?;
            let prev = i.checked_sub(1).and_then(|p| x.get(p));
            if let Some(prev) = prev.filter(|&&p| *v <= p) {
                return Err(invalid(
                    format!("nodes.x_m[{i}]"),
                    format!(
                        "must be > nodes.x_m[{}] = {prev} m (strictly increasing), got {v}",
                        i - 1,
                    ),
                ));
            }
        }
        let n_nodes = x.len();
        let mut node_labels = vec![String::new(); n_nodes];
        for (key, label) in &self.nodes.labels {
            let n: usize = key
                .parse()
                .map_err(|_| invalid(format!("nodes.labels.{key}"), "key must be a node number"))?;
            let n = node_index(&format!("nodes.labels.{key}"), n, n_nodes)?;
            if let Some(slot) = node_labels.get_mut(n) {
                *slot = label.clone();
            }
        }
        // Shaft elements.
        let mut covered = vec![false; n_nodes - 1];
        let mut elements = Vec::new();
        for (i, s) in self.shaft.iter().enumerate() {
            let k = |f: &str| format!("shaft[{i}].{f}");
            let a = node_index(&k("from_node"), s.from_node, n_nodes)?;
            let b = node_index(&k("to_node"), s.to_node, n_nodes)?;
            if b <= a {
                return Err(invalid(
                    k("to_node"),
                    format!("must be > from_node = {}, got {}", s.from_node, s.to_node),
                ));
            }
            let od = positive(&k("outer_diameter_m"), s.outer_diameter_m, "m")?;
            let id = non_negative(&k("inner_diameter_m"), s.inner_diameter_m, "m")?;
            if id >= od {
                return Err(invalid(
                    k("inner_diameter_m"),
                    format!("must be < outer_diameter_m = {od} m, got {id}"),
                ));
            }
            let mat = materials
                .iter()
                .find(|m| m.name == s.material)
                .ok_or_else(|| {
                    invalid(
                        k("material"),
                        format!("names no material in [[materials]], got `{}`", s.material),
                    )
                })?
                .clone();
            let kappa = match s.shear_coefficient {
                Some(v) => {
                    if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                        return Err(invalid(
                            k("shear_coefficient"),
                            format!("must be in (0, 1], got {v}"),
                        ));
                    }
                    v
                }
                None => hutchinson_shear_coefficient(mat.nu, id / od),
            };
            for left in a..b {
                // `node_index` checked a < b < n_nodes, so both lookups succeed.
                let (Some(cov), Some(&x_left), Some(&x_right)) =
                    (covered.get_mut(left), x.get(left), x.get(left + 1))
                else {
                    return Err(invalid(k("to_node"), "node out of range"));
                };
                if *cov {
                    return Err(invalid(
                        k("from_node"),
                        format!(
                            "overlaps another segment at element {}–{}",
                            left + 1,
                            left + 2
                        ),
                    ));
                }
                *cov = true;
                elements.push(ShaftElement {
                    left,
                    length: x_right - x_left,
                    outer_diameter: od,
                    inner_diameter: id,
                    material: mat.clone(),
                    shear_coefficient: kappa,
                });
            }
        }
        if let Some(gap) = covered.iter().position(|c| !c) {
            return Err(invalid(
                "shaft",
                format!(
                    "must cover every node pair; element {}–{} is missing",
                    gap + 1,
                    gap + 2
                ),
            ));
        }
        elements.sort_by_key(|e| e.left);
        // Discs.
        let mut discs = Vec::new();
        for (i, d) in self.discs.iter().enumerate() {
            let k = |f: &str| format!("discs[{i}].{f}");
            discs.push(Disc {
                name: d.name.clone().unwrap_or_else(|| format!("disc {}", i + 1)),
                node: node_index(&k("node"), d.node, n_nodes)?,
                mass: positive(&k("mass_kg"), d.mass_kg, "kg")?,
                ip: non_negative(&k("polar_inertia_kg_m2"), d.polar_inertia_kg_m2, "kg·m²")?,
                id: non_negative(
                    &k("diametral_inertia_kg_m2"),
                    d.diametral_inertia_kg_m2,
                    "kg·m²",
                )?,
            });
        }
        // Pedestals.
        let mut pedestals = Vec::new();
        for (i, p) in self.pedestals.iter().enumerate() {
            let k = |f: &str| format!("pedestals[{i}].{f}");
            if pedestals.iter().any(|x: &Pedestal| x.name == p.name) {
                return Err(invalid(
                    k("name"),
                    format!("duplicate pedestal `{}`", p.name),
                ));
            }
            let ky = positive(&k("ky_n_m"), p.ky_n_m, "N/m")?;
            let looseness = match &p.looseness {
                None => None,
                Some(l) => {
                    let kb1 = positive(&k("looseness.kb1_n_m"), l.kb1_n_m, "N/m")?;
                    if kb1 > ky {
                        return Err(invalid(
                            k("looseness.kb1_n_m"),
                            format!("must be ≤ ky_n_m = {ky} N/m (k_b1 ≤ k_b), got {kb1}"),
                        ));
                    }
                    let law = match &l.law {
                        None => LooseLaw::Continuous,
                        Some(s) => s.parse().map_err(|m: crate::error::UnknownName| {
                            invalid(k("looseness.law"), m.0)
                        })?,
                    };
                    Some(Looseness {
                        kb1,
                        delta1: positive(&k("looseness.delta1_m"), l.delta1_m, "m")?,
                        cbl: non_negative(&k("looseness.cbl_ns_m"), l.cbl_ns_m, "N·s/m")?,
                        law,
                    })
                }
            };
            pedestals.push(Pedestal {
                name: p.name.clone(),
                mass: positive(&k("mass_kg"), p.mass_kg, "kg")?,
                ky,
                kz: positive(&k("kz_n_m"), p.kz_n_m, "N/m")?,
                cy: non_negative(&k("cy_ns_m"), p.cy_ns_m, "N·s/m")?,
                cz: non_negative(&k("cz_ns_m"), p.cz_ns_m, "N·s/m")?,
                looseness,
            });
        }
        let pedestal_by_name = |key: String, name: &str| {
            pedestals
                .iter()
                .position(|p| p.name == name)
                .ok_or_else(|| {
                    invalid(
                        key,
                        format!("names no pedestal in [[pedestals]], got `{name}`"),
                    )
                })
        };
        // Bearings.
        let mut bearings = Vec::new();
        let mut pedestal_after = vec![None; pedestals.len()];
        for (i, b) in self.bearings.iter().enumerate() {
            let k = |f: &str| format!("bearings[{i}].{f}");
            let node = node_index(&k("node"), b.node, n_nodes)?;
            let pedestal = match &b.pedestal {
                None => None,
                Some(name) => Some(pedestal_by_name(k("pedestal"), name)?),
            };
            if let Some(slot) = pedestal.and_then(|p| pedestal_after.get_mut(p)) {
                if slot.is_none() {
                    *slot = Some(node);
                }
            }
            let kk = [
                [
                    non_negative(&k("kyy_n_m"), b.kyy_n_m, "N/m")?,
                    finite(&k("kyz_n_m"), b.kyz_n_m, "N/m")?,
                ],
                [
                    finite(&k("kzy_n_m"), b.kzy_n_m, "N/m")?,
                    non_negative(&k("kzz_n_m"), b.kzz_n_m, "N/m")?,
                ],
            ];
            let cc = [
                [
                    non_negative(&k("cyy_ns_m"), b.cyy_ns_m, "N·s/m")?,
                    finite(&k("cyz_ns_m"), b.cyz_ns_m, "N·s/m")?,
                ],
                [
                    finite(&k("czy_ns_m"), b.czy_ns_m, "N·s/m")?,
                    non_negative(&k("czz_ns_m"), b.czz_ns_m, "N·s/m")?,
                ],
            ];
            bearings.push(Bearing {
                name: b
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("bearing {}", i + 1)),
                node,
                pedestal,
                k: kk,
                c: cc,
            });
        }
        for (i, (p, after)) in pedestals.iter().zip(&pedestal_after).enumerate() {
            if after.is_none() {
                return Err(invalid(
                    format!("pedestals[{i}]"),
                    format!("pedestal `{}` carries no bearing", p.name),
                ));
            }
        }
        if bearings.is_empty() {
            return Err(invalid(
                "bearings",
                "must list at least one bearing (a free rotor cannot be simulated)",
            ));
        }
        // Unbalances.
        let mut unbalances = Vec::new();
        for (i, u) in self.unbalances.iter().enumerate() {
            let k = |f: &str| format!("unbalances[{i}].{f}");
            unbalances.push(Unbalance {
                node: node_index(&k("node"), u.node, n_nodes)?,
                mr: non_negative(&k("mr_kg_m"), u.mr_kg_m, "kg·m")?,
                phase: finite(&k("phase_rad"), u.phase_rad, "rad")?,
            });
        }
        // Probes.
        let mut probes = Vec::new();
        for (i, p) in self.probes.iter().enumerate() {
            let k = |f: &str| format!("probes[{i}].{f}");
            let dir = match p.dir.as_str() {
                "y" => Dir::Y,
                "z" => Dir::Z,
                other => {
                    return Err(invalid(
                        k("dir"),
                        format!("must be `y` or `z`, got `{other}`"),
                    ))
                }
            };
            let point = match (&p.node, &p.pedestal) {
                (Some(n), None) => Point::Node(node_index(&k("node"), *n, n_nodes)?),
                (None, Some(name)) => Point::Pedestal(pedestal_by_name(k("pedestal"), name)?),
                _ => {
                    return Err(invalid(
                        format!("probes[{i}]"),
                        "must give exactly one of `node` and `pedestal`",
                    ))
                }
            };
            if probes.iter().any(|x: &Probe| x.name == p.name) {
                return Err(invalid(k("name"), format!("duplicate probe `{}`", p.name)));
            }
            if p.name.is_empty()
                || !p
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                return Err(invalid(
                    k("name"),
                    format!(
                        "must be non-empty ASCII letters, digits or `_`, got `{}`",
                        p.name
                    ),
                ));
            }
            probes.push(Probe {
                name: p.name.clone(),
                point,
                dir,
            });
        }
        let gravity = non_negative("gravity_m_s2", self.gravity_m_s2.unwrap_or(0.0), "m/s²")?;
        let dofs = DofMap::new(
            n_nodes,
            &pedestal_after,
            node_labels.clone(),
            pedestals.iter().map(|p| p.name.clone()).collect(),
        );
        Ok(Model {
            name: self.name.clone(),
            node_x: x.clone(),
            node_labels,
            elements,
            discs,
            pedestals,
            bearings,
            unbalances,
            probes,
            gravity,
            dofs,
            spec: self.clone(),
        })
    }
}

impl Model {
    /// Index of a probe by name.
    pub fn probe(&self, name: &str) -> Option<usize> {
        self.probes.iter().position(|p| p.name == name)
    }

    /// Global DOF index of a probe.
    pub fn probe_dof(&self, probe: &Probe) -> usize {
        self.dofs.index(super::Dof {
            point: probe.point,
            dir: probe.dir,
        })
    }
}
