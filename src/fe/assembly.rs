//! Global assembly and invariant checks.

use super::element::{Local8, ShaftMatrices};
use crate::model::{Dir, LooseLaw, Model};
use nalgebra::{DMatrix, DVector};

/// Which stiffness the loose link contributes to the linear matrix K.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkStiffness {
    /// The tight value k_b (a healthy pedestal).
    Tight,
    /// The soft value k_b1 (the pedestal resting on the loosened bolts only).
    Soft,
    /// An explicit value (N/m), e.g. the reference stiffness of the nonlinear solver.
    Reference(f64),
}

/// The loose link as seen by the solvers: its DOF and its piecewise-linear law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LooseLink {
    /// Global DOF index (the pedestal's y).
    pub dof: usize,
    /// Pedestal index.
    pub pedestal: usize,
    /// k_b (N/m).
    pub kb: f64,
    /// k_b1 (N/m).
    pub kb1: f64,
    /// δ1 (m).
    pub delta1: f64,
    /// Law.
    pub law: LooseLaw,
    /// The stiffness this link put into K (N/m).
    pub k_in_matrix: f64,
}

/// An unbalance in global DOFs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnbalanceLoad {
    /// y DOF.
    pub y: usize,
    /// z DOF.
    pub z: usize,
    /// m·r (kg·m).
    pub mr: f64,
    /// Phase (rad).
    pub phase: f64,
}

/// A rotating force of constant magnitude synchronous with the shaft (a fault force on the
/// right-hand side, e.g. misalignment at 2X or a shaft bow at 1X), in global DOFs:
///
/// ```text
/// f_y = A cos(hθ + φ),   f_z = A sin(hθ + φ)      (θ = shaft angle, h = order)
/// phasor at frequency hΩ:  F_y = A e^{iφ},  F_z = −i A e^{iφ}   (f = Re(F e^{ihΩt}))
/// ```
/// Order 0 is a constant (static) force `(A cos φ, A sin φ)`. Unlike the unbalance, the
/// magnitude does not grow with Ω² and has no Ω̇ term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicLoad {
    /// y DOF.
    pub y: usize,
    /// z DOF.
    pub z: usize,
    /// Order h (multiple of the shaft speed); 0 = static.
    pub order: u32,
    /// Amplitude A (N).
    pub amplitude: f64,
    /// Phase φ (rad) relative to the shaft angle.
    pub phase: f64,
}

/// Assembled linear system `M q̈ + (C + Ω G) q̇ + K q = f(t)`, dense.
#[derive(Debug, Clone)]
pub struct System {
    /// Mass matrix (symmetric positive definite).
    pub m: DMatrix<f64>,
    /// Damping matrix (bearings and links).
    pub c: DMatrix<f64>,
    /// Gyroscopic matrix per unit spin speed (skew).
    pub g: DMatrix<f64>,
    /// Stiffness matrix (symmetric unless bearings have cross terms).
    pub k: DMatrix<f64>,
    /// Constant load (gravity), N.
    pub f_static: DVector<f64>,
    /// The loose link, if the model has one.
    pub loose: Option<LooseLink>,
    /// Unbalances.
    pub unbalances: Vec<UnbalanceLoad>,
    /// Synchronous fault forces (empty from [`assemble`]; added by the caller).
    pub harmonic_loads: Vec<HarmonicLoad>,
    /// Half-bandwidth of M, C, G, K.
    pub half_bandwidth: usize,
    /// `(y, z)` global indices of every shaft node, in axial order.
    pub shaft_yz: Vec<(usize, usize)>,
}

