//! A small counter-based random number generator (SplitMix64): every pixel of every frame seeds
//! its own stream from (seed, frame, pixel), so a render is deterministic for a seed however rayon
//! schedules the rows, and no global RNG is shared between threads.

/// SplitMix64's finaliser: a bijective 64-bit hash with good avalanche.
#[inline]
pub fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One stream of uniform numbers.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// The stream of (`seed`, `frame`, `pixel`); `stream` separates independent uses of one pixel
    /// (colour samples, depth noise).
    pub fn new(seed: u64, frame: u64, pixel: u64, stream: u64) -> Self {
        Self(mix(seed ^ mix(frame ^ mix(pixel ^ mix(stream)))))
    }

    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }

    /// Uniform in [0, 1) with 24 bits (every value exactly representable in f32).
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / 16_777_216.0)
    }

    /// A standard normal deviate (Box–Muller).
    pub fn normal(&mut self) -> f32 {
        let u1 = 1.0 - self.next_f32();
        let u2 = self.next_f32();
        (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_repeatable_and_distinct() {
        let a: Vec<u64> = (0..4).map(|_| Rng::new(1, 2, 3, 0).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        assert_ne!(
            Rng::new(1, 2, 3, 0).next_u64(),
            Rng::new(1, 2, 4, 0).next_u64()
        );
        let mut r = Rng::new(7, 0, 0, 0);
        let mean: f32 = (0..10_000).map(|_| r.next_f32()).sum::<f32>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
    }
}
