//! Seeded random draws for weight initialisation, dropout masks and test scenes: lingo-core's
//! SplitMix64 with the f64 helpers of [`Draws`].
//!
//! candle's CPU random functions draw from an unseeded thread RNG, so a model written by
//! `lingo-export init --seed S` would differ on every run. SplitMix64 is a fixed, documented
//! algorithm, so the same seed gives the same weights on every machine and every version; the
//! helpers below are part of that stream (a seeded model's weights depend on them).

pub use lingo_core::rng::SplitMix64;

/// The f64 draws of lingo-export on top of lingo-core's [`SplitMix64`] (its own
/// [`next_f64`](SplitMix64::next_f64) is the 53-bit uniform they build on).
pub trait Draws {
    /// A uniform value in [lo, hi): `lo + (hi - lo) * next_f64()`.
    fn uniform_f64(&mut self, lo: f64, hi: f64) -> f64;

    /// A standard normal value (Box-Muller; one of the pair is discarded for simplicity).
    fn normal(&mut self) -> f64;

    /// A uniform integer in [0, n) (n > 0); the modulo bias is below 2^-40 for the small n used
    /// here.
    fn below(&mut self, n: usize) -> usize;
}

impl Draws for SplitMix64 {
    fn uniform_f64(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    fn normal(&mut self) -> f64 {
        // 1 - u lies in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_and_normal_have_expected_moments() {
        let mut r = SplitMix64::new(7);
        let n = 20_000;
        let (mut su, mut sn, mut sn2) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = r.uniform_f64(0.0, 1.0);
            assert!((0.0..1.0).contains(&u));
            su += u;
            let z = r.normal();
            sn += z;
            sn2 += z * z;
        }
        let n = n as f64;
        assert!((su / n - 0.5).abs() < 0.01);
        assert!((sn / n).abs() < 0.03);
        assert!((sn2 / n - 1.0).abs() < 0.05);
        assert!((0..3).all(|_| r.below(3) < 3));
    }
}
