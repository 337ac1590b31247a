//! Structure-aware mutations of text files: the operators work on the tokens a loader cares about
//! (numbers, names, lines, fields, nesting) rather than on random bytes alone, so that most mutants get
//! past the tokenizer and reach the checks behind it.

/// SplitMix64: tiny, seedable and reproducible from one `u64`, which is all a case's index needs to
/// replay it.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The generator of input `index` of a run: inputs are independent of the thread that ran them,
    /// so `--seed S --replay I` reproduces any one.
    pub fn for_case(seed: u64, target: &str, index: u64) -> Self {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in target.bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        let mut r = Self(seed ^ h ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        r.next_u64();
        r
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// The number spellings that break parsers and range checks: non-finite, overflowing, subnormal,
/// signed zero, integer-boundary, hexadecimal, empty and not-a-number text.
pub const SPECIAL_NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "Infinity",
    "1e308",
    "1e309",
    "-1e309",
    "1.7976931348623157e308",
    "4.9e-324",
    "1e-320",
    "0",
    "-0",
    "-0.0",
    "-1",
    "1",
    "2",
    "7",
    "1e6",
    "-1e6",
    "1e18",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "99999999999999999999999999999",
    "0x10",
    "1_000",
    "+1",
    ".5",
    "5.",
    "1e",
    "--1",
    "",
    " ",
    "\"\"",
    "null",
    "true",
    "[]",
    "{}",
];

/// Characters worth inserting: structure (quotes, brackets, separators), whitespace, a BOM, a
/// non-ASCII letter and a control character.
const INSERTS: &[&str] = &[
    "<",
    ">",
    "/>",
    "\"",
    "'",
    "=",
    ",",
    ";",
    ":",
    "\n",
    "\r\n",
    "\t",
    " ",
    "{",
    "}",
    "[",
    "]",
    "#",
    "-",
    ".",
    "e",
    "0",
    "9",
    "\0",
    "\u{feff}",
    "é",
    "\u{2028}",
    "&amp;",
    "&#0;",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "\\",
    "\\u0000",
];

/// The nesting syntax of a file kind, for the deep-nesting operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    Xml,
    Json,
    Csv,
}

