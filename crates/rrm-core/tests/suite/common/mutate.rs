//! A small deterministic mutation fuzzer's input generator: seeded mutations of valid seed
//! inputs, byte-level for every parser and token-level for text ones. It draws only from
//! `rrm_core::rng::Rng`, so a (seed, iteration) pair names one input on every run and machine.

use rrm_core::rng::Rng;

/// Bytes worth setting: boundaries of signed and unsigned bytes, and the characters text
/// parsers split on or read as numbers.
const BYTES: &[u8] = b"\x00\xff\x7f\x80\x01\xfe0123456789-.,\n\r\t eEnaN+/";

/// Little-endian integers worth writing over counts, lengths and indices.
const INTS: &[u64] = &[
    0,
    1,
    2,
    0x7f,
    0x80,
    0xff,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0x1_0000_0000,
    0x7fff_ffff_ffff_ffff,
    0x8000_0000_0000_0000,
    u64::MAX,
];

/// f32 bit patterns worth writing over coordinates.
const FLOATS: &[f32] = &[
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    1e-45,
    -0.0,
    0.0,
    1.0,
];

/// Text that replaces a number: the values parsers mishandle (overflow, NaN, infinity, signed
/// zero, empty, integer limits, subnormals).
const NUMBERS: &[&str] = &[
    "",
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e400",
    "1e-320",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "infinity",
    "99999999999999999999",
    "18446744073709551616",
    "-9223372036854775808",
    "4294967295",
    "4294967296",
    "2147483648",
    "0.5",
    ".",
    "-",
    "1e",
    "0x10",
];

/// Text worth inserting: separators, line ends, a byte-order mark and invalid UTF-8.
const PIECES: &[&[u8]] = &[
    b",",
    b"\n",
    b"\r\n",
    b" ",
    b"\t",
    b"\xef\xbb\xbf",
    b"\xff",
    b"\xc3",
    b"/",
    b"-",
    b".",
    b"e",
];

/// How an input is mutated.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Bytes only: flips, interesting bytes, integers and floats, runs, splices.
    Binary,
    /// All of Binary's, plus number tokens and whole lines replaced, duplicated or removed.
    Text,
}

/// Makes inputs from seeds: each a seed with 1 to 4 stacked mutations, at most `max_len`
/// bytes (so each input's parse time and memory are bounded).
pub struct Mutator {
    rng: Rng,
    seeds: Vec<Vec<u8>>,
    kind: Kind,
    max_len: usize,
}

impl Mutator {
    pub fn new(seed: u64, seeds: Vec<Vec<u8>>, kind: Kind, max_len: usize) -> Mutator {
        assert!(!seeds.is_empty(), "a mutator needs a seed");
        Mutator {
            rng: Rng::new(seed),
            seeds,
            kind,
            max_len,
        }
    }

    /// Writes the next input into `out` (reused, so the loop does not allocate per input).
    pub fn next_into(&mut self, out: &mut Vec<u8>) {
        let s = self.below(self.seeds.len());
        out.clear();
        out.extend_from_slice(&self.seeds[s]);
        for _ in 0..1 + self.below(4) {
            self.mutate(out);
            out.truncate(self.max_len);
        }
    }

