//! Zero-phase low-pass filtering and numerical differentiation of sampled signals.
//!
//! The filter is a digital Butterworth low-pass (bilinear transform with a pre-warped cutoff, as
//! scipy's `butter`), realised as second-order sections and run forward then backward
//! ([`Butterworth::filtfilt`], scipy's `sosfiltfilt` with odd padding): the phase cancels
//! exactly and the magnitude is squared,
//! `|H(f)|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(2 order))`. The tests check it
//! against that formula and against scipy's own output (tests/reference/filter).
//!
//! # Why not a crate
//!
//! The project prefers the field's well-kept crate to hand-written commodity code. The
//! candidates on crates.io (2026-12) do not qualify:
//! - `sci-rs` 0.4.1 (the scipy port: `butter_dyn`, `sosfiltfilt_dyn`) designs the Nth-order
//!   filter and filters forward-backward, but its last release is of 2024-11 and it pins
//!   `nalgebra` 0.33 and `ndarray` 0.16, non-optional: 9 crates new to the tree, among them a
//!   second `nalgebra` and `simba` (this crate uses 0.35), for ~40 lines of arithmetic. Its
//!   `sosfiltfilt_dyn` pads a fixed `3 (2 sections + 1)` samples (scipy's default, 21 for
//!   order 6: shorter than the filter's memory at a 5 Hz cutoff) and panics on a signal
//!   shorter than that.
//! - `butterworth` 0.1.0 (two releases, 2024) filters in one high-order transfer-function
//!   section (the form scipy warns is ill-conditioned at high order and low cutoff).
//! - `iir_filters` 0.1.3 (last change 2023) designs but has neither forward-backward filtering
//!   nor steady-state initial conditions; `biquad` designs second-order sections only; `idsp`
//!   is fixed-point DSP for embedded targets (and needs Rust 1.91).
//!
//! The design below is scipy's algorithm in closed form (each section's DC gain 1, so the
//! steady state of a constant input is that input); the padding is three time constants of
//! the cutoff rather than scipy's fixed default.

use super::IdentifyError;

/// A digital Butterworth low-pass filter as cascaded sections (biquads and, for an odd order,
/// one first-order section, stored with `b2 = a2 = 0`).
#[derive(Debug, Clone)]
pub struct Butterworth {
    order: usize,
    cutoff: f64,
    rate: f64,
    /// `[b0, b1, b2, a1, a2]` per section (`a0 = 1`), unit gain at 0 Hz.
    sections: Vec<[f64; 5]>,
}

impl Butterworth {
    /// Designs the filter: `order` 1..=20, `cutoff` (Hz) strictly between 0 and the Nyquist
    /// frequency `rate / 2` (Hz).
    pub fn new(order: usize, cutoff: f64, rate: f64) -> Result<Butterworth, IdentifyError> {
        if !(1..=20).contains(&order) {
            return Err(IdentifyError::Options(format!(
                "filter order {order}: must be 1 to 20"
            )));
        }
        if !(rate.is_finite() && rate > 0.0) {
            return Err(IdentifyError::Options(format!(
                "sample rate {rate} Hz: must be positive and finite"
            )));
        }
        if !(cutoff.is_finite() && cutoff > 0.0 && cutoff < 0.5 * rate) {
            return Err(IdentifyError::Options(format!(
                "cutoff {cutoff} Hz: must be between 0 and the Nyquist frequency {} Hz",
                0.5 * rate
            )));
        }
        let k = 2.0 * rate;
        // Pre-warped analog cutoff (rad/s): the digital filter's -3 dB point lands on `cutoff`.
        let wa = k * (std::f64::consts::PI * cutoff / rate).tan();
        let mut sections = Vec::new();
        // Analog prototype poles in conjugate pairs: exp(i pi (2j + order + 1) / (2 order)).
        for j in 0..order / 2 {
            let theta = std::f64::consts::PI * (2 * j + order + 1) as f64 / (2 * order) as f64;
            // s^2 + a1 s + a0 with a1 = -2 Re(p) wa, a0 = wa^2.
            let a1 = -2.0 * theta.cos() * wa;
            let a0 = wa * wa;
            let d = k * k + a1 * k + a0;
            sections.push([
                a0 / d,
                2.0 * a0 / d,
                a0 / d,
                2.0 * (a0 - k * k) / d,
                (k * k - a1 * k + a0) / d,
            ]);
        }
        if order % 2 == 1 {
            let d = k + wa;
            sections.push([wa / d, wa / d, 0.0, (wa - k) / d, 0.0]);
        }
        Ok(Butterworth {
            order,
            cutoff,
            rate,
            sections,
        })
    }