/// Byte ranges of the number-like tokens of `text` (a digit, or a sign or point before one, then
/// digits, points, exponents and signs).
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let starts = text[i].is_ascii_digit()
            || ((text[i] == b'-' || text[i] == b'.')
                && text.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (text[i - 1].is_ascii_alphabetic() || text[i - 1] == b'_');
        if starts && !after_word {
            let s = i;
            i += 1;
            while i < text.len()
                && (text[i].is_ascii_digit()
                    || matches!(text[i], b'.' | b'e' | b'E')
                    || ((text[i] == b'-' || text[i] == b'+') && matches!(text[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Byte ranges of the word tokens (letters, digits, `_`, `-`) of `text` that start with a letter.
fn words(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        // Not the exponent of a number (the `e` of 1.5e-3).
        let after_number = i > 0 && (text[i - 1].is_ascii_digit() || text[i - 1] == b'.');
        if text[i].is_ascii_alphabetic() && !after_number {
            let s = i;
            while i < text.len()
                && (text[i].is_ascii_alphanumeric() || text[i] == b'_' || text[i] == b'-')
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn lines(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut s = 0;
    for (i, &b) in text.iter().enumerate() {
        if b == b'\n' {
            out.push((s, i + 1));
            s = i + 1;
        }
    }
    if s < text.len() {
        out.push((s, text.len()));
    }
    out
}

fn splice(text: &mut Vec<u8>, (s, e): (usize, usize), with: &[u8]) {
    text.splice(s..e, with.iter().copied());
}

/// Swaps two disjoint ranges of `text` (a before b).
fn swap(text: &mut Vec<u8>, a: (usize, usize), b: (usize, usize)) {
    let (a, b) = if a.0 <= b.0 { (a, b) } else { (b, a) };
    if a.1 > b.0 {
        return;
    }
    let first = text[a.0..a.1].to_vec();
    let second = text[b.0..b.1].to_vec();
    splice(text, b, &first);
    splice(text, a, &second);
}

/// The largest input a mutation may grow to, so that growth operators stacked on a large seed stay
/// within a loader's time per input.
const MAX_GROWTH: usize = 4;

/// One to four stacked mutations of `seed`.
pub fn mutate(seed: &[u8], syntax: Syntax, rng: &mut Rng) -> Vec<u8> {
    let mut t = seed.to_vec();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        mutate_once(&mut t, syntax, rng);
        if t.len() > MAX_GROWTH * seed.len().max(256) {
            t.truncate(MAX_GROWTH * seed.len().max(256));
        }
    }
    t
}

fn mutate_once(t: &mut Vec<u8>, syntax: Syntax, rng: &mut Rng) {
    let len = t.len();
    match rng.below(14) {
        // Flip a low bit of a byte: ASCII stays ASCII, so the text stays text.
        0 if len > 0 => {
            let i = rng.below(len);
            t[i] ^= 1 << rng.below(7);
        }
        1 => {
            let i = rng.below(len + 1);
            let s = rng.pick(INSERTS).as_bytes();
            t.splice(i..i, s.iter().copied());
        }
        2 if len > 0 => {
            let s = rng.below(len);
            let e = (s + 1 + rng.below(16)).min(len);
            t.drain(s..e);
        }
        // Number replacement, the most productive operator: range and finiteness checks.
        3..=5 => {
            let nums = numbers(t);
            if nums.is_empty() {
                return;
            }
            let r = *rng.pick(&nums);
            let with = if rng.chance(0.8) {
                rng.pick(SPECIAL_NUMBERS).to_string()
            } else {
                format!("{}", rng.range(-10.0, 10.0))
            };
            splice(t, r, with.as_bytes());
        }
        // A name replaced by another of the file's names, or emptied: dangling references, duplicates.
        6 => {
            let ws = words(t);
            if ws.is_empty() {
                return;
            }
            let r = *rng.pick(&ws);
            let with = if rng.chance(0.8) {
                let o = *rng.pick(&ws);
                t[o.0..o.1].to_vec()
            } else {
                Vec::new()
            };
            splice(t, r, &with);
        }
        7 => {
            let ls = lines(t);
            if !ls.is_empty() {
                let r = *rng.pick(&ls);
                t.drain(r.0..r.1);
            }
        }
        8 => {
            let ls = lines(t);
            if !ls.is_empty() {
                let r = *rng.pick(&ls);
                let copy = t[r.0..r.1].to_vec();
                let at = rng.pick(&ls).0;
                t.splice(at..at, copy);
            }
        }
        9 => {
            let ls = lines(t);
            if ls.len() > 1 {
                let (a, b) = (*rng.pick(&ls), *rng.pick(&ls));
                swap(t, a, b);
            }
        }
        10 if len > 0 => t.truncate(rng.below(len)),
        // Two numbers, or two fields of a line, swap places: shapes and orders that disagree.
        11 => {
            if syntax == Syntax::Csv && rng.chance(0.5) {
                let ls = lines(t);
                if ls.is_empty() {
                    return;
                }
                let (s, e) = *rng.pick(&ls);
                let line = t[s..e].to_vec();
                let mut fields: Vec<&[u8]> = line.split(|&b| b == b',').collect();
                if fields.len() > 1 {
                    let (i, j) = (rng.below(fields.len()), rng.below(fields.len()));
                    fields.swap(i, j);
                    if rng.chance(0.3) {
                        fields.remove(rng.below(fields.len()));
                    }
                    splice(t, (s, e), &fields.join(&b","[..]));
                }
            } else {
                let nums = numbers(t);
                if nums.len() > 1 {
                    swap(t, *rng.pick(&nums), *rng.pick(&nums));
                }
            }
        }
        12 => {
            let depth = *rng.pick(&[2usize, 64, 200, 5000]);
            let (open, close): (&str, &str) = match syntax {
                Syntax::Xml => ("<a>", "</a>"),
                Syntax::Json => {
                    if rng.chance(0.5) {
                        ("[", "]")
                    } else {
                        ("{\"a\":", "}")
                    }
                }
                Syntax::Csv => ("\"", "\""),
            };
            let mut nest = open.repeat(depth);
            if rng.chance(0.7) {
                nest.push_str(&close.repeat(depth));
            }
            let i = rng.below(len + 1);
            t.splice(i..i, nest.bytes());
        }
        // A chunk copied elsewhere: duplicated elements, keys and rows.
        _ if len > 0 => {
            let s = rng.below(len);
            let e = (s + 1 + rng.below(400)).min(len);
            let chunk = t[s..e].to_vec();
            let at = rng.below(len + 1);
            t.splice(at..at, chunk);
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_words_are_found() {
        let t = b"<a x=\"1.5e-3 -2\" y7=\"3\"/>,x2";
        let n: Vec<&[u8]> = numbers(t).iter().map(|&(s, e)| &t[s..e]).collect();
        assert_eq!(n, [&b"1.5e-3"[..], b"-2", b"3"]);
        let w: Vec<&[u8]> = words(t).iter().map(|&(s, e)| &t[s..e]).collect();
        assert_eq!(w, [&b"a"[..], b"x", b"y7", b"x2"]);
    }

    #[test]
    fn cases_replay_and_mutants_differ() {
        let seed = b"a,b,c\n1,2,3\n4,5,6\n";
        let m = |i| mutate(seed, Syntax::Csv, &mut Rng::for_case(1, "t", i));
        assert_eq!(m(3), m(3));
        let distinct: std::collections::HashSet<Vec<u8>> = (0..200).map(m).collect();
        assert!(distinct.len() > 150, "{}", distinct.len());
    }
}
