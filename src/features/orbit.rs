//! Orbit shape descriptors of a (y, z) trajectory.
//!
//! ```text
//! 1X phasors (cosine phase):  y = Re(c_y e^{jθ}),  z = Re(c_z e^{jθ})
//! y + jz = F e^{jθ} + B e^{−jθ},   F = (c_y + j c_z)/2,   B = (conj c_y + j conj c_z)/2
//! semi-major a = |F| + |B|,  semi-minor b = ||F| − |B||,  ellipticity = b/a
//! inclination ψ = (arg F + arg B)/2  mod π   (major axis, from +y towards +z)
//! precession = sign(|F| − |B|)   (+1 forward: from +y towards +z, the spin direction)
//!
//! trajectory (y_m, z_m) centred on its mean, m = 0..R·M−1 (cyclic):
//! h_m      = y_m z_{m+1} − y_{m+1} z_m               (∝ y·ż − z·ẏ)
//! area     = ½ Σ h_m / R                              (signed, per revolution; πab for an ellipse)
//! figure-8 = 1 − |Σ h_m| / Σ |h_m|                     (0 for a convex orbit, 1 for an '8')
//! loops    = (sign changes of h, hysteresis ±5 % of max|h|) / (2R)
//! PCA aspect = √(λ_min/λ_max) of the 2×2 covariance of (y, z)
//! ```

use crate::signal::reduce;
use num_complex::Complex64;

/// The 1X ellipse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    /// a (m).
    pub semi_major: f64,
    /// b (m).
    pub semi_minor: f64,
    /// b/a ∈ [0, 1] (0 when a = 0).
    pub ellipticity: f64,
    /// ψ ∈ [0, π) rad.
    pub inclination: f64,
    /// +1 forward, −1 backward, 0 straight line (or no motion).
    pub precession: f64,
}

/// The 1X ellipse from the cosine phasors of y and z at 1X.
pub fn ellipse(cy: Complex64, cz: Complex64) -> Ellipse {
    let j = Complex64::new(0.0, 1.0);
    let f = 0.5 * (cy + j * cz);
    let b = 0.5 * (cy.conj() + j * cz.conj());
    let (rf, rb) = (f.norm(), b.norm());
    let a = rf + rb;
    let minor = (rf - rb).abs();
    let mut psi = 0.5 * (f.arg() + b.arg());
    psi = psi.rem_euclid(std::f64::consts::PI);
    if psi >= std::f64::consts::PI {
        psi = 0.0;
    }
    let eps = 1e-9 * a;
    let precession = if rf - rb > eps {
        1.0
    } else if rb - rf > eps {
        -1.0
    } else {
        0.0
    };
    Ellipse {
        semi_major: a,
        semi_minor: minor,
        ellipticity: super::waveform::ratio(minor, a),
        inclination: psi,
        precession,
    }
}

/// Shape descriptors of the whole trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// Signed area per revolution (m²), > 0 for forward precession.
    pub area: f64,
    /// √(λ_min/λ_max).
    pub pca_aspect: f64,
    /// Inner loops per revolution.
    pub loops: f64,
    /// '8'-shape indicator ∈ [0, 1].
    pub figure8: f64,
}

/// Shape descriptors of a cyclic trajectory of `revolutions` revolutions.
pub fn shape(y: &[f64], z: &[f64], revolutions: usize) -> Shape {
    let n = y.len().min(z.len());
    let mean = |x: &[f64]| reduce::sum(&x[..n]) / n.max(1) as f64;
    shape_in(y, z, revolutions, (mean(y), mean(z)))
}

/// [`shape`] with the means of `y` and `z` given (over their common length).
pub(crate) fn shape_in(y: &[f64], z: &[f64], revolutions: usize, (my, mz): (f64, f64)) -> Shape {
    let n = y.len().min(z.len());
    let zero = Shape {
        area: 0.0,
        pca_aspect: 0.0,
        loops: 0.0,
        figure8: 0.0,
    };
    if n < 3 || revolutions == 0 {
        return zero;
    }
    let (y, z) = (&y[..n], &z[..n]);
    // h_m = y'_m z'_{m+1} − y'_{m+1} z'_m on the centred orbit, cyclic (m = n−1 wraps to 0).
    let h_of = |m: usize, k: usize| (y[m] - my) * (z[k] - mz) - (y[k] - my) * (z[m] - mz);
    // Sums in four interleaved lanes (fixed order, [`crate::signal::reduce`]):
    // [Σy'², Σz'², Σy'z', Σh, Σ|h|] × lane, and max|h| per lane.
    let mut acc = [[0.0f64; 4]; 5];
    let mut hmax = [0.0f64; 4];
    let mut add = |lane: usize, (a, b): (f64, f64), (a1, b1): (f64, f64)| {
        let h = a * b1 - a1 * b;
        acc[0][lane] += a * a;
        acc[1][lane] += b * b;
        acc[2][lane] += a * b;
        acc[3][lane] += h;
        acc[4][lane] += h.abs();
        hmax[lane] = hmax[lane].max(h.abs());
    };
    let at = |m: usize| (y[m] - my, z[m] - mz);
    let body = n - 1; // points m with m + 1 < n; the last one wraps to 0
    let blocks = body / 4;
    for blk in 0..blocks {
        let m0 = 4 * blk;
        let (yb, zb) = (&y[m0..m0 + 5], &z[m0..m0 + 5]);
        let p: [(f64, f64); 5] = std::array::from_fn(|j| (yb[j] - my, zb[j] - mz));
        for lane in 0..4 {
            add(lane, p[lane], p[lane + 1]);
        }
    }
    for m in 4 * blocks..body {
        add(m % 4, at(m), at(m + 1));
    }
    add((n - 1) % 4, at(n - 1), at(0));
    let hmax = hmax[0].max(hmax[1]).max(hmax[2].max(hmax[3]));
    let total = reduce::combine;
    let (syy, szz, syz, sum_h, sum_abs) = (
        total(acc[0]),
        total(acc[1]),
        total(acc[2]),
        total(acc[3]),
        total(acc[4]),
    );
    let thr = 0.05 * hmax;
    // Cyclic count of hysteresis sign changes: every change of the decided sign (the
    // first decided sample's sign closes the cycle).
    let (mut flips, mut first, mut state) = (0usize, 0i8, 0i8);
    let mut step = |h: f64| {
        let s = if h > thr {
            1
        } else if h < -thr {
            -1
        } else {
            return;
        };
        if state == 0 {
            first = s;
        } else if s != state {
            flips += 1;
        }
        state = s;
    };
    for m in 0..n - 1 {
        step(h_of(m, m + 1));
    }
    step(h_of(n - 1, 0));
    if state != 0 && state != first {
        flips += 1;
    }
    let half_tr = 0.5 * (syy + szz);
    let disc = (0.25 * (syy - szz).powi(2) + syz * syz).sqrt();
    let (lmax, lmin) = (half_tr + disc, (half_tr - disc).max(0.0));
    Shape {
        area: 0.5 * sum_h / revolutions as f64,
        pca_aspect: super::waveform::ratio(lmin, lmax).sqrt(),
        loops: flips as f64 / (2.0 * revolutions as f64),
        figure8: if sum_abs > 0.0 {
            1.0 - sum_h.abs() / sum_abs
        } else {
            0.0
        },
    }
}
