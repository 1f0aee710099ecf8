//! Reading one large layer on several threads. The text is cut, by its line layout only,
//! at lines that open a prim statement; a worker reads sibling prims from each cut while
//! the calling thread reads from the top. A worker's prims are used only where the
//! calling thread arrives at that cut exactly between two items of the same prim, at the
//! same depth and reader state: then they are what it would have read itself. Anywhere
//! else (a cut inside a string, a guess of the parent that the text does not bear out)
//! the calling thread reads on, so the result and the first error are the sequential ones.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use super::model::PrimSpec;

/// Layers smaller than this are read on one thread: splitting would cost more than it saves.
pub const PARALLEL_BYTES: usize = 4 << 20;

/// How many lines past a cut's target are searched for the shallowest prim line, and
/// how far past the best one so far: the search is on the calling thread's path, and a
/// layer of long lines (mesh arrays) would otherwise be searched to its end.
const SEARCHED_LINES: usize = 4096;
const SEARCHED_BYTES: usize = 1 << 20;

/// What a worker read from its cut.
pub(crate) struct ChunkParse {
    /// The path of the prim whose items it read ("" for root prims), from the indentation
    /// of the lines above the cut.
    pub parent: String,
    pub prims: Vec<PrimSpec>,
    /// Where the sequential read goes on after these prims: right after the last one (or
    /// at the cut when there is none).
    pub resume: usize,
    /// The reader's `untyped_samples_pending` at `resume`.
    pub pending: bool,
}

/// A cut handed to a worker, and where its result arrives (None: the lines above the cut
/// do not name its parent).
pub(crate) struct Chunk {
    pub start: usize,
    pub result: mpsc::Receiver<Option<ChunkParse>>,
}

/// Tells the workers to stop when the calling thread no longer needs their prims.
pub(crate) struct Cancel(AtomicBool);

impl Cancel {
    pub(crate) fn new() -> Self {
        Cancel(AtomicBool::new(false))
    }

