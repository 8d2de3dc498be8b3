//! Byte and token mutations of a seed input, the kind that finds parser bugs in text formats
//! (numbers swapped for edge values, lines dropped or repeated, keys spliced in) and in binary
//! ones (bit flips, truncation, chunk copies, headers with extreme values).

use rand::Rng;
use rand_pcg::Pcg64Mcg;

/// Numbers that sit on edges: zero, signs, f32 overflow and underflow, u32 / i64 limits, NaN, Inf.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "0.5",
    "-0.5",
    "1e30",
    "-1e30",
    "1e39",
    "1e-45",
    "1e-30",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "65504",
    "16384",
    "16385",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999",
    "0x10",
    "1_000",
];

/// Fragments of the formats under test, spliced in at random places.
const TOKENS: &[&str] = &[
    "\n",
    " ",
    "/",
    "//",
    "-",
    "=",
    "[",
    "]",
    "[[",
    "]]",
    "\"",
    "'",
    "#",
    ",",
    ".",
    "\r\n",
    "\0",
    "v ",
    "vt ",
    "vn ",
    "f ",
    "l ",
    "o ",
    "g ",
    "mtllib ",
    "usemtl ",
    "\nf 1 2 3\n",
    "\nf -1/-1/-1 -2/-2/-2 -3/-3/-3\n",
    "\nv 1 2 3 4\n",
    "\nvt 0.5\n",
    "[camera]\n",
    "[[light]]\n",
    "[mesh]\n",
    "[material]\n",
    "[render]\n",
    "[environment]\n",
    "[animation]\n",
    "light = []\n",
    "kind = \"point\"\n",
    "kind = \"directional\"\n",
    "primitive = \"sphere\"\n",
    "primitive = \"head\"\n",
    "obj = \"../obj/tri.obj\"\n",
    "albedo_map = \"../images/rgb8.png\"\n",
    "map = \"../images/env.exr\"\n",
    "preset = \"skin1\"\n",
    "gaussians = [[0.1, 1, 1, 1], [1, 0, 0, 0]]\n",
    "[[layer]]\n",
];

/// Applies 1 to 4 random mutations to `input`; `others` are inputs of the same kind to splice from.
pub fn mutate(rng: &mut Pcg64Mcg, input: &[u8], others: &[&[u8]]) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..rng.gen_range(1..=4) {
        mutate_once(rng, &mut out, others);
    }
    out
}

fn mutate_once(rng: &mut Pcg64Mcg, b: &mut Vec<u8>, others: &[&[u8]]) {
    let len = b.len();
    let at = |rng: &mut Pcg64Mcg| if len == 0 { 0 } else { rng.gen_range(0..=len) };
    match rng.gen_range(0..11) {
        // Flip a bit.
        0 if len > 0 => {
            let i = rng.gen_range(0..len);
            b[i] ^= 1 << rng.gen_range(0..8);
        }
        // Set a byte to an extreme value.
        1 if len > 0 => {
            let i = rng.gen_range(0..len);
            b[i] = [0x00, 0xFF, 0x7F, 0x80, b'\n', b'9', b'-', b'.'][rng.gen_range(0..8)];
        }
        // Delete a run.
        2 if len > 0 => {
            let i = rng.gen_range(0..len);
            let n = rng.gen_range(1..=16.min(len - i));
            b.drain(i..i + n);
        }
        // Repeat a run somewhere else.
        3 if len > 0 => {
            let i = rng.gen_range(0..len);
            let n = rng.gen_range(1..=64.min(len - i));
            let chunk = b[i..i + n].to_vec();
            let j = at(rng).min(b.len());
            b.splice(j..j, chunk);
        }
        // Truncate.
        4 if len > 1 => b.truncate(rng.gen_range(0..len)),
        // Insert random bytes.
        5 => {
            let j = at(rng);
            let n = rng.gen_range(1..=8);
            let bytes: Vec<u8> = (0..n).map(|_| rng.gen()).collect();
            b.splice(j..j, bytes);
        }
        // Replace a number token by an edge value.
        6 | 7 => {
            if let Some((s, e)) = pick_number(rng, b) {
                let n = NUMBERS[rng.gen_range(0..NUMBERS.len())];
                b.splice(s..e, n.bytes());
            }
        }
        // Insert a format fragment.
        8 => {
            let j = at(rng);
            let t = TOKENS[rng.gen_range(0..TOKENS.len())];
            b.splice(j..j, t.bytes());
        }
        // Splice the tail of another input of the same kind.
        9 if !others.is_empty() => {
            let other = others[rng.gen_range(0..others.len())];
            if !other.is_empty() {
                let from = rng.gen_range(0..other.len());
                b.truncate(at(rng));
                b.extend_from_slice(&other[from..]);
            }
        }
        // Drop or duplicate a whole line.
        _ => {
            let lines: Vec<usize> = std::iter::once(0)
                .chain(
                    b.iter()
                        .enumerate()
                        .filter(|(_, c)| **c == b'\n')
                        .map(|(i, _)| i + 1),
                )
                .filter(|&i| i < len)
                .collect();
            if let Some(&start) = lines.get(rng.gen_range(0..lines.len().max(1))) {
                let end = b[start..]
                    .iter()
                    .position(|c| *c == b'\n')
                    .map_or(len, |p| start + p + 1);
                if rng.gen_bool(0.5) {
                    b.drain(start..end);
                } else {
                    let line = b[start..end].to_vec();
                    b.splice(start..start, line);
                }
            }
        }
    }
}

/// A random run of ASCII digits (with a leading sign or a decimal point inside) in `b`.
fn pick_number(rng: &mut Pcg64Mcg, b: &[u8]) -> Option<(usize, usize)> {
    let is_num = |c: u8| c.is_ascii_digit() || c == b'.' || c == b'-' || c == b'e';
    let starts: Vec<usize> = (0..b.len())
        .filter(|&i| b[i].is_ascii_digit() && (i == 0 || !is_num(b[i - 1])))
        .collect();
    if starts.is_empty() {
        return None;
    }
    let mut s = starts[rng.gen_range(0..starts.len())];
    if s > 0 && b[s - 1] == b'-' {
        s -= 1;
    }
    let e = (s + 1..=b.len())
        .find(|&e| e == b.len() || !is_num(b[e]))
        .unwrap_or(b.len());
    Some((s, e))
}
