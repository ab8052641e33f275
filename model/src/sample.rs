//! The one seeded random generator of poekin (the model crate, the generator and the runtime
//! draw the same numbers from it).

/// SplitMix64: a tiny seeded generator, identical on every platform, for every seeded sample
/// in poekin (`check` configurations, benchmark sets, IK restarts and workspace sampling).
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Fills `q` uniformly within `[lower, upper]` (within [`sampling_range`]: a joint without
    /// finite limits is drawn from [-pi, pi]).
    pub fn fill_within(&mut self, lower: &[f64], upper: &[f64], q: &mut [f64]) {
        for ((x, l), u) in q.iter_mut().zip(lower).zip(upper) {
            let (l, u) = sampling_range(*l, *u);
            *x = l + (u - l) * self.next_f64();
        }
    }
}

/// The range sampled for a joint with limits `[lower, upper]`: the limits themselves, or
/// [-pi, pi] (rad, one full turn) when either is infinite, as for a continuous joint.
pub fn sampling_range(lower: f64, upper: f64) -> (f64, f64) {
    if lower.is_finite() && upper.is_finite() {
        (lower, upper)
    } else {
        (-std::f64::consts::PI, std::f64::consts::PI)
    }
}

/// `count` configurations of seed `seed`, each drawn by [`SplitMix64::fill_within`] within
/// `[lower, upper]` (rad or m per joint), in order: the fixed seeded set of `poekin check` and
/// `poekin bench`.
pub fn configurations(lower: &[f64], upper: &[f64], count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    (0..count)
        .map(|_| {
            let mut q = vec![0.0; lower.len()];
            rng.fill_within(lower, upper, &mut q);
            q
        })
        .collect()
}

/// [`configurations`] within the joint limits of `model`, in its joint order.
pub fn within_limits(model: &crate::Model, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let (lower, upper): (Vec<f64>, Vec<f64>) =
        model.joints.iter().map(|j| (j.lower, j.upper)).unzip();
    configurations(&lower, &upper, count, seed)
}