    pub(crate) fn set(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub(crate) fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Up to `chunks - 1` cuts in `text[from..]`, about evenly spaced, in increasing order:
/// each the first byte of the least indented `def` / `over` / `class` line shortly after
/// its even share, so that a worker reads as many siblings as possible.
pub(crate) fn cuts(text: &str, from: usize, chunks: usize) -> Vec<usize> {
    let share = (text.len() - from) / chunks.max(1);
    let mut cuts: Vec<usize> = Vec::new();
    for k in 1..chunks {
        let target = from + share * k;
        let limit = (target + share).min(text.len());
        if let Some(cut) = shallowest_prim_line(text, target, limit)
            && cuts.last().is_none_or(|&last| last < cut)
        {
            cuts.push(cut);
        }
    }
    cuts
}

/// The least indented prim line starting in `text[from..limit]` (the first of equals),
/// among the first [`SEARCHED_LINES`] lines.
fn shallowest_prim_line(text: &str, mut from: usize, mut limit: usize) -> Option<usize> {
    // Both ends may fall inside a character (the text's end is a boundary).
    while !text.is_char_boundary(from) {
        from += 1;
    }
    while !text.is_char_boundary(limit) {
        limit += 1;
    }
    let mut best: Option<(usize, usize)> = None;
    let line_ends = text[from..limit]
        .match_indices('\n')
        .map(|(at, _)| from + at);
    for line_end in line_ends.take(SEARCHED_LINES) {
        let line = line_end + 1;
        if best.is_some_and(|(first, _)| line > first + SEARCHED_BYTES) {
            break;
        }
        let indent = indentation(&text.as_bytes()[line..]);
        if best.is_some_and(|(_, shallowest)| shallowest <= indent) {
            continue;
        }
        if prim_keyword_len(&text[line + indent..]).is_some() {
            best = Some((line + indent, indent));
            if indent == 0 {
                break;
            }
        }
    }
    best.map(|(at, _)| at)
}

fn indentation(line: &[u8]) -> usize {
    line.iter()
        .take_while(|&&b| b == b' ' || b == b'\t')
        .count()
}

/// The length of a leading `def` / `over` / `class` and the blank after it.
fn prim_keyword_len(text: &str) -> Option<usize> {
    ["def", "over", "class"].iter().find_map(|word| {
        let rest = text.strip_prefix(word)?;
        rest.starts_with([' ', '\t']).then_some(word.len() + 1)
    })
}

/// The prim name a header line (`def Type "name" (`) declares, if it has that shape.
fn header_name(line: &str) -> Option<&str> {
    let rest = line[prim_keyword_len(line)?..].trim_start_matches([' ', '\t']);
    let rest = match rest.strip_prefix('"') {
        Some(quoted) => quoted,
        None => {
            let type_end = rest.find([' ', '\t'])?;
            rest[type_end..]
                .trim_start_matches([' ', '\t'])
                .strip_prefix('"')?
        }
    };
    let name = &rest[..rest.find('"')?];
    let simple = !name.is_empty()
        && !name.starts_with(|c: char| c.is_ascii_digit())
        && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
    simple.then_some(name)
}

fn line_start(text: &str, at: usize) -> usize {
    text[..at].rfind('\n').map_or(0, |i| i + 1)
}

/// The path and depth of the prim whose items include the statement at `start`, as the
/// indentation of the lines above tells it: each less indented header line, skipping
/// `{` and `)` lines, is the next ancestor. None when some other less indented line comes
/// first (the text does not have the layout this relies on).
pub(crate) fn enclosing_prim(text: &str, start: usize) -> Option<(String, usize)> {
    let line = line_start(text, start);
    let mut indent = start - line;
    let mut names: Vec<&str> = Vec::new();
    let mut end = line;
    while indent > 0 {
        let (above, blanks, line_end) = less_indented_line(text, end, indent)?;
        let body = text[above + blanks..line_end].trim_end();
        end = above;
        if body == "{" || body == ")" {
            continue;
        }
        names.push(header_name(body)?);
        indent = blanks;
    }
    let depth = names.len();
    let path = names.iter().rev().map(|name| format!("/{name}")).collect();
    Some((path, depth))
}

/// The nearest line above the one starting at `line` that has text and fewer than
/// `indent` leading blanks: its start, its indentation and its end. The lines between can
/// be a million short ones or a few of megabytes: they are found by one reverse memchr
/// iteration (vectorised, and set up once: a search of its own per line, eight bytes at a
/// time, was 1.7% of a light-heavy check's instructions and a tenth of a geometry
/// layer's); a line's indentation is then read from its start.
fn less_indented_line(text: &str, line: usize, indent: usize) -> Option<(usize, usize, usize)> {
    let bytes = text.as_bytes();
    let mut end = line.checked_sub(1)?;
    let mut newlines_above = memchr::memrchr_iter(b'\n', &bytes[..end]);
    loop {
        let start = newlines_above.next().map_or(0, |at| at + 1);
        // Nearly every line passed over starts with `indent` spaces: one compare of a
        // word says so (a shorter or tabbed line takes the exact test below).
        if let Some(head) = bytes.get(start..start + 8)
            && (1..=8).contains(&indent)
        {
            let mask = u64::MAX >> (64 - 8 * indent);
            let word = u64::from_le_bytes(head.try_into().unwrap_or_default());
            if word & mask == u64::from_le_bytes([b' '; 8]) & mask {
                end = start.checked_sub(1)?;
                continue;
            }
        }
        let blanks = indentation(&bytes[start..end.min(start + indent)]);
        let has_text = bytes[start + blanks..end]
            .iter()
            .any(|b| !b.is_ascii_whitespace());
        if blanks < indent && has_text {
            return Some((start, blanks, end));
        }
        end = start.checked_sub(1)?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeded::Seeded;
    use crate::usda::HeaderMode;
    use crate::usda::parser::read_in_chunks;
    use std::path::Path;

    /// The `.usda` layers of the corpus and, where `../shared` is present, the conformance
    /// layers (`.sdf` ones too, read as usd-core imports them), in a fixed order.
    fn layers() -> Vec<(String, HeaderMode)> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut paths = Vec::new();
        let mut folders = vec![
            root.join("corpus"),
            root.join("../shared/conformance/layers"),
        ];
        while let Some(folder) = folders.pop() {
            let Ok(entries) = std::fs::read_dir(&folder) else {
                continue;
            };
            for entry in entries.flatten() {
                let path = entry.path();
                let mode = match path.extension().and_then(|e| e.to_str()) {
                    Some("usda") => HeaderMode::Usda,
                    Some("sdf") => HeaderMode::Import,
                    _ if path.is_dir() => {
                        folders.push(path);
                        continue;
                    }
                    _ => continue,
                };
                paths.push((path, mode));
            }
        }
        paths.sort_by(|a, b| a.0.cmp(&b.0));
        paths
            .into_iter()
            .filter_map(|(p, mode)| Some((std::fs::read_to_string(p).ok()?, mode)))
            .collect()
    }

    fn layer_texts() -> Vec<String> {
        let usda = layers().into_iter().filter(|(_, m)| *m == HeaderMode::Usda);
        usda.map(|(text, _)| text).collect()
    }

    /// The text after a layer's header and metadata: its root statements.
    fn root_part(text: &str) -> &str {
        let mut rest = &text[text.find('\n').map_or(text.len(), |i| i + 1)..];
        if let Some(open) = rest.trim_start().strip_prefix('(') {
            // Layer metadata: up to the first line that is just `)`.
            rest = open.find("\n)\n").map_or("", |end| &open[end + 3..]);
        }
        rest
    }

    /// Many layers glued into one: each layer's root statements as the children of a root
    /// prim of their own, indented (`nested`), or all at the root.
    fn glued(texts: &[String], nested: bool) -> String {
        let mut out = String::from("#usda 1.0\n(\n    doc = \"glued\"\n)\n\n");
        for (i, text) in texts.iter().enumerate() {
            let body = root_part(text);
            if nested {
                out.push_str(&format!("def Scope \"Layer_{i}\"\n{{\n"));
                for line in body.lines() {
                    out.push_str("    ");
                    out.push_str(line);
                    out.push('\n');
                }
                out.push_str("}\n\n");
            } else {
                out.push_str(body);
                out.push('\n');
            }
        }
        out
    }

    /// The sequential read and the reads in 2 to 5 chunks agree: the same layer (compared
    /// as Debug text, which shows every span and value, NaN included) or the same error.
    /// Returns how many workers' reads were used.
    fn assert_same_reads(text: &str, what: &str) -> usize {
        assert_same_reads_in(text, HeaderMode::Usda, what)
    }

    fn assert_same_reads_in(text: &str, mode: HeaderMode, what: &str) -> usize {
        let show =
            |read: &Result<crate::usda::model::Layer, crate::usda::ParseError>| format!("{read:?}");
        let (sequential, none) = read_in_chunks(text, mode, 1);
        assert_eq!(none, 0);
        let expected = show(&sequential);
        let mut used = 0;
        for chunks in 2..=5 {
            let (read, chunks_used) = read_in_chunks(text, mode, chunks);
            if show(&read) != expected {
                let (a, b) = (read.as_ref().err(), sequential.as_ref().err());
                panic!(
                    "{what}, {chunks} chunks: differs from the sequential read ({a:?} vs {b:?})"
                );
            }
            used += chunks_used;
        }
        used
    }

    /// A seeded layer of nested prims written for the cuts, with one hazard for them at a
    /// time (`hazard` 0 is none): 1, children that repeat a sibling's name; 2, valueless
    /// samples of an unknown type, after which usd-core fails on a sibling's apiSchemas;
    /// 3, indentation that misleads about the parent. Relative targets make every prim's
    /// content depend on its path; properties and orders after children end a worker's run.
    fn generated_layer(seeded: &mut Seeded, prims: usize, hazard: usize) -> String {
        let mut out = String::from("#usda 1.0\n");
        let mut budget = prims;
        let mut root = 0;
        while budget > 0 {
            out.push_str(&format!("def Scope \"R{root}\"\n{{\n"));
            generated_children(seeded, &mut out, 1, &mut budget, hazard);
            out.push_str("}\n");
            root += 1 + usize::from(seeded.below(30) != 0);
            budget = budget.saturating_sub(1);
        }
        out
    }

    fn generated_children(
        seeded: &mut Seeded,
        out: &mut String,
        depth: usize,
        budget: &mut usize,
        hazard: usize,
    ) {
        let children = if depth < 4 { seeded.below(8) } else { 0 };
        for i in 0..children {
            if *budget == 0 {
                return;
            }
            *budget -= 1;
            let misleading = hazard == 3 && seeded.below(20) == 0;
            let pad = "    ".repeat(depth - usize::from(misleading));
            let name = if hazard == 1 && seeded.below(200) == 0 {
                0
            } else {
                i
            };
            let schemas = if seeded.below(4) == 0 {
                " (\n    prepend apiSchemas = [\"ShapingAPI\"]\n)"
            } else {
                ""
            };
            out.push_str(&format!("{pad}def Xform \"P{name}\"{schemas}\n{pad}{{\n"));
            out.push_str(&format!("{pad}    rel r = <../P{}>\n", seeded.below(8)));
            generated_children(seeded, out, depth + 1, budget, hazard);
            match seeded.below(16) {
                0 if hazard == 2 && seeded.below(4) == 0 => {
                    out.push_str(&format!("{pad}    custom notAType u.timeSamples = {{ }}\n"))
                }
                1 => out.push_str(&format!("{pad}    float late = 1\n")),
                2 => out.push_str(&format!("{pad}    reorder nameChildren = [\"P1\"]\n")),
                _ => {}
            }
            out.push_str(&format!("{pad}}}\n"));
            if seeded.below(3) == 0 {
                out.push('\n');
            }
        }
    }

    /// Generated layers with every hazard for a cut: the reads in chunks agree with the
    /// sequential one, which fails on some of them, and use the workers' prims.
    #[test]
    fn generated_layers_read_the_same_in_chunks() {
        let mut seeded = Seeded::new(0x510e_527f_ade6_82d1);
        let (mut used, mut failing) = (0, 0);
        let cases = 300;
        for case in 0..cases {
            let prims = 20 + seeded.below(400);
            let text = generated_layer(&mut seeded, prims, case % 4);
            used += assert_same_reads(&text, &format!("generated layer {case}"));
            failing += usize::from(read_in_chunks(&text, HeaderMode::Usda, 1).0.is_err());
        }
        eprintln!("{cases} generated layers, {failing} fail to read, {used} chunks used");
        assert!(used > cases, "workers' reads were used {used} times");
        assert!(failing > 0 && failing < cases, "{failing} of {cases} fail");
    }

    #[test]
    fn every_layer_reads_the_same_in_chunks() {
        let layers = layers();
        assert!(layers.len() >= 20, "only {} layers found", layers.len());
        if layers.len() < 100 {
            eprintln!("SKIP (part): ../shared/conformance is absent; corpus layers only");
        }
        for (i, (text, mode)) in layers.iter().enumerate() {
            assert_same_reads_in(text, *mode, &format!("layer {i}"));
        }
    }

    /// All the layers glued into large ones, nested and at the root, several times over:
    /// the cuts fall between prims of all kinds, and the workers' reads are used. Only
    /// layers that read without error in a prim of their own are glued: one error near the
    /// top ends every read before a cut (the mutated layers below test errors), and which
    /// layer comes first must not decide whether the workers are tested.
    #[test]
    fn glued_layers_read_the_same_in_chunks() {
        let reads = |text: &String| {
            read_in_chunks(
                &glued(std::slice::from_ref(text), true),
                HeaderMode::Usda,
                1,
            )
            .0
            .is_ok()
        };
        let texts: Vec<String> = layer_texts().into_iter().filter(reads).collect();
        assert!(
            texts.len() >= 20,
            "only {} layers read without error",
            texts.len()
        );
        let mut seeded = Seeded::new(0x2f6b_91a4_0c3d_e857);
        let mut used = 0;
        for round in 0..6 {
            let mut picked: Vec<String> = texts.clone();
            for i in (1..picked.len()).rev() {
                picked.swap(i, seeded.below(i + 1));
            }
            let nested = round % 2 == 0;
            used += assert_same_reads(&glued(&picked, nested), &format!("glued round {round}"));
        }
        assert!(used > 0, "no worker's read was ever used");
    }

    /// Seeded mutations of glued layers: unclosed strings and comments, stray braces and
    /// prim lines, lost line ends and a repeated prim put where cuts fall. Every mutant
    /// reads as it does sequentially, error included.
    #[test]
    fn mutated_layers_read_the_same_in_chunks() {
        const PIECES: &[&str] = &[
            "\"\"\"",
            "\"",
            "/*",
            "*/",
            "{",
            "}",
            "(",
            ")",
            "[",
            "\n",
            "\r",
            "#",
            "\ndef \"Layer_1\"\n{\n}\n",
            "\n    def Xform \"Extra\"\n    {\n    }\n",
            "\nreorder rootPrims = [\"Layer_0\"]\n",
            "\n    reorder nameChildren = [\"a\"]\n",
            "\n    double3 xformOp:translate.timeSamples = { 0: None }\n",
            "\n    custom notAType x.timeSamples = { }\n",
            "\n    float y = 1\n",
        ];
        let texts = layer_texts();
        let mut seeded = Seeded::new(0x6a09_e667_f3bc_c908);
        let (mut cases, mut failing) = (0, 0);
        for round in 0..120 {
            let start = seeded.below(texts.len());
            let picked: Vec<String> = (0..12)
                .map(|k| texts[(start + k * 7) % texts.len()].clone())
                .collect();
            let mut text = glued(&picked, round % 3 != 0);
            for _ in 0..1 + seeded.below(3) {
                let mut at = seeded.below(text.len());
                while !text.is_char_boundary(at) {
                    at -= 1;
                }
                match seeded.below(3) {
                    0 => {
                        let mut end = (at + seeded.below(40)).min(text.len());
                        while !text.is_char_boundary(end) {
                            end -= 1;
                        }
                        text.replace_range(at..end, "");
                    }
                    _ => text.insert_str(at, PIECES[seeded.below(PIECES.len())]),
                }
            }
            cases += 1;
            assert_same_reads(&text, &format!("mutant {round}"));
            failing += usize::from(read_in_chunks(&text, HeaderMode::Usda, 1).0.is_err());
        }
        eprintln!("{cases} mutants, {failing} fail to read");
        assert!(
            failing > 0 && failing < cases,
            "{failing} of {cases} mutants fail"
        );
    }

    #[test]
    fn the_enclosing_prim_comes_from_less_indented_headers() {
        let text = "#usda 1.0\n\ndef Xform \"World\" (\n    kind = \"group\"\n)\n{\n    \
                    def Scope \"Lights\"\n    {\n        float x = 1\n        \
                    def SphereLight \"Key\"\n        {\n        }\n    }\n}\n";
        let key = text.find("def SphereLight").unwrap();
        assert_eq!(
            enclosing_prim(text, key),
            Some(("/World/Lights".to_string(), 2))
        );
        let lights = text.find("def Scope").unwrap();
        assert_eq!(
            enclosing_prim(text, lights),
            Some(("/World".to_string(), 1))
        );
        let world = text.find("def Xform").unwrap();
        assert_eq!(enclosing_prim(text, world), Some((String::new(), 0)));
        let odd = "def \"A\"\n{\n  variantSet \"v\" = {\n    \"x\" {\n      def \"B\"\n";
        assert_eq!(enclosing_prim(odd, odd.find("def \"B\"").unwrap()), None);
    }

    /// The line found above is the one a plain walk up the lines finds, among short and
    /// long lines (past memchr's vector width), blank ones, tabs and every indentation.
    #[test]
    fn the_less_indented_line_is_the_nearest_one_above() {
        let mut random = Seeded::new(7);
        for _ in 0..300 {
            let mut text = String::new();
            for _ in 0..1 + random.below(30) {
                text += &" ".repeat(random.below(6));
                if random.below(8) == 0 {
                    text.push('\t');
                }
                let len = match random.below(4) {
                    0 => 0,
                    1 => 40 + random.below(200),
                    _ => random.below(12),
                };
                text += &"x".repeat(len);
                text.push('\n');
            }
            let line_starts: Vec<usize> = std::iter::once(0)
                .chain(text.match_indices('\n').map(|(at, _)| at + 1))
                .filter(|&start| start < text.len())
                .collect();
            for (k, &line) in line_starts.iter().enumerate() {
                for indent in 1..8 {
                    // Up the lines one by one, each with its end, blanks and text.
                    let expected = line_starts[..k].iter().rev().find_map(|&start| {
                        let end = start + text[start..].find('\n').unwrap();
                        let blanks = indentation(&text.as_bytes()[start..end.min(start + indent)]);
                        let has_text = !text[start + blanks..end].trim().is_empty();
                        (blanks < indent && has_text).then_some((start, blanks, end))
                    });
                    assert_eq!(
                        less_indented_line(&text, line, indent),
                        expected,
                        "{text:?} from {line} at indent {indent}"
                    );
                }
            }
        }
    }

    /// A share's end can fall inside a character: every count of cuts of a text of
    /// two- and three-byte characters is found at prim lines, with no panic.
    #[test]
    fn cuts_between_multibyte_characters() {
        let mut text = String::from("#usda 1.0\n");
        for i in 0..200 {
            text.push_str(&format!(
                "def \"P{i}\" (\n    doc = \"ɒ€{}\"\n)\n{{\n}}\n",
                "é".repeat(i % 7)
            ));
        }
        for chunks in 2..64 {
            for cut in cuts(&text, 10, chunks) {
                assert!(
                    text[cut..].starts_with("def "),
                    "{chunks} chunks: cut at {cut}"
                );
            }
        }
    }

    #[test]
    fn cuts_fall_on_the_shallowest_prim_line_after_each_share() {
        let mut text = String::from("#usda 1.0\n");
        for i in 0..40 {
            text.push_str(&format!(
                "def \"R{i}\"\n{{\n    def \"C\"\n    {{\n    }}\n}}\n"
            ));
        }
        let cuts = cuts(&text, 10, 4);
        assert_eq!(cuts.len(), 3);
        for cut in cuts {
            assert!(
                text[cut..].starts_with("def \"R"),
                "{:?}",
                &text[cut..cut + 9]
            );
        }
    }
}
