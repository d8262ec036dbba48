//! The one seeded random-number generator behind every random choice of a packing.
//!
//! polypack uses ChaCha8 (crate `rand_chacha`, seeded with `seed_from_u64`), whose output
//! stream is fixed by its specification and is the same on every platform, and draws uniform
//! reals as `(next_u64 >> 11) · 2⁻⁵³`, so the same inputs and seed give bit-identical packings
//! on every machine.

use rand::{RngCore, SeedableRng};

/// The portable generator type used throughout polypack.
pub type PackRng = rand_chacha::ChaCha8Rng;

/// A generator seeded from a 64-bit seed.
pub fn from_seed(seed: u64) -> PackRng {
    PackRng::seed_from_u64(seed)
}

/// A uniform real in `[0, 1)` with 53 random bits.
#[inline]
pub fn uniform(rng: &mut PackRng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform integer in `[0, n)` (n ≥ 1), without modulo bias (Lemire's method).
#[inline]
pub fn below(rng: &mut PackRng, n: u64) -> u64 {
    debug_assert!(n > 0);
    loop {
        let m = (rng.next_u64() as u128) * (n as u128);
        let lo = m as u64;
        if lo >= n.wrapping_neg() % n {
            return (m >> 64) as u64;
        }
    }
}

/// Fisher–Yates shuffle driven by [`below`].
pub fn shuffle<T>(rng: &mut PackRng, items: &mut [T]) {
    for i in (1..items.len()).rev() {
        let j = below(rng, (i + 1) as u64) as usize;
        items.swap(i, j);
    }
}
