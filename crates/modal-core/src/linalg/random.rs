//! Counter-based random numbers: SplitMix64 (Steele, Lea, Flood 2014), the
//! same stream for the same seed on every platform, and deviates keyed by
//! (seed, index) so that results do not depend on evaluation order, step
//! size, thread count or how work is split over processes.

use core::f64::consts::PI;

/// The SplitMix64 generator (Steele, Lea, Flood 2014): a 64-bit counter
/// passed through a bijective mixer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SplitMix64 {
    state: u64,
}

const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// The SplitMix64 output function of a counter value.
#[inline]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// A generator from a seed.
    pub(crate) fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    #[allow(clippy::should_implement_trait)]
    pub(crate) fn next(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix64(self.state)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The `index`-th standard normal deviate of stream `seed` (Box-Muller on
/// two SplitMix64 draws keyed by seed and index): the same (seed, index)
/// always gives the same value.
pub(crate) fn normal(seed: u64, index: u64) -> f64 {
    let mut g = SplitMix64::new(mix64(seed ^ mix64(index.wrapping_mul(2).wrapping_add(GOLDEN))));
    // u1 in (0, 1] so the log is finite.
    let u1 = 1.0 - g.uniform();
    let u2 = g.uniform();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}
