//! The one small test random generator: deterministic, seedable streams for
//! test inputs and benchmark systems (not for anything statistical).
//!
//! Two generators, because the stored seeds and sequences of existing tests
//! depend on them (each produces bit for bit the numbers of the copy it
//! replaced):
//!
//! - [`Lcg`]: 64-bit linear congruential generator with Knuth's MMIX
//!   constants (the same stream as `benches/scipy_care.py` and
//!   `benches/python_vs_peers.py`).
//! - [`XorShift64`]: Marsaglia's xorshift64 (shifts 13, 7, 17).
//!
//! Both map a 64-bit output to [0, 1) by its top 53 bits ([`Lcg::uniform`]),
//! to [-1, 1) by `2 u - 1` ([`Lcg::symmetric`]) and to [-0.5, 0.5) by
//! `u - 0.5` ([`Lcg::centred`]).
//!
//! Used by the modal-core integration tests (`mod common;` then
//! `common::rng::...`) and by the benchmarks (`modal_benches::rng`, which
//! includes this file by path so that there is one copy). The library's own
//! generators (modal-core's internal SplitMix64, the LCG in
//! `linalg::small`) are separate and untouched.

#[inline]
fn unit(bits: u64) -> f64 {
    // `(bits >> 11) as f64 / 2^53`, exactly as the replaced copies wrote it.
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

/// 64-bit LCG, state' = 6364136223846793005 state + 1442695040888963407
/// (mod 2^64); the output is the new state.
#[derive(Clone, Debug)]
pub struct Lcg(pub u64);

impl Lcg {
    /// The next state (the raw 64-bit output).
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// Uniform in [0, 1) from the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        unit(self.next_u64())
    }

    /// Uniform in [-1, 1).
    pub fn symmetric(&mut self) -> f64 {
        self.uniform() * 2.0 - 1.0
    }

    /// Uniform in [-0.5, 0.5).
    pub fn centred(&mut self) -> f64 {
        self.uniform() - 0.5
    }
}

/// Marsaglia's xorshift64 (13, 7, 17); the output is the new state. The
/// seed must not be 0 (0 stays 0).
#[derive(Clone, Debug)]
pub struct XorShift64(pub u64);

impl XorShift64 {
    /// The next state (the raw 64-bit output).
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [0, 1) from the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        unit(self.next_u64())
    }

    /// Uniform in [-1, 1).
    pub fn symmetric(&mut self) -> f64 {
        self.uniform() * 2.0 - 1.0
    }

    /// Uniform in [-0.5, 0.5).
    pub fn centred(&mut self) -> f64 {
        self.uniform() - 0.5
    }

    /// An index in [0, n) (0 for n = 0) by `next % n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}
