//! SplitMix64: the 64-bit mixing generator of Steele, Lea & Flood, *Fast splittable
//! pseudorandom number generators* (OOPSLA 2014), with the constants of Vigna's
//! `splitmix64.c`. Deterministic seeds and test states; not for statistics (the searches use
//! `rand_chacha`).

/// The increment of the state: 2⁶⁴ / φ, odd.
pub const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The output function (a bijection of `u64` with full avalanche):
/// `z ← (z ⊕ z≫30)·0xBF58476D1CE4E5B9; z ← (z ⊕ z≫27)·0x94D049BB133111EB; z ⊕ z≫31`.
pub fn mix64(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator: the state advances by [`GOLDEN_GAMMA`] and is mixed by [`mix64`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN_GAMMA);
        mix64(self.0)
    }
    /// Uniform in [0, 1): the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first five outputs from the state 1234567: the reference values of the Rosetta Code
    /// task "Pseudo-random numbers/Splitmix64" (https://rosettacode.org/wiki/Pseudo-random_numbers/Splitmix64),
    /// checked against an independent evaluation of Vigna's `splitmix64.c` in Python integers.
    #[test]
    fn reference_outputs() {
        let mut g = SplitMix64(1234567);
        let want = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for w in want {
            assert_eq!(g.next_u64(), w);
        }
    }

    #[test]
    fn floats_lie_in_the_range() {
        let mut g = SplitMix64(7);
        for _ in 0..1000 {
            let v = g.range(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&v), "{v}");
        }
    }
}
