//! Reductions over long sample vectors, in four interleaved lanes.
//!
//! A plain left-to-right sum is one chain of dependent additions, bound by the adder's
//! latency (≈ 4 cycles per sample). Four lanes, lane `i mod 4` taking sample i and the
//! lanes combined as `(l0 + l1) + (l2 + l3)`, are four independent chains: the same
//! summation order on every machine and at every thread count, so results are
//! deterministic, and within round-off of the sequential sum.

/// Σ x (four lanes, see the module docs); 0 for an empty slice.
pub fn sum(x: &[f64]) -> f64 {
    let mut l = [0.0f64; 4];
    let chunks = x.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for lane in 0..4 {
            l[lane] += c[lane];
        }
    }
    for (lane, v) in tail.iter().enumerate() {
        l[lane] += v;
    }
    combine(l)
}

/// `(min, max)` of x, NaN samples ignored; `(+∞, −∞)` for an empty slice.
///
/// Eight lanes: a compare-and-select has the latency of an addition, so four lanes would
/// leave the loop bound by it as in [`sum`]. Min and max are exact in any order, so the
/// lane count does not change the result.
pub fn min_max(x: &[f64]) -> (f64, f64) {
    const L: usize = 8;
    let (mut lo, mut hi) = ([f64::INFINITY; L], [f64::NEG_INFINITY; L]);
    let chunks = x.chunks_exact(L);
    let tail = chunks.remainder();
    for c in chunks {
        for lane in 0..L {
            let v = c[lane];
            lo[lane] = if v < lo[lane] { v } else { lo[lane] };
            hi[lane] = if v > hi[lane] { v } else { hi[lane] };
        }
    }
    for (lane, &v) in tail.iter().enumerate() {
        lo[lane] = if v < lo[lane] { v } else { lo[lane] };
        hi[lane] = if v > hi[lane] { v } else { hi[lane] };
    }
    (
        lo.iter()
            .fold(f64::INFINITY, |a, &b| if b < a { b } else { a }),
        hi.iter()
            .fold(f64::NEG_INFINITY, |a, &b| if b > a { b } else { a }),
    )
}

/// `(Σ x, min, max)` in one pass: the sum exactly as [`sum`] (the same four lanes in the
/// same order) and the extremes as [`min_max`].
pub fn sum_min_max(x: &[f64]) -> (f64, f64, f64) {
    let mut l = [0.0f64; 4];
    let (mut lo, mut hi) = ([f64::INFINITY; 8], [f64::NEG_INFINITY; 8]);
    let chunks = x.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for lane in 0..8 {
            let v = c[lane];
            l[lane % 4] += v;
            lo[lane] = if v < lo[lane] { v } else { lo[lane] };
            hi[lane] = if v > hi[lane] { v } else { hi[lane] };
        }
    }
    // Sample i of the record goes to sum lane i mod 4 here too (8 is a multiple of 4).
    for (lane, &v) in tail.iter().enumerate() {
        l[lane % 4] += v;
        lo[lane] = if v < lo[lane] { v } else { lo[lane] };
        hi[lane] = if v > hi[lane] { v } else { hi[lane] };
    }
    (
        combine(l),
        lo.iter()
            .fold(f64::INFINITY, |a, &b| if b < a { b } else { a }),
        hi.iter()
            .fold(f64::NEG_INFINITY, |a, &b| if b > a { b } else { a }),
    )
}

/// The lanes' total, `(l0 + l1) + (l2 + l3)`.
pub fn combine(l: [f64; 4]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_agree_with_the_sequential_reductions() {
        // Integers are summed exactly in any order, so the lanes must give the exact sum.
        for n in [0usize, 1, 3, 4, 5, 17, 1000] {
            let x: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1013) as f64 - 500.0).collect();
            let exact: i64 = x.iter().map(|&v| v as i64).sum();
            assert_eq!(sum(&x), exact as f64, "n = {n}");
            let lo = x.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(min_max(&x), (lo, hi), "n = {n}");
            assert_eq!(sum_min_max(&x), (exact as f64, lo, hi), "n = {n}");
        }
        assert_eq!(min_max(&[f64::NAN, 2.0, -1.0, f64::NAN, 5.0]), (-1.0, 5.0));
        // The fused pass sums in the same lanes and order as `sum`: equal bits on a sum
        // that rounds (not exact integers).
        for n in [0usize, 3, 8, 13, 1001] {
            let x: Vec<f64> = (0..n)
                .map(|i| (i as f64 * 0.37).sin() * 1e-5 + 0.1)
                .collect();
            assert_eq!(sum_min_max(&x).0.to_bits(), sum(&x).to_bits(), "n = {n}");
        }
    }
}