/// A broken matrix invariant, naming the entry.
#[derive(Debug, thiserror::Error)]
pub enum AssemblyError {
    /// M is not symmetric positive definite.
    #[error("mass matrix is not positive definite (check masses and inertias near {0})")]
    MassNotPositiveDefinite(String),
    /// A matrix that must be symmetric is not.
    #[error("{matrix} is not symmetric at ({row}, {col})")]
    NotSymmetric {
        /// Which matrix.
        matrix: &'static str,
        /// Row DOF.
        row: String,
        /// Column DOF.
        col: String,
    },
    /// G is not skew-symmetric.
    #[error("gyroscopic matrix is not skew at ({row}, {col})")]
    NotSkew {
        /// Row DOF.
        row: String,
        /// Column DOF.
        col: String,
    },
}

impl AssemblyError {
    /// A matrix check that fails is caused by the rotor data (masses, inertias).
    pub fn is_input(&self) -> bool {
        true
    }
}

fn scatter(target: &mut DMatrix<f64>, idx: &[usize; 8], local: &Local8) {
    for r in 0..8 {
        for c in 0..8 {
            target[(idx[r], idx[c])] += local[r][c];
        }
    }
}

/// Add a 2×2 link block between DOF pairs `a` (e.g. journal [y, z]) and `b` (pedestal [y, z]),
/// or to ground when `b` is `None`: `[[k, −k], [−k, k]]`.
fn add_link(target: &mut DMatrix<f64>, a: [usize; 2], b: Option<[usize; 2]>, k: [[f64; 2]; 2]) {
    for r in 0..2 {
        for c in 0..2 {
            target[(a[r], a[c])] += k[r][c];
            if let Some(b) = b {
                target[(b[r], b[c])] += k[r][c];
                target[(a[r], b[c])] -= k[r][c];
                target[(b[r], a[c])] -= k[r][c];
            }
        }
    }
}

/// Assemble the global matrices of a model.
pub fn assemble(model: &Model, link: LinkStiffness) -> System {
    let n = model.dofs.len();
    let d = &model.dofs;
    let mut m = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let mut g = DMatrix::zeros(n, n);
    let mut k = DMatrix::zeros(n, n);
    for el in &model.elements {
        let mats = ShaftMatrices::of(el);
        let idx: [usize; 8] = std::array::from_fn(|i| {
            let node = el.left + i / 4;
            d.node(node, [Dir::Y, Dir::Z, Dir::ThetaY, Dir::ThetaZ][i % 4])
        });
        let mut mass = mats.mass_translational;
        for (r, row) in mass.iter_mut().enumerate() {
            for (cc, v) in row.iter_mut().enumerate() {
                *v += mats.mass_rotary[r][cc];
            }
        }
        scatter(&mut m, &idx, &ShaftMatrices::local(&mass));
        scatter(&mut k, &idx, &ShaftMatrices::local(&mats.stiffness));
        scatter(
            &mut g,
            &idx,
            &ShaftMatrices::local_gyroscopic(&mats.gyroscopic),
        );
    }
    for disc in &model.discs {
        let (y, z, ty, tz) = (
            d.node(disc.node, Dir::Y),
            d.node(disc.node, Dir::Z),
            d.node(disc.node, Dir::ThetaY),
            d.node(disc.node, Dir::ThetaZ),
        );
        m[(y, y)] += disc.mass;
        m[(z, z)] += disc.mass;
        m[(ty, ty)] += disc.id;
        m[(tz, tz)] += disc.id;
        g[(ty, tz)] += disc.ip;
        g[(tz, ty)] -= disc.ip;
    }
    let mut loose = None;
    for (p, ped) in model.pedestals.iter().enumerate() {
        let (py, pz) = (d.pedestal(p, Dir::Y), d.pedestal(p, Dir::Z));
        m[(py, py)] += ped.mass;
        m[(pz, pz)] += ped.mass;
        k[(pz, pz)] += ped.kz;
        c[(pz, pz)] += ped.cz;
        match ped.looseness {
            None => {
                k[(py, py)] += ped.ky;
                c[(py, py)] += ped.cy;
            }
            Some(l) => {
                let kl = match link {
                    LinkStiffness::Tight => ped.ky,
                    LinkStiffness::Soft => l.kb1,
                    LinkStiffness::Reference(v) => v,
                };
                k[(py, py)] += kl;
                c[(py, py)] += l.cbl;
                if loose.is_none() {
                    loose = Some(LooseLink {
                        dof: py,
                        pedestal: p,
                        kb: ped.ky,
                        kb1: l.kb1,
                        delta1: l.delta1,
                        law: l.law,
                        k_in_matrix: kl,
                    });
                }
            }
        }
    }
    for b in &model.bearings {
        let a = [d.node(b.node, Dir::Y), d.node(b.node, Dir::Z)];
        let other = b
            .pedestal
            .map(|p| [d.pedestal(p, Dir::Y), d.pedestal(p, Dir::Z)]);
        add_link(&mut k, a, other, b.k);
        add_link(&mut c, a, other, b.c);
    }
    let mut f_static = DVector::zeros(n);
    if model.gravity > 0.0 {
        for i in 0..n {
            if let Some(dof) = d.dof(i) {
                if dof.dir == Dir::Y {
                    let row_mass: f64 = (0..n)
                        .filter(|&j| d.dof(j).map(|x| x.dir == Dir::Y).unwrap_or(false))
                        .map(|j| m[(i, j)])
                        .sum();
                    f_static[i] = -model.gravity * row_mass;
                }
            }
        }
    }
    let unbalances = model
        .unbalances
        .iter()
        .map(|u| UnbalanceLoad {
            y: d.node(u.node, Dir::Y),
            z: d.node(u.node, Dir::Z),
            mr: u.mr,
            phase: u.phase,
        })
        .collect();
    let half_bandwidth = [&m, &c, &g, &k]
        .iter()
        .map(|a| bandwidth(a))
        .max()
        .unwrap_or(0);
    System {
        m,
        c,
        g,
        k,
        f_static,
        loose,
        unbalances,
        harmonic_loads: Vec::new(),
        half_bandwidth,
        shaft_yz: (0..d.n_nodes())
            .map(|i| (d.node(i, Dir::Y), d.node(i, Dir::Z)))
            .collect(),
    }
}

