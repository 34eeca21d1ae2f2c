//! The workspace's one seeded random number generator: SplitMix64, whose stream is fixed by
//! its published definition, so the same seed gives the same numbers on every machine, in
//! every build and in every language that transcribes it.
//!
//! Everything that must be reproducible from a seed draws from it: the argmax test problems
//! (`testkit`), the benchmark episodes (lingo-suite's `Rng`, on top of this one), the
//! estimator's seeded weights and dropout masks (lingo-export) and the firmware's test vectors.
//! The helpers here are the ones whose rounding is part of those streams: change none of them.

/// The SplitMix64 generator (Steele, Lea and Flood 2014; the seeding generator of
/// xoshiro): `state += 0x9E3779B97F4A7C15`, then
/// `z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9`, `z = (z ^ (z >> 27)) * 0x94D049BB133111EB`,
/// output `z ^ (z >> 31)` (all wrapping, 64-bit).
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first output is SplitMix64's for `seed` (the state is the seed).
    pub const fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 24 bits of [`next_u64`](Self::next_u64) times 2^-24
    /// (exact in f32).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform in [0, 1): the top 53 bits of [`next_u64`](Self::next_u64) times 2^-53
    /// (exact in f64).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// `lo + (hi - lo) * next_f32()`, computed in f32 in that order.
    pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }

    /// Log-uniform in [lo, hi) for positive bounds: `exp(ln lo + u (ln hi - ln lo))` in f64
    /// (`libm`), u = `next_f32()`, rounded to f32.
    pub fn log_uniform(&mut self, lo: f32, hi: f32) -> f32 {
        let (a, b) = (libm::log(lo as f64), libm::log(hi as f64));
        libm::exp(a + (b - a) * self.next_f32() as f64) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_published_sequence() {
        // The widely cited test vector of SplitMix64 (seed 1234567), also checked against an
        // independent Python transcription of the algorithm.
        let mut r = SplitMix64::new(1_234_567);
        assert_eq!(r.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(r.next_u64(), 3_203_168_211_198_807_973);
        assert_eq!(r.next_u64(), 9_817_491_932_198_370_423);
        // The reference outputs for state 0.
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(r.next_u64(), 0x6e78_9e6a_a1b9_65f4);
    }

    #[test]
    fn floats_are_the_top_bits_of_the_next_output() {
        let (mut a, mut b) = (SplitMix64::new(7), SplitMix64::new(7));
        for _ in 0..1000 {
            let u = a.next_f32();
            assert!((0.0..1.0).contains(&u));
            assert_eq!(u, (b.next_u64() >> 40) as f32 / (1u64 << 24) as f32);
            let v = a.next_f64();
            assert!((0.0..1.0).contains(&v));
            assert_eq!(v, (b.next_u64() >> 11) as f64 / (1u64 << 53) as f64);
        }
        assert_eq!(a, b);
        let x = a.uniform(-1.0, 2.0);
        assert!((-1.0..2.0).contains(&x));
        let k = a.log_uniform(0.1, 50.0);
        assert!((0.1..=50.0).contains(&k));
    }
}
