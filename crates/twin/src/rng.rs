//! The project's one seeded random generator: xoshiro256++ (`rand_xoshiro`) with the distributions
//! of `rand_distr`. Every draw of the twin (sensor noise, motor speed-error phases) and of the Monte
//! Carlo studies comes from it, deterministically from a seed, with no global state.
//!
//! Streams: [`Rng::stream`] gives the generator of item `index` (a Monte Carlo run, a sensor
//! sample) of a seeded family. It depends only on the seed and the index, so a run's draws are the
//! same whichever job, shard or machine computes it and whatever else was drawn before.

use rand_distr::{Distribution, StandardNormal, StandardUniform};
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Odd constant ⌊2⁶⁴/φ⌋ that spreads consecutive indices over the seed space.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// A seeded xoshiro256++ generator with uniform and normal draws.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng(Xoshiro256PlusPlus);

impl Rng {
    /// The generator of `seed` (its 256-bit state expanded from the seed by SplitMix64, as
    /// `rand_xoshiro` seeds from a `u64`).
    pub fn new(seed: u64) -> Self {
        Rng(Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    /// The generator of item `index` of the family `seed`: the seed's first output, mixed with the
    /// index, seeds it. Distinct indices of one seed give unrelated streams.
    pub fn stream(seed: u64, index: u64) -> Self {
        let base = Rng::new(seed).next_u64();
        Rng::new(base ^ index.wrapping_mul(GOLDEN))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1) (53 random bits).
    pub fn uniform(&mut self) -> f64 {
        StandardUniform.sample(&mut self.0)
    }

    /// Standard normal N(0, 1) (`rand_distr`'s ziggurat sampler).
    pub fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_one_sequence_and_streams_differ() {
        let (mut a, mut b) = (Rng::new(3), Rng::new(3));
        for _ in 0..8 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        assert_ne!(Rng::stream(3, 0).next_u64(), Rng::stream(3, 1).next_u64());
        assert_ne!(Rng::stream(3, 0).next_u64(), Rng::stream(4, 0).next_u64());
        assert_eq!(Rng::stream(9, 41), Rng::stream(9, 41));
    }

    #[test]
    fn draws_have_their_distributions_moments() {
        // 200 000 draws: the sample mean of U[0,1) is 1/2 ± 3·(1/√12)/√n, that of N(0,1) is 0 ±
        // 3/√n, and their variances 1/12 and 1 within a few per cent.
        let n = 200_000;
        let mut r = Rng::new(11);
        let (mut su, mut suu, mut sn, mut snn) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            su += u;
            suu += u * u;
            let z = r.normal();
            sn += z;
            snn += z * z;
        }
        let nf = n as f64;
        let (mu, mn) = (su / nf, sn / nf);
        assert!(
            (mu - 0.5).abs() < 3.0 * (1.0 / 12f64).sqrt() / nf.sqrt(),
            "uniform mean {mu}"
        );
        assert!(
            (suu / nf - mu * mu - 1.0 / 12.0).abs() < 0.02 / 12.0,
            "uniform variance"
        );
        assert!(mn.abs() < 3.0 / nf.sqrt(), "normal mean {mn}");
        assert!((snn / nf - mn * mn - 1.0).abs() < 0.02, "normal variance");
    }
}