    /// Filter order.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Cutoff frequency (Hz, the -3 dB point of one pass).
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// Sample rate (Hz).
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Samples of odd extension added at each end by [`Self::filtfilt`] (for `len` samples):
    /// three time constants of the cutoff, `3 rate / cutoff`, at least `3 (order + 1)` (scipy's
    /// default), at most `len - 1`.
    pub fn pad_length(&self, len: usize) -> usize {
        let pad = ((3.0 * self.rate / self.cutoff).ceil() as usize).max(3 * (self.order + 1));
        pad.min(len.saturating_sub(1))
    }

    /// Zero-phase filtering: the signal is extended at both ends by its odd reflection about
    /// the end values ([`Self::pad_length`] samples), each section starts in the steady state
    /// of its first input, and the cascade runs forward then backward. A signal shorter than 2
    /// samples is returned unchanged.
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let n = x.len();
        if n < 2 {
            return x.to_vec();
        }
        let pad = self.pad_length(n);
        let mut ext = Vec::with_capacity(n + 2 * pad);
        for i in (1..=pad).rev() {
            ext.push(2.0 * x[0] - x[i]);
        }
        ext.extend_from_slice(x);
        for i in 1..=pad {
            ext.push(2.0 * x[n - 1] - x[n - 1 - i]);
        }
        self.run(&mut ext);
        ext.reverse();
        self.run(&mut ext);
        ext.reverse();
        ext[pad..pad + n].to_vec()
    }

    /// One causal pass of the cascade in place (transposed direct form II).
    fn run(&self, x: &mut [f64]) {
        for &[b0, b1, b2, a1, a2] in &self.sections {
            // Steady state for a constant input x0 (unit DC gain, so y = x0).
            let x0 = x[0];
            let mut s2 = (b2 - a2) * x0;
            let mut s1 = (b1 - a1) * x0 + s2;
            for v in x.iter_mut() {
                let u = *v;
                let y = b0 * u + s1;
                s1 = b1 * u - a1 * y + s2;
                s2 = b2 * u - a2 * y;
                *v = y;
            }
        }
    }

    /// The analytic magnitude of one pass at `f` (Hz), `0 <= f < rate / 2`.
    pub fn magnitude(&self, f: f64) -> f64 {
        let r = (std::f64::consts::PI * f / self.rate).tan()
            / (std::f64::consts::PI * self.cutoff / self.rate).tan();
        1.0 / (1.0 + r.powi(2 * self.order as i32)).sqrt()
    }
}

/// Time derivative of a signal sampled every `dt` seconds: the 5-point central difference
/// `(x[i-2] - 8 x[i-1] + 8 x[i+1] - x[i+2]) / (12 dt)` (error `O(dt^4)`) inside, the 3-point
/// central difference one sample from each end and the 3-point one-sided difference at the
/// ends (`O(dt^2)`). Fewer than 3 samples give an error-free but crude result: 2 samples give
/// their slope twice, 1 sample a zero.
pub fn derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    match n {
        0 => return Vec::new(),
        1 => return vec![0.0],
        2 => {
            let s = (x[1] - x[0]) / dt;
            return vec![s, s];
        }
        _ => {}
    }
    let mut d = vec![0.0; n];
    d[0] = (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * dt);
    d[n - 1] = (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * dt);
    for i in 1..n - 1 {
        d[i] = if i >= 2 && i + 2 < n {
            (x[i - 2] - 8.0 * x[i - 1] + 8.0 * x[i + 1] - x[i + 2]) / (12.0 * dt)
        } else {
            (x[i + 1] - x[i - 1]) / (2.0 * dt)
        };
    }
    d
}
