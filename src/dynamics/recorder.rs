//! The output sink: keeps only the requested channels, resampled from the integration grid
//! (t_n = n·dt) to the output grid (t_j = t_start + j/fs) by 4-point Lagrange interpolation
//! (error O(dt⁴), ~10⁻⁷ of a 10X component at 512 steps/rev).

/// Records channels at an output sampling rate after a settle time.
#[derive(Debug, Clone)]
pub struct Recorder {
    n_channels: usize,
    dt: f64,
    t_start: f64,
    fs: f64,
    n_out: usize,
    next_j: usize,
    ring: Vec<f64>,
    ring_steps: [usize; 4],
    filled: usize,
    out: Vec<Vec<f64>>,
}

impl Recorder {
    /// A recorder for `n_channels` channels, `n_out` samples at `fs` from `t_start`.
    pub fn new(n_channels: usize, dt: f64, t_start: f64, fs: f64, n_out: usize) -> Self {
        Self {
            n_channels,
            dt,
            t_start,
            fs,
            n_out,
            next_j: 0,
            ring: vec![0.0; 4 * n_channels],
            ring_steps: [0; 4],
            filled: 0,
            out: (0..n_channels).map(|_| Vec::with_capacity(n_out)).collect(),
        }
    }

    /// Number of integration steps (after step 0) needed to fill every output sample.
    pub fn steps_needed(&self) -> usize {
        let t_end = self.t_start + (self.n_out.saturating_sub(1)) as f64 / self.fs;
        (t_end / self.dt).ceil() as usize + 2
    }

    /// Whether step `n`'s values are needed (steps well before the window are skipped).
    pub fn wants(&self, n: usize) -> bool {
        (n as f64 + 4.0) * self.dt >= self.t_start && self.next_j < self.n_out
    }

    /// True when every output sample is written.
    pub fn done(&self) -> bool {
        self.next_j >= self.n_out
    }

    /// Offer the values of step `n` (time n·dt). Steps must come in increasing order.
    pub fn push(&mut self, n: usize, values: &[f64]) {
        let slot = n % 4;
        self.ring[slot * self.n_channels..(slot + 1) * self.n_channels].copy_from_slice(values);
        self.ring_steps[slot] = n;
        let first = self.filled == 3;
        if self.filled < 4 {
            self.filled += 1;
        }
        if self.filled < 4 || n < 3 {
            return;
        }
        // Points n−3, n−2, n−1, n; emit outputs in [t_{n−2}, t_{n−1}) (from t_{n−3} the first time).
        let base = n - 2;
        let t_base = base as f64 * self.dt;
        let t_hi = (n - 1) as f64 * self.dt;
        let t_lo = if first {
            (n - 3) as f64 * self.dt
        } else {
            t_base
        };
        while self.next_j < self.n_out {
            let t = self.t_start + self.next_j as f64 / self.fs;
            if t >= t_hi {
                break;
            }
            if t < t_lo {
                // Unreachable when steps are pushed consecutively from `wants`; skip safely.
                self.next_j += 1;
                continue;
            }
            let s = (t - t_base) / self.dt;
            let w = [
                -s * (s - 1.0) * (s - 2.0) / 6.0,
                (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0,
                -(s + 1.0) * s * (s - 2.0) / 2.0,
                (s + 1.0) * s * (s - 1.0) / 6.0,
            ];
            for c in 0..self.n_channels {
                let mut v = 0.0;
                for (k, wk) in w.iter().enumerate() {
                    let step = n - 3 + k;
                    v += wk * self.ring[(step % 4) * self.n_channels + c];
                }
                self.out[c].push(v);
            }
            self.next_j += 1;
        }
    }

    /// The recorded channels.
    pub fn finish(self) -> Vec<Vec<f64>> {
        self.out
    }
}
