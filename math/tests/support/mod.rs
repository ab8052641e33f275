//! Shared by the math test crates.

use poekin_model::sample::SplitMix64;

/// poekin's one seeded generator (SplitMix64), so the arguments are the same on every run.
pub struct Rng(SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(SplitMix64(seed))
    }

    pub fn next(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform on [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        self.0.next_f64()
    }
}
