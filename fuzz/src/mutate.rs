//! Structure-blind mutations of a seed input, with a few that know text: numbers swapped for the values
//! parsers mishandle, lines deleted or repeated. Deterministic for a given seed.

/// SplitMix64: small, fast, and the same sequence on every platform.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`; `n` must be positive.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    pub fn chance(&mut self, numerator: u64, denominator: u64) -> bool {
        self.next_u64() % denominator < numerator
    }
}

/// Text that numeric fields choke on: zero, negatives, huge, non-finite, malformed, overflowing.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e309",
    "-1e309",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e-320",
    "4294967296",
    "18446744073709551616",
    "-9223372036854775809",
    "340282366920938463463374607431768211456",
    "0x10",
    "1.",
    ".",
    "",
    "99999999",
];

/// Bytes at the edges of their types.
const BYTES: &[u8] = &[
    0x00, 0x01, 0x7f, 0x80, 0xff, b'\n', b'"', b'{', b'[', b'<', b'>', b',', b'-',
];

/// One to four stacked mutations of `input`; `donor` supplies bytes for splices (another seed or itself).
pub fn mutate(rng: &mut Rng, input: &[u8], donor: &[u8]) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        mutate_once(rng, &mut out, donor);
    }
    out
}

fn mutate_once(rng: &mut Rng, out: &mut Vec<u8>, donor: &[u8]) {
    match rng.below(11) {
        0 => flip_bit(rng, out),
        1 => set_edge_byte(rng, out),
        2 => insert_random(rng, out),
        3 => delete_range(rng, out),
        4 => duplicate_range(rng, out),
        5 => truncate(rng, out),
        6 => splice(rng, out, donor),
        7 | 8 => replace_number(rng, out),
        9 => delete_line(rng, out),
        _ => repeat_line(rng, out),
    }
}

fn flip_bit(rng: &mut Rng, out: &mut [u8]) {
    if !out.is_empty() {
        let at = rng.below(out.len());
        out[at] ^= 1 << rng.below(8);
    }
}

fn set_edge_byte(rng: &mut Rng, out: &mut [u8]) {
    if !out.is_empty() {
        let at = rng.below(out.len());
        out[at] = BYTES[rng.below(BYTES.len())];
    }
}

fn insert_random(rng: &mut Rng, out: &mut Vec<u8>) {
    let at = rng.below(out.len() + 1);
    let count = 1 + rng.below(8);
    let bytes: Vec<u8> = (0..count).map(|_| rng.next_u64() as u8).collect();
    out.splice(at..at, bytes);
}

/// A span of at most a sixteenth of the input (at least one byte), so most of the structure survives.
fn span(rng: &mut Rng, len: usize) -> (usize, usize) {
    let start = rng.below(len);
    let max = (len / 16).max(1).min(len - start);
    (start, start + 1 + rng.below(max))
}

fn delete_range(rng: &mut Rng, out: &mut Vec<u8>) {
    if !out.is_empty() {
        let (start, end) = span(rng, out.len());
        out.drain(start..end);
    }
}

fn duplicate_range(rng: &mut Rng, out: &mut Vec<u8>) {
    if !out.is_empty() {
        let (start, end) = span(rng, out.len());
        let copy = out[start..end].to_vec();
        let at = rng.below(out.len() + 1);
        out.splice(at..at, copy);
    }
}

fn truncate(rng: &mut Rng, out: &mut Vec<u8>) {
    let keep = rng.below(out.len() + 1);
    out.truncate(keep);
}

fn splice(rng: &mut Rng, out: &mut Vec<u8>, donor: &[u8]) {
    if !donor.is_empty() {
        let (start, end) = span(rng, donor.len());
        let at = rng.below(out.len() + 1);
        let replaced = (at + (end - start)).min(out.len());
        out.splice(at..replaced, donor[start..end].iter().copied());
    }
}

/// Replaces one run of digits (with its sign, point and exponent) by a value from [`NUMBERS`].
fn replace_number(rng: &mut Rng, out: &mut Vec<u8>) {
    let digits: Vec<usize> = (0..out.len()).filter(|&i| out[i].is_ascii_digit()).collect();
    if digits.is_empty() {
        return;
    }
    let at = digits[rng.below(digits.len())];
    let is_number_byte = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-');
    let mut start = at;
    while start > 0 && is_number_byte(out[start - 1]) {
        start -= 1;
    }
    let mut end = at;
    while end < out.len() && is_number_byte(out[end]) {
        end += 1;
    }
    let replacement = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
    out.splice(start..end, replacement.iter().copied());
}

/// The byte ranges of the lines of `out`, newline included.
fn lines(out: &[u8]) -> Vec<(usize, usize)> {
    let mut ranges = Vec::new();
    let mut start = 0;
    for (i, &b) in out.iter().enumerate() {
        if b == b'\n' {
            ranges.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < out.len() {
        ranges.push((start, out.len()));
    }
    ranges
}

fn delete_line(rng: &mut Rng, out: &mut Vec<u8>) {
    let ranges = lines(out);
    if !ranges.is_empty() {
        let (start, end) = ranges[rng.below(ranges.len())];
        out.drain(start..end);
    }
}

fn repeat_line(rng: &mut Rng, out: &mut Vec<u8>) {
    let ranges = lines(out);
    if !ranges.is_empty() {
        let (start, end) = ranges[rng.below(ranges.len())];
        let copy = out[start..end].to_vec();
        let (at, _) = ranges[rng.below(ranges.len())];
        out.splice(at..at, copy);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_seeds_give_equal_mutants() {
        let seed = b"frames = [1.5, 2, 3]\nname = \"x\"\n";
        let run = |s| {
            let mut rng = Rng::new(s);
            (0..200).map(|_| mutate(&mut rng, seed, seed)).collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    #[test]
    fn every_mutation_handles_an_empty_input() {
        let mut rng = Rng::new(1);
        for _ in 0..1000 {
            let mut out = Vec::new();
            mutate_once(&mut rng, &mut out, b"");
        }
    }

    #[test]
    fn a_number_is_replaced_whole() {
        let mut rng = Rng::new(3);
        let mut out = b"a = -1.5e3\n".to_vec();
        replace_number(&mut rng, &mut out);
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("a = ") && text.ends_with('\n'), "{text}");
        assert!(!text.contains("1.5"), "{text}");
    }
}
