//! Every corpus layer with some of its number literals replaced by extremes (inf, nan,
//! 3.5e38 in a float, 1e-30, exposure-sized 200, integer limits, subnormals) and some
//! attributes retyped to another width: the check must finish without a panic, with
//! every finding placed inside its file, and the JSON report must serialize.
//! `LUXLINT_EXTREME_CASES` sets how many mutated layers (default 300), `LUXLINT_EXTREME_SEED`
//! the first seed.

#[path = "support/corpus_layers.rs"]
mod corpus_layers;
#[path = "support/env_number.rs"]
mod env_number;

use luxlint::check::{Options, check_file_on};

const EXTREMES: &[&str] = &[
    "inf",
    "-inf",
    "nan",
    "3.5e38",
    "-3.5e38",
    "1e308",
    "-1e308",
    "1e-30",
    "-1e-30",
    "0",
    "-0",
    "200",
    "-200",
    "1e-320",
    "65504",
    "65520",
    "4294967296",
    "-2147483649",
    "2147483647",
    "-9223372036854775808",
    "18446744073709551615",
    "1e-45",
];

/// The same values read at another width, or as another kind.
const RETYPES: &[(&str, &str)] = &[
    ("float ", "half "),
    ("float ", "double "),
    ("float3 ", "half3 "),
    ("double3 ", "float3 "),
    ("color3f ", "color3h "),
    ("double ", "half "),
    ("float inputs", "int inputs"),
];

/// A small deterministic generator (64-bit LCG, high bits): no dependency, same cases on
/// every machine.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

/// The byte ranges of the number literals of `text`: digits with an optional sign,
/// fraction and exponent, not part of a name or a longer token.
fn number_literals(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let is_word = |b: u8| b.is_ascii_alphanumeric() || b == b'_' || b == b':' || b == b'.';
    let mut found = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = (bytes[i].is_ascii_digit()
            || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)))
            && (i == 0 || !is_word(bytes[i - 1]));
        if !starts {
            i += 1;
            continue;
        }
        let mut end = i + 1;
        while end < bytes.len()
            && (bytes[end].is_ascii_digit()
                || bytes[end] == b'.'
                || ((bytes[end] == b'e' || bytes[end] == b'E')
                    && bytes
                        .get(end + 1)
                        .is_some_and(|b| b.is_ascii_digit() || *b == b'-' || *b == b'+'))
                || ((bytes[end] == b'-' || bytes[end] == b'+')
                    && matches!(bytes[end - 1], b'e' | b'E')))
        {
            end += 1;
        }
        if end == bytes.len() || !is_word(bytes[end]) {
            found.push((i, end));
        }
        i = end;
    }
    found
}

/// `text` with up to six of its number literals replaced by extremes and up to three
/// attributes retyped. The first line (the cookie) is kept.
fn mutate(text: &str, rng: &mut Lcg) -> String {
    let body_start = text.find('\n').unwrap_or(text.len());
    let (head, body) = text.split_at(body_start);
    let mut body = body.to_string();
    let literals = number_literals(&body);
    if !literals.is_empty() {
        let mut chosen: Vec<(usize, usize)> = (0..1 + rng.below(6))
            .map(|_| literals[rng.below(literals.len())])
            .collect();
        chosen.sort();
        chosen.dedup();
        for &(start, end) in chosen.iter().rev() {
            body.replace_range(start..end, EXTREMES[rng.below(EXTREMES.len())]);
        }
    }
    for _ in 0..rng.below(4) {
        let (from, to) = RETYPES[rng.below(RETYPES.len())];
        let at: Vec<usize> = body.match_indices(from).map(|(at, _)| at).collect();
        if !at.is_empty() {
            let start = at[rng.below(at.len())];
            body.replace_range(start..start + from.len(), to);
        }
    }
    format!("{head}{body}")
}

#[test]
fn number_literals_are_found_whole_and_only_outside_names() {
    let text = "float inputs:x = -1.5e-3\nint3 a = (1, 22, 3)\ndef \"P2\" { float x2 = .5 }";
    let found: Vec<&str> = number_literals(text)
        .into_iter()
        .map(|(a, b)| &text[a..b])
        .collect();
    assert_eq!(found, ["-1.5e-3", "1", "22", "3"]);
}

#[test]
fn checks_of_layers_with_extreme_numbers_finish_and_report() {
    let cases = env_number::env_number("LUXLINT_EXTREME_CASES", 300);
    let seed = env_number::env_number("LUXLINT_EXTREME_SEED", 1);
    let layers = corpus_layers::corpus_layers();
    assert!(layers.len() > 20, "the corpus has layers");
    let root = std::env::temp_dir().join(format!("luxlint-extremes-{}", std::process::id()));
    let options = Options::default();
    let mut with_findings = 0;
    for case in 0..cases {
        let mut rng = Lcg(seed.wrapping_add(case).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let original = &layers[rng.below(layers.len())];
        let dir = root.join(format!("c{case}"));
        std::fs::create_dir_all(&dir).unwrap();
        // The layer's neighbours (sublayers, references, IES files) come along.
        for entry in std::fs::read_dir(original.parent().unwrap()).unwrap() {
            let path = entry.unwrap().path();
            if path.is_file() {
                std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
            }
        }
        let text = std::fs::read_to_string(original).unwrap();
        let mutated = mutate(&text, &mut rng);
        let layer = dir.join(original.file_name().unwrap());
        std::fs::write(&layer, &mutated).unwrap();
        let report = check_file_on(&layer, &options, 2);
        let lines = mutated.lines().count() as u32 + 1;
        for d in &report.diagnostics {
            if d.position.file.ends_with(original.file_name().unwrap()) {
                assert!(
                    (1..=lines).contains(&d.position.line),
                    "case {case} ({}): {} at line {} of {lines}",
                    original.display(),
                    d.rule,
                    d.position.line
                );
            }
        }
        serde_json::to_string(&report.diagnostics)
            .unwrap_or_else(|e| panic!("case {case} ({}): {e}", original.display()));
        with_findings += usize::from(!report.diagnostics.is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }
    std::fs::remove_dir_all(&root).ok();
    assert!(
        with_findings as u64 > cases / 2,
        "the mutated layers are checked (findings in {with_findings} of {cases})"
    );
}
