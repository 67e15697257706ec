//! Element matrices: Timoshenko shaft element, rigid disc, and two-point links.
//!
//! Each bending plane (x–y with `[y, θy]`, x–z with `[z, θz]`) uses the same 4×4 plane
//! matrices in the local order `[w1, θ1, w2, θ2]`; [`ShaftMatrices::local`] places them into
//! the element's 8 DOFs `[y1, z1, θy1, θz1, y2, z2, θy2, θz2]`.
//!
//! The matrices come from the exact ("interdependent interpolation") Timoshenko shape
//! functions with ξ = x/L and Φ = 12EI/(κGAL²):
//!
//! ```text
//! N_w = 1/(1+Φ) [ 1−3ξ²+2ξ³+Φ(1−ξ),  L(ξ−2ξ²+ξ³+Φ(ξ−ξ²)/2),  3ξ²−2ξ³+Φξ,  L(−ξ²+ξ³−Φ(ξ−ξ²)/2) ]
//! N_θ = 1/(1+Φ) [ 6(ξ²−ξ)/L,  1−4ξ+3ξ²+Φ(1−ξ),  6(ξ−ξ²)/L,  −2ξ+3ξ²+Φξ ]
//! M_t = ∫ ρA N_wᵀN_w dx     M_r = ∫ ρI N_θᵀN_θ dx     G = ∫ 2ρI N_θᵀN_θ dx (plane coupling)
//! K   = ∫ EI N_θ'ᵀN_θ' + κGA (N_w' − N_θ)ᵀ(N_w' − N_θ) dx
//! ```
//! integrated exactly by 4-point Gauss–Legendre quadrature (integrands are polynomials of
//! degree ≤ 6).
//!
//! The gyroscopic matrix G multiplies Ω·q̇ in `M q̈ + (C + ΩG) q̇ + K q = f`; with the spin
//! Ω about +x it couples the planes as `G[θy, θz] = +g`, `G[θz, θy] = −g` (skew).
//!
//! # References
//! Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines* (2010), §5.4;
//! Friedman & Kosmatka, Comput. Struct. 47 (1993) 473–481 (the shape functions).

use crate::model::ShaftElement;

/// A 4×4 matrix in one bending plane, order `[w1, θ1, w2, θ2]`.
pub type Plane = [[f64; 4]; 4];
/// An 8×8 element matrix, order `[y1, z1, θy1, θz1, y2, z2, θy2, θz2]`.
pub type Local8 = [[f64; 8]; 8];

/// Section properties of a hollow circular shaft element.
#[derive(Debug, Clone, Copy)]
pub struct Section {
    /// Area A = π(d_o² − d_i²)/4 (m²).
    pub area: f64,
    /// Second moment I = π(d_o⁴ − d_i⁴)/64 (m⁴).
    pub inertia: f64,
}

impl Section {
    /// Section of a tube with outer diameter `od` and inner diameter `id`.
    pub fn tube(od: f64, id: f64) -> Self {
        let pi = std::f64::consts::PI;
        Self {
            area: pi * (od * od - id * id) / 4.0,
            inertia: pi * (od.powi(4) - id.powi(4)) / 64.0,
        }
    }
}

/// Plane matrices of one Timoshenko element.
#[derive(Debug, Clone, Copy)]
pub struct ShaftMatrices {
    /// Translational mass ∫ρA N_wᵀN_w.
    pub mass_translational: Plane,
    /// Rotary-inertia mass ∫ρI N_θᵀN_θ.
    pub mass_rotary: Plane,
    /// Stiffness (bending + shear).
    pub stiffness: Plane,
    /// Gyroscopic coupling ∫2ρI N_θᵀN_θ.
    pub gyroscopic: Plane,
    /// Shear parameter Φ.
    pub phi: f64,
}

/// Gauss–Legendre nodes and weights on [0, 1], 4 points (exact to degree 7).
const GAUSS4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// Shape functions and their x-derivatives at ξ.
fn shape(xi: f64, l: f64, phi: f64) -> ([f64; 4], [f64; 4], [f64; 4], [f64; 4]) {
    let s = 1.0 / (1.0 + phi);
    let (x2, x3) = (xi * xi, xi * xi * xi);
    let nw = [
        s * (1.0 - 3.0 * x2 + 2.0 * x3 + phi * (1.0 - xi)),
        s * l * (xi - 2.0 * x2 + x3 + 0.5 * phi * (xi - x2)),
        s * (3.0 * x2 - 2.0 * x3 + phi * xi),
        s * l * (-x2 + x3 - 0.5 * phi * (xi - x2)),
    ];
    // d/dx = (1/L) d/dξ
    let dnw = [
        s * (-6.0 * xi + 6.0 * x2 - phi) / l,
        s * (1.0 - 4.0 * xi + 3.0 * x2 + 0.5 * phi * (1.0 - 2.0 * xi)),
        s * (6.0 * xi - 6.0 * x2 + phi) / l,
        s * (-2.0 * xi + 3.0 * x2 - 0.5 * phi * (1.0 - 2.0 * xi)),
    ];
    let nt = [
        s * 6.0 * (x2 - xi) / l,
        s * (1.0 - 4.0 * xi + 3.0 * x2 + phi * (1.0 - xi)),
        s * 6.0 * (xi - x2) / l,
        s * (-2.0 * xi + 3.0 * x2 + phi * xi),
    ];
    let dnt = [
        s * 6.0 * (2.0 * xi - 1.0) / (l * l),
        s * (-4.0 + 6.0 * xi - phi) / l,
        s * 6.0 * (1.0 - 2.0 * xi) / (l * l),
        s * (-2.0 + 6.0 * xi + phi) / l,
    ];
    (nw, dnw, nt, dnt)
}