    /// Uniform in 0..n (0 when n is 0).
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            self.rng.below(n as u64) as usize
        }
    }

    /// A position in `d`, or its end (inserting there appends).
    fn at(&mut self, d: &[u8]) -> usize {
        self.below(d.len() + 1)
    }

    /// A run [a, b) in `d` of up to `max` bytes.
    fn run(&mut self, d: &[u8], max: usize) -> (usize, usize) {
        let a = self.below(d.len());
        let b = (a + 1 + self.below(max)).min(d.len());
        (a, b.max(a))
    }

    fn mutate(&mut self, d: &mut Vec<u8>) {
        let choices = if self.kind == Kind::Text { 15 } else { 11 };
        match self.below(choices) {
            0 => self.flip_bit(d),
            1 => self.set_byte(d),
            2 => self.insert_run(d),
            3 => self.delete_run(d),
            4 => self.duplicate_run(d),
            5 => self.splice(d),
            6 => d.truncate(self.at(d)),
            7 => self.repeat_chunk(d),
            8 => self.write_int(d),
            9 => self.write_float(d),
            10 => self.insert_piece(d),
            11 | 12 => self.replace_number(d),
            13 => self.replace_numbers_alike(d),
            _ => self.mutate_line(d),
        }
    }

    fn flip_bit(&mut self, d: &mut [u8]) {
        if !d.is_empty() {
            let k = self.below(d.len());
            d[k] ^= 1 << self.below(8);
        }
    }

    fn set_byte(&mut self, d: &mut [u8]) {
        if !d.is_empty() {
            let k = self.below(d.len());
            d[k] = if self.below(4) == 0 {
                self.rng.next_u64() as u8
            } else {
                BYTES[self.below(BYTES.len())]
            };
        }
    }

    /// Inserts 1 to 16 random bytes, or one interesting byte repeated.
    fn insert_run(&mut self, d: &mut Vec<u8>) {
        let (k, n) = (self.at(d), 1 + self.below(16));
        let run: Vec<u8> = if self.below(2) == 0 {
            (0..n).map(|_| self.rng.next_u64() as u8).collect()
        } else {
            vec![BYTES[self.below(BYTES.len())]; n]
        };
        d.splice(k..k, run);
    }

    fn delete_run(&mut self, d: &mut Vec<u8>) {
        if !d.is_empty() {
            let (a, b) = self.run(d, 32);
            d.drain(a..b);
        }
    }

    /// Copies a run of up to 64 bytes to another place.
    fn duplicate_run(&mut self, d: &mut Vec<u8>) {
        if !d.is_empty() {
            let (a, b) = self.run(d, 64);
            let run = d[a..b].to_vec();
            let k = self.at(d);
            d.splice(k..k, run);
        }
    }

    /// This input's head up to a point, then another seed's tail from a point.
    fn splice(&mut self, d: &mut Vec<u8>) {
        let other = self.below(self.seeds.len());
        let from = self.below(self.seeds[other].len() + 1);
        d.truncate(self.at(d));
        d.extend_from_slice(&self.seeds[other][from..]);
    }

    /// A chunk of up to 32 bytes repeated up to 512 times in place.
    fn repeat_chunk(&mut self, d: &mut Vec<u8>) {
        if !d.is_empty() {
            let (a, b) = self.run(d, 32);
            let times = 1 + self.below(512);
            let chunk = d[a..b].to_vec();
            let room = self.max_len.saturating_sub(d.len()) / chunk.len().max(1);
            let rep: Vec<u8> = chunk.repeat(times.min(room));
            d.splice(b..b, rep);
        }
    }

    /// An interesting integer, 1, 2, 4 or 8 bytes little-endian, over the bytes at a point.
    fn write_int(&mut self, d: &mut [u8]) {
        let width = 1 << self.below(4);
        if d.len() >= width {
            let k = self.below(d.len() - width + 1);
            let v = INTS[self.below(INTS.len())];
            d[k..k + width].copy_from_slice(&v.to_le_bytes()[..width]);
        }
    }

    fn write_float(&mut self, d: &mut [u8]) {
        if d.len() >= 4 {
            let k = self.below(d.len() - 3);
            let v = FLOATS[self.below(FLOATS.len())];
            d[k..k + 4].copy_from_slice(&v.to_le_bytes());
        }
    }

    fn insert_piece(&mut self, d: &mut Vec<u8>) {
        let k = self.at(d);
        let p = PIECES[self.below(PIECES.len())];
        d.splice(k..k, p.iter().copied());
    }

    /// Replaces one number token (a run of digits with its sign, point and exponent) by one
    /// of `NUMBERS`.
    fn replace_number(&mut self, d: &mut Vec<u8>) {
        let tokens = number_tokens(d);
        if tokens.is_empty() {
            return;
        }
        let (a, b) = tokens[self.below(tokens.len())];
        let n = NUMBERS[self.below(NUMBERS.len())];
        d.splice(a..b, n.bytes());
    }

    /// Replaces each number token, with odds 1/2, by one value of `NUMBERS`: what makes two
    /// fields that are combined (two eyes averaged, a screen's bounds) extreme together.
    fn replace_numbers_alike(&mut self, d: &mut Vec<u8>) {
        let n = NUMBERS[self.below(NUMBERS.len())];
        // Back to front, so the earlier tokens' positions still hold.
        for (a, b) in number_tokens(d).into_iter().rev() {
            if self.below(2) == 0 {
                d.splice(a..b, n.bytes());
            }
        }
    }

    /// Duplicates, removes or swaps whole lines (order and repetition are what time checks and
    /// headers depend on).
    fn mutate_line(&mut self, d: &mut Vec<u8>) {
        let mut lines: Vec<Vec<u8>> = d.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
        let (i, j) = (self.below(lines.len()), self.below(lines.len()));
        match self.below(3) {
            0 => {
                let l = lines[i].clone();
                lines.insert(j, l);
            }
            1 => {
                lines.remove(i);
            }
            _ => lines.swap(i, j),
        }
        *d = lines.join(&b'\n');
    }
}

/// The [start, end) of each number-like token: a digit run with the sign, point, exponent
/// and letters (nan, inf) around it.
fn number_tokens(d: &[u8]) -> Vec<(usize, usize)> {
    let part = |b: u8| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'-' | b'+');
    let mut out = vec![];
    let mut i = 0;
    while i < d.len() {
        if !part(d[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < d.len() && part(d[i]) {
            i += 1;
        }
        if d[start..i].iter().any(u8::is_ascii_digit) {
            out.push((start, i));
        }
    }
    out
}
