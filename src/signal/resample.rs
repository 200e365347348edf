//! Moving between the lab rate (1024 or 2048 Hz: what the controller and accelerometers use) and
//! the simulation rate (an integer multiple of it).
//!
//! - Up: [`hermite5`] interpolates a commanded motion between lab samples from its position,
//!   velocity and acceleration (quintic Hermite: C² and exact for polynomials up to degree 5), so
//!   the simulator's set-points are smooth and consistent with the commanded acceleration.
//! - Down: [`Decimator`] is a linear-phase windowed-sinc FIR low-pass (Blackman window) applied
//!   centred (offline, zero phase) and sampled every `factor` samples — the anti-alias filter a
//!   lab acquisition front end applies before sampling. Cut-off at `0.5 · fs_out`, span
//!   `48 · factor + 1` taps: the pass band is flat to 1e-3 up to `0.4 · fs_out`, and everything
//!   above `0.6 · fs_out` (what would alias into `[0, 0.4 · fs_out]`) is attenuated by more than
//!   70 dB. Report spectra only up to `0.4 · fs_out`.

use super::SignalError;

/// Position, velocity, acceleration at `tau ∈ [0, 1]` of the quintic Hermite segment of length
/// `h` (s) matching `(p, v, a)` at both ends.
#[allow(clippy::too_many_arguments)]
pub fn hermite5(
    p0: f64,
    v0: f64,
    a0: f64,
    p1: f64,
    v1: f64,
    a1: f64,
    h: f64,
    tau: f64,
) -> (f64, f64, f64) {
    let t = tau;
    let (t2, t3) = (t * t, t * t * t);
    let (t4, t5) = (t3 * t, t3 * t2);
    // Basis functions and their first two derivatives w.r.t. tau.
    let h0 = 1.0 - 10.0 * t3 + 15.0 * t4 - 6.0 * t5;
    let h1 = t - 6.0 * t3 + 8.0 * t4 - 3.0 * t5;
    let h2 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5;
    let h5 = 10.0 * t3 - 15.0 * t4 + 6.0 * t5;
    let h4 = -4.0 * t3 + 7.0 * t4 - 3.0 * t5;
    let h3 = 0.5 * t3 - t4 + 0.5 * t5;
    let d0 = -30.0 * t2 + 60.0 * t3 - 30.0 * t4;
    let d1 = 1.0 - 18.0 * t2 + 32.0 * t3 - 15.0 * t4;
    let d2 = t - 4.5 * t2 + 6.0 * t3 - 2.5 * t4;
    let d5 = 30.0 * t2 - 60.0 * t3 + 30.0 * t4;
    let d4 = -12.0 * t2 + 28.0 * t3 - 15.0 * t4;
    let d3 = 1.5 * t2 - 4.0 * t3 + 2.5 * t4;
    let s0 = -60.0 * t + 180.0 * t2 - 120.0 * t3;
    let s1 = -36.0 * t + 96.0 * t2 - 60.0 * t3;
    let s2 = 1.0 - 9.0 * t + 18.0 * t2 - 10.0 * t3;
    let s5 = 60.0 * t - 180.0 * t2 + 120.0 * t3;
    let s4 = -24.0 * t + 84.0 * t2 - 60.0 * t3;
    let s3 = 3.0 * t - 12.0 * t2 + 10.0 * t3;
    let p = h0 * p0 + h1 * h * v0 + h2 * h * h * a0 + h5 * p1 + h4 * h * v1 + h3 * h * h * a1;
    let v = (d0 * p0 + d1 * h * v0 + d2 * h * h * a0 + d5 * p1 + d4 * h * v1 + d3 * h * h * a1) / h;
    let a = (s0 * p0 + s1 * h * v0 + s2 * h * h * a0 + s5 * p1 + s4 * h * v1 + s3 * h * h * a1)
        / (h * h);
    (p, v, a)
}

/// An anti-alias decimator by an integer factor.
#[derive(Debug, Clone)]
pub struct Decimator {
    factor: usize,
    taps: Vec<f64>,
}

impl Decimator {
    /// Decimate by `factor` (≥ 1). The cut-off is `0.5 · fs_in / factor`; the filter spans
    /// `48 · factor + 1` input samples.
    pub fn new(factor: usize) -> Result<Self, SignalError> {
        if factor == 0 {
            return Err(SignalError::Empty {
                name: "decimation factor",
            });
        }
        if factor == 1 {
            return Ok(Self {
                factor,
                taps: vec![1.0],
            });
        }
        let half = 24 * factor;
        let fc = 0.5 / factor as f64; // cycles per input sample
        let len = 2 * half + 1;
        let mut taps: Vec<f64> = (0..len)
            .map(|k| {
                let n = k as f64 - half as f64;
                let sinc = if n == 0.0 {
                    2.0 * fc
                } else {
                    (2.0 * std::f64::consts::PI * fc * n).sin() / (std::f64::consts::PI * n)
                };
                let x = k as f64 / (len - 1) as f64;
                let w = 0.42 - 0.5 * (2.0 * std::f64::consts::PI * x).cos()
                    + 0.08 * (4.0 * std::f64::consts::PI * x).cos();
                sinc * w
            })
            .collect();
        let sum: f64 = taps.iter().sum();
        taps.iter_mut().for_each(|t| *t /= sum);
        Ok(Self { factor, taps })
    }

