//! The learner's seeded random streams, whose full state goes into checkpoints.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Byte length of an encoded [`LearnerRng`] state: seed (32), stream (8), word position (16).
pub const RNG_STATE_BYTES: usize = 56;

/// A ChaCha8 stream; the learner keeps one for initialisation and shuffling and one for acting.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LearnerRng(ChaCha8Rng);

impl LearnerRng {
    /// The stream `stream` of the generator seeded with `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Self(rng)
    }

    /// A uniform sample of [low, high).
    pub fn uniform(&mut self, low: f32, high: f32) -> f32 {
        low + (high - low) * self.0.random::<f32>()
    }

    /// A standard normal sample (Box–Muller).
    pub fn standard_normal(&mut self) -> f32 {
        // 1 − u lies in (0, 1], so the logarithm is finite.
        let u1: f64 = 1.0 - self.0.random::<f64>();
        let u2: f64 = self.0.random::<f64>();
        ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
    }

    /// A uniformly random permutation of 0..len.
    pub fn permutation(&mut self, len: usize) -> Vec<i64> {
        let mut indices: Vec<i64> = (0..len as i64).collect();
        indices.shuffle(&mut self.0);
        indices
    }

    /// The full generator state.
    pub fn to_bytes(&self) -> [u8; RNG_STATE_BYTES] {
        let mut bytes = [0u8; RNG_STATE_BYTES];
        bytes[..32].copy_from_slice(&self.0.get_seed());
        bytes[32..40].copy_from_slice(&self.0.get_stream().to_le_bytes());
        bytes[40..].copy_from_slice(&self.0.get_word_pos().to_le_bytes());
        bytes
    }

    /// Restores a state written by [`Self::to_bytes`].
    pub fn from_bytes(bytes: &[u8; RNG_STATE_BYTES]) -> Self {
        let mut seed = [0u8; 32];
        seed.copy_from_slice(&bytes[..32]);
        let mut rng = ChaCha8Rng::from_seed(seed);
        let mut stream = [0u8; 8];
        stream.copy_from_slice(&bytes[32..40]);
        rng.set_stream(u64::from_le_bytes(stream));
        let mut word_pos = [0u8; 16];
        word_pos.copy_from_slice(&bytes[40..]);
        rng.set_word_pos(u128::from_le_bytes(word_pos));
        Self(rng)
    }
}
