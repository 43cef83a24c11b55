//! Uniform draws on [−1, 1] in batches: the environment's per-step noise (the student's observation, the
//! joint torques) takes dozens a step, and one fill of the generator's words costs less than a call per
//! value. Every value is bit-identical to `Rng::random_range(-1.0..=1.0)` on the same generator, drawn in
//! the same order, so a batch changes no run.

use rand::{Fill, Rng};

/// Values drawn per fill of the generator's words (a stack buffer's length).
const BATCH: usize = 32;

/// Calls `each(index, u)` for `count` draws `u` of U[−1, 1] in `f32`, in order.
pub fn for_each_f32<R: Rng + ?Sized>(rng: &mut R, count: usize, mut each: impl FnMut(usize, f32)) {
    for_each_word::<u32, R>(rng, count, |i, word| each(i, f32_from_word(word)));
}

/// Calls `each(index, u)` for `count` draws `u` of U[−1, 1] in `f64`, in order.
pub fn for_each_f64<R: Rng + ?Sized>(rng: &mut R, count: usize, mut each: impl FnMut(usize, f64)) {
    for_each_word::<u64, R>(rng, count, |i, word| each(i, f64_from_word(word)));
}

/// Calls `each(index, word)` for `count` words of the generator, in order, filled [`BATCH`] at a time.
fn for_each_word<W, R>(rng: &mut R, count: usize, mut each: impl FnMut(usize, W))
where
    W: Copy + Default,
    [W]: Fill,
    R: Rng + ?Sized,
{
    let mut words = [W::default(); BATCH];
    for start in (0..count).step_by(BATCH) {
        let words = &mut words[..BATCH.min(count - start)];
        rng.fill(words);
        for (i, &word) in words.iter().enumerate() {
            each(start + i, word);
        }
    }
}

/// rand's inclusive-range float: the word's top bits as a mantissa in [1, 2), shifted to [0, 1), then
/// scaled by the range's width (2) and offset by its low end (−1), in that order.
fn f32_from_word(word: u32) -> f32 {
    let one_to_two = f32::from_bits((word >> 9) | 0x3F80_0000);
    (one_to_two - 1.0) * 2.0 + -1.0
}

fn f64_from_word(word: u64) -> f64 {
    let one_to_two = f64::from_bits((word >> 12) | 0x3FF0_0000_0000_0000);
    (one_to_two - 1.0) * 2.0 + -1.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Batches of every length up to past two fills, across the generator's block boundaries (its odd
    /// offsets included), against one `random_range` call per value on a twin generator.
    #[test]
    fn batches_are_bit_identical_to_one_random_range_per_value() {
        let (mut batched, mut single) = (ChaCha8Rng::seed_from_u64(7), ChaCha8Rng::seed_from_u64(7));
        for count in (0..70).chain([19, 44, 76, 1, 3]) {
            let mut got = Vec::new();
            for_each_f32(&mut batched, count, |i, u| got.push((i, u.to_bits())));
            let expected: Vec<_> = (0..count)
                .map(|i| (i, single.random_range(-1.0f32..=1.0).to_bits()))
                .collect();
            assert_eq!(got, expected, "f32, {count} values");

            let mut got = Vec::new();
            for_each_f64(&mut batched, count, |i, u| got.push((i, u.to_bits())));
            let expected: Vec<_> = (0..count)
                .map(|i| (i, single.random_range(-1.0f64..=1.0).to_bits()))
                .collect();
            assert_eq!(got, expected, "f64, {count} values");
        }
    }

    #[test]
    fn the_ends_of_the_words_give_the_ends_of_the_range() {
        assert_eq!(f32_from_word(0), -1.0);
        assert!(f32_from_word(u32::MAX) < 1.0 && f32_from_word(u32::MAX) > 0.999_99);
        assert_eq!(f64_from_word(0), -1.0);
        assert!(f64_from_word(u64::MAX) < 1.0 && f64_from_word(u64::MAX) > 0.999_999_999);
    }
}
