//! Seeded portable random numbers.
//!
//! [`ChaCha8Rng`] is a fully specified stream cipher: for a given seed it yields the same `u64`
//! sequence on every platform. The deviates below are computed from that raw stream by fixed
//! formulas (no `rand` distribution code), so they are stable across `rand` releases too.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// A ChaCha8 generator seeded from `seed` (`SeedableRng::seed_from_u64`, itself specified by
/// `rand_core` as a PCG32 expansion of the seed) on stream `stream`. Different streams of one
/// seed are independent sequences; the twin uses one stream per signal (e.g. per set and axis)
/// so that any signal can be regenerated alone.
pub fn seeded_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// Uniform deviate in `[0, 1)` with 53 random bits: the top 53 bits of one `u64`, times 2⁻⁵³.
pub fn uniform01(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Standard normal deviate by the Box–Muller transform on two [`uniform01`] draws
/// (`u1` mapped to `(0, 1]` so the logarithm is finite). Uses exactly two `u64` per call,
/// so the stream position after `k` calls is known (no rejection loop).
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - uniform01(rng);
    let u2 = uniform01(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