/// Largest |i − j| with a non-zero entry.
pub fn bandwidth(a: &DMatrix<f64>) -> usize {
    let mut bw = 0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if a[(i, j)] != 0.0 {
                bw = bw.max(i.abs_diff(j));
            }
        }
    }
    bw
}

impl System {
    /// The system with the listed DOFs held at zero (rows and columns removed), e.g. pinned
    /// or clamped ends for verification against textbook beams. The loose link and
    /// unbalances are dropped when their DOFs are removed; `shaft_yz` keeps the nodes whose
    /// y and z both survive.
    pub fn constrained(&self, fixed: &[usize]) -> Self {
        let n = self.len();
        let keep: Vec<usize> = (0..n).filter(|i| !fixed.contains(i)).collect();
        let new_index = |old: usize| keep.iter().position(|&k| k == old);
        let pick = |a: &DMatrix<f64>| {
            DMatrix::from_fn(keep.len(), keep.len(), |i, j| a[(keep[i], keep[j])])
        };
        let m = pick(&self.m);
        let c = pick(&self.c);
        let g = pick(&self.g);
        let k = pick(&self.k);
        let half_bandwidth = [&m, &c, &g, &k]
            .iter()
            .map(|a| bandwidth(a))
            .max()
            .unwrap_or(0);
        Self {
            f_static: DVector::from_fn(keep.len(), |i, _| self.f_static[keep[i]]),
            loose: self
                .loose
                .and_then(|l| new_index(l.dof).map(|dof| LooseLink { dof, ..l })),
            unbalances: self
                .unbalances
                .iter()
                .filter_map(|u| {
                    Some(UnbalanceLoad {
                        y: new_index(u.y)?,
                        z: new_index(u.z)?,
                        ..*u
                    })
                })
                .collect(),
            harmonic_loads: self
                .harmonic_loads
                .iter()
                .filter_map(|h| {
                    Some(HarmonicLoad {
                        y: new_index(h.y)?,
                        z: new_index(h.z)?,
                        ..*h
                    })
                })
                .collect(),
            shaft_yz: self
                .shaft_yz
                .iter()
                .filter_map(|&(y, z)| Some((new_index(y)?, new_index(z)?)))
                .collect(),
            m,
            c,
            g,
            k,
            half_bandwidth,
        }
    }