    /// The decimation factor.
    pub fn factor(&self) -> usize {
        self.factor
    }

    /// Output sample `k` is the filtered input at index `k · factor` (time-aligned, zero phase);
    /// the input is extended by its edge values beyond both ends.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        if x.is_empty() {
            return Vec::new();
        }
        let half = (self.taps.len() / 2) as isize;
        let n = x.len() as isize;
        let out_len = x.len().div_ceil(self.factor);
        (0..out_len)
            .map(|k| {
                let c = (k * self.factor) as isize;
                self.taps
                    .iter()
                    .enumerate()
                    .map(|(j, t)| {
                        let i = (c + j as isize - half).clamp(0, n - 1);
                        t * x[i as usize]
                    })
                    .sum()
            })
            .collect()
    }
}

/// [`Decimator::apply`] fed one sample at a time: the same output, bit for bit, holding only the
/// filter's span of input (a long simulation need not keep its sim-rate channels).
///
/// The input is kept in a `Vec` whose consumed prefix is dropped in batches, so an output whose
/// window lies inside the record is one dot product over a contiguous slice (the same products
/// summed in the same order as [`Decimator::apply`], hence the same bits); only the outputs
/// near the ends take the edge-extended path.
#[derive(Debug, Clone)]
pub struct StreamingDecimator {
    taps: Vec<f64>,
    factor: usize,
    /// `buf[dead..]` holds the input samples `[start, pushed)`.
    buf: Vec<f64>,
    dead: usize,
    start: usize,
    /// Input samples pushed so far.
    pushed: usize,
    /// The first and the last input sample (the extensions before the start and past the end).
    first: f64,
    last: f64,
    out: Vec<f64>,
}

/// Consumed samples kept before the buffer is compacted (amortises the move).
const COMPACT_AFTER: usize = 4096;

impl StreamingDecimator {
    pub fn new(d: &Decimator) -> Self {
        Self {
            taps: d.taps.clone(),
            factor: d.factor,
            buf: Vec::with_capacity(d.taps.len() + COMPACT_AFTER + 1),
            dead: 0,
            start: 0,
            pushed: 0,
            first: 0.0,
            last: 0.0,
            out: Vec::new(),
        }
    }

    fn half(&self) -> usize {
        self.taps.len() / 2
    }

    /// Input `i` (edge-extended before the start; `i` must not be past the last pushed).
    fn at(&self, i: isize) -> f64 {
        if i < 0 {
            self.first
        } else {
            self.buf[self.dead + i as usize - self.start]
        }
    }

    fn emit(&mut self, last: Option<f64>) {
        let k = self.out.len();
        let c = (k * self.factor) as isize;
        let half = self.half() as isize;
        let n = self.pushed as isize;
        let (lo, hi) = (c - half, c + half);
        let y = if lo >= self.start as isize && hi < n {
            let from = self.dead + (lo as usize - self.start);
            let window = &self.buf[from..from + self.taps.len()];
            self.taps.iter().zip(window).map(|(t, x)| t * x).sum()
        } else {
            self.taps
                .iter()
                .enumerate()
                .map(|(j, t)| {
                    let i = c + j as isize - half;
                    let v = match last {
                        Some(l) if i >= n => l,
                        _ => self.at(i.min(n - 1)),
                    };
                    t * v
                })
                .sum()
        };
        self.out.push(y);
        // Inputs before the next output's window are no longer needed.
        let keep_from = ((k + 1) * self.factor).saturating_sub(self.half());
        let drop = keep_from
            .saturating_sub(self.start)
            .min(self.buf.len() - self.dead);
        self.dead += drop;
        self.start += drop;
        if self.dead >= COMPACT_AFTER {
            self.buf.drain(..self.dead);
            self.dead = 0;
        }
    }

    pub fn push(&mut self, x: f64) {
        if self.pushed == 0 {
            self.first = x;
        }
        self.buf.push(x);
        self.last = x;
        self.pushed += 1;
        // Output k needs inputs up to k · factor + half.
        while self.out.len() * self.factor + self.half() < self.pushed {
            self.emit(None);
        }
    }

    /// The decimated signal (the input extended by its last value beyond the end).
    pub fn finish(mut self) -> Vec<f64> {
        if self.pushed == 0 {
            return Vec::new();
        }
        let last = self.last;
        let out_len = self.pushed.div_ceil(self.factor);
        while self.out.len() < out_len {
            self.emit(Some(last));
        }
        self.out
    }
}