impl ShaftMatrices {
    /// Matrices of a uniform element from its physical parameters.
    ///
    /// `kappa` is the shear coefficient; `kappa = f64::INFINITY` gives Euler–Bernoulli (Φ = 0).
    pub fn new(length: f64, section: Section, e: f64, g: f64, rho: f64, kappa: f64) -> Self {
        let l = length;
        let (a, i) = (section.area, section.inertia);
        let phi = 12.0 * e * i / (kappa * g * a * l * l);
        let mut mt = [[0.0; 4]; 4];
        let mut mr = [[0.0; 4]; 4];
        let mut k = [[0.0; 4]; 4];
        for &(xi, w) in &GAUSS4 {
            let (nw, dnw, nt, dnt) = shape(xi, l, phi);
            let gamma: [f64; 4] = std::array::from_fn(|j| dnw[j] - nt[j]);
            for r in 0..4 {
                for c in 0..4 {
                    mt[r][c] += w * l * rho * a * nw[r] * nw[c];
                    mr[r][c] += w * l * rho * i * nt[r] * nt[c];
                    let shear = if kappa.is_finite() {
                        kappa * g * a * gamma[r] * gamma[c]
                    } else {
                        0.0
                    };
                    k[r][c] += w * l * (e * i * dnt[r] * dnt[c] + shear);
                }
            }
        }
        let gy = mr.map(|row| row.map(|v| 2.0 * v));
        Self {
            mass_translational: mt,
            mass_rotary: mr,
            stiffness: k,
            gyroscopic: gy,
            phi,
        }
    }

    /// Matrices of a validated model element.
    pub fn of(el: &ShaftElement) -> Self {
        Self::new(
            el.length,
            Section::tube(el.outer_diameter, el.inner_diameter),
            el.material.e,
            el.material.g,
            el.material.rho,
            el.shear_coefficient,
        )
    }

    /// Closed-form Timoshenko stiffness in one plane (an independent check of the quadrature):
    ///
    /// ```text
    /// K = EI/((1+Φ)L³) [ 12   6L        −12  6L
    ///                    6L   (4+Φ)L²   −6L  (2−Φ)L²
    ///                   −12  −6L         12 −6L
    ///                    6L   (2−Φ)L²   −6L  (4+Φ)L² ]
    /// ```
    pub fn closed_form_stiffness(length: f64, ei: f64, phi: f64) -> Plane {
        let l = length;
        let s = ei / ((1.0 + phi) * l * l * l);
        let a = (4.0 + phi) * l * l;
        let b = (2.0 - phi) * l * l;
        [
            [12.0 * s, 6.0 * l * s, -12.0 * s, 6.0 * l * s],
            [6.0 * l * s, a * s, -6.0 * l * s, b * s],
            [-12.0 * s, -6.0 * l * s, 12.0 * s, -6.0 * l * s],
            [6.0 * l * s, b * s, -6.0 * l * s, a * s],
        ]
    }

    /// Place a symmetric plane matrix into both planes of an 8×8 element matrix.
    pub fn local(plane: &Plane) -> Local8 {
        const YP: [usize; 4] = [0, 2, 4, 6];
        const ZP: [usize; 4] = [1, 3, 5, 7];
        let mut out = [[0.0; 8]; 8];
        for r in 0..4 {
            for c in 0..4 {
                out[YP[r]][YP[c]] = plane[r][c];
                out[ZP[r]][ZP[c]] = plane[r][c];
            }
        }
        out
    }

    /// The 8×8 skew gyroscopic matrix: `G[θy_i, θz_j] = g_ij`, `G[θz_i, θy_j] = −g_ij`,
    /// where the plane matrix rows/cols 1 and 3 are the rotations (translations couple too,
    /// through the shape functions, so the full plane matrix is used with y-rows against z-cols).
    pub fn local_gyroscopic(plane: &Plane) -> Local8 {
        const YP: [usize; 4] = [0, 2, 4, 6];
        const ZP: [usize; 4] = [1, 3, 5, 7];
        let mut out = [[0.0; 8]; 8];
        for r in 0..4 {
            for c in 0..4 {
                out[YP[r]][ZP[c]] = plane[r][c];
                out[ZP[r]][YP[c]] = -plane[r][c];
            }
        }
        out
    }
}