    /// A copy with C = 0 (for undamped critical speeds).
    pub fn undamped(&self) -> Self {
        let mut s = self.clone();
        s.c.fill(0.0);
        s
    }

    /// Number of DOFs.
    pub fn len(&self) -> usize {
        self.m.nrows()
    }

    /// True for an empty system.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Unbalance force vector at angle θ, speed Ω and acceleration Ω̇:
    ///
    /// ```text
    /// f_y = m r (Ω² cos(θ+φ) + Ω̇ sin(θ+φ)),   f_z = m r (Ω² sin(θ+φ) − Ω̇ cos(θ+φ))
    /// ```
    pub fn unbalance_force(&self, theta: f64, omega: f64, omega_dot: f64, out: &mut DVector<f64>) {
        out.fill(0.0);
        for u in &self.unbalances {
            let (s, c) = (theta + u.phase).sin_cos();
            out[u.y] += u.mr * (omega * omega * c + omega_dot * s);
            out[u.z] += u.mr * (omega * omega * s - omega_dot * c);
        }
    }

    /// Add the synchronous fault forces at angle θ to `out`: `f_y += A cos(hθ+φ)`,
    /// `f_z += A sin(hθ+φ)` (see [`HarmonicLoad`]).
    pub fn add_harmonic_force(&self, theta: f64, out: &mut DVector<f64>) {
        for h in &self.harmonic_loads {
            let (s, c) = (h.order as f64 * theta + h.phase).sin_cos();
            out[h.y] += h.amplitude * c;
            out[h.z] += h.amplitude * s;
        }
    }

    /// Check M symmetric positive definite, C and (bearings without cross terms) K symmetric,
    /// G skew; tolerance `64·ε·n·‖A‖_max`.
    pub fn check_invariants(&self, model: &Model) -> Result<(), AssemblyError> {
        let n = self.len();
        let d = &model.dofs;
        let tol = |a: &DMatrix<f64>| 64.0 * f64::EPSILON * n as f64 * a.amax();
        let sym = |a: &DMatrix<f64>, name: &'static str| -> Result<(), AssemblyError> {
            let t = tol(a);
            for i in 0..n {
                for j in 0..i {
                    if (a[(i, j)] - a[(j, i)]).abs() > t {
                        return Err(AssemblyError::NotSymmetric {
                            matrix: name,
                            row: d.describe(i),
                            col: d.describe(j),
                        });
                    }
                }
            }
            Ok(())
        };
        sym(&self.m, "mass matrix")?;
        let cross = model
            .bearings
            .iter()
            .any(|b| b.k[0][1] != b.k[1][0] || b.c[0][1] != b.c[1][0]);
        if !cross {
            sym(&self.k, "stiffness matrix")?;
            sym(&self.c, "damping matrix")?;
        }
        let t = tol(&self.g);
        for i in 0..n {
            for j in 0..=i {
                if (self.g[(i, j)] + self.g[(j, i)]).abs() > t {
                    return Err(AssemblyError::NotSkew {
                        row: d.describe(i),
                        col: d.describe(j),
                    });
                }
            }
        }
        if self.m.clone().cholesky().is_none() {
            let worst = (0..n)
                .min_by(|&a, &b| self.m[(a, a)].total_cmp(&self.m[(b, b)]))
                .unwrap_or(0);
            return Err(AssemblyError::MassNotPositiveDefinite(d.describe(worst)));
        }
        Ok(())
    }
}
