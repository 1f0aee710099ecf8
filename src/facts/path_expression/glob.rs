//! The two glob dialects usd-core uses: `Sdf_GlobPattern` for path pattern
//! components (whole-name match) and `ArchRegex::GLOB` for `variant`
//! selections (a POSIX regex search, so `r?` matches inside "green").

/// One element of an Sdf glob.
#[derive(Clone, Debug, PartialEq)]
enum SdfToken {
    /// `*`, any run of code points.
    Star,
    /// `?`, one code point.
    Any,
    /// `[...]`/`[!...]` as inclusive code point ranges.
    Class {
        negated: bool,
        ranges: Vec<(char, char)>,
    },
    Literal(char),
}

/// A compiled `Sdf_GlobPattern`: matches a whole name.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SdfGlob {
    tokens: Vec<SdfToken>,
}

impl SdfGlob {
    /// Compiles, or `None` where usd-core's compiler rejects the pattern (an
    /// unclosed class such as `[!]`, a trailing backslash).
    pub(super) fn compile(pattern: &str) -> Option<SdfGlob> {
        let chars: Vec<char> = pattern.chars().collect();
        let mut tokens = Vec::new();
        let mut i = 0;
        while i < chars.len() {
            match chars[i] {
                '*' => {
                    while i < chars.len() && chars[i] == '*' {
                        i += 1;
                    }
                    tokens.push(SdfToken::Star);
                    continue;
                }
                '?' => tokens.push(SdfToken::Any),
                '[' => {
                    let (token, next) = parse_class(&chars, i + 1)?;
                    tokens.push(token);
                    i = next;
                    continue;
                }
                '\\' => {
                    i += 1;
                    tokens.push(SdfToken::Literal(*chars.get(i)?));
                }
                c => tokens.push(SdfToken::Literal(c)),
            }
            i += 1;
        }
        Some(SdfGlob { tokens })
    }

    /// Whole-name match, with the classic single-star backtracking.
    pub(super) fn is_match(&self, name: &str) -> bool {
        let text: Vec<char> = name.chars().collect();
        let (mut t, mut p) = (0, 0);
        let mut resume: Option<(usize, usize)> = None;
        while t < text.len() {
            match self.tokens.get(p) {
                Some(SdfToken::Star) => {
                    resume = Some((p + 1, t));
                    p += 1;
                    continue;
                }
                Some(token) if single_matches(token, text[t]) => {
                    p += 1;
                    t += 1;
                    continue;
                }
                _ => {}
            }
            match resume {
                Some((star_next, star_text)) => {
                    p = star_next;
                    t = star_text + 1;
                    resume = Some((star_next, star_text + 1));
                }
                None => return false,
            }
        }
        self.tokens[p..]
            .iter()
            .all(|token| *token == SdfToken::Star)
    }
}

fn single_matches(token: &SdfToken, c: char) -> bool {
    match token {
        SdfToken::Star => false,
        SdfToken::Any => true,
        SdfToken::Literal(literal) => *literal == c,
        SdfToken::Class { negated, ranges } => {
            ranges.iter().any(|&(lo, hi)| lo <= c && c <= hi) != *negated
        }
    }
}

/// Parses a class body starting after `[`; returns the token and the index
/// past `]`. A `]` right after the optional `!`/`^` is literal; `a-b` is a
/// range unless the `-` is last.
fn parse_class(chars: &[char], start: usize) -> Option<(SdfToken, usize)> {
    let mut i = start;
    let negated = matches!(chars.get(i), Some('!' | '^'));
    if negated {
        i += 1;
    }
    let mut ranges = Vec::new();
    let mut first = true;
    while i < chars.len() {
        if chars[i] == ']' && !first {
            return Some((SdfToken::Class { negated, ranges }, i + 1));
        }
        first = false;
        let lo = chars[i];
        i += 1;
        if i + 1 < chars.len() && chars[i] == '-' && chars[i + 1] != ']' {
            ranges.push((lo, chars[i + 1]));
            i += 2;
        } else {
            ranges.push((lo, lo));
        }
    }
    None
}

/// One atom of the regex `ArchRegex` builds from a glob.
#[derive(Clone, Debug)]
enum ReAtom {
    Literal(char),
    AnyButNewline,
    Class {
        negated: bool,
        ranges: Vec<(char, char)>,
    },
    LineStart,
    LineEnd,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Repeat {
    One,
    ZeroOrMore,
    OneOrMore,
}

/// `ArchRegex(glob, GLOB)`: `.` → `\.`, `*` → `.*`, `?` → `.`, then a POSIX
/// extended regex searched anywhere in the text. Groups, alternation and
/// bounded repeats are not supported here (the pattern then fails to bind,
/// as a malformed one does in usd-core); selections are identifiers in
/// practice.
#[derive(Clone, Debug)]
pub(super) struct PosixGlob {
    atoms: Vec<(ReAtom, Repeat)>,
}

impl PosixGlob {
    pub(super) fn compile(glob: &str) -> Option<PosixGlob> {
        if glob.is_empty() {
            return None;
        }
        let mut regex = String::new();
        for c in glob.chars() {
            match c {
                '.' => regex.push_str("\\."),
                '*' => regex.push_str(".*"),
                '?' => regex.push('.'),
                c => regex.push(c),
            }
        }
        let chars: Vec<char> = regex.chars().collect();
        let mut atoms: Vec<(ReAtom, Repeat)> = Vec::new();
        let mut i = 0;
        while i < chars.len() {
            let atom = match chars[i] {
                '.' => ReAtom::AnyButNewline,
                '^' => ReAtom::LineStart,
                '$' => ReAtom::LineEnd,
                '\\' => {
                    i += 1;
                    ReAtom::Literal(*chars.get(i)?)
                }
                '[' => {
                    let (atom, next) = parse_bracket(&chars, i + 1)?;
                    i = next;
                    atoms.push((atom, Repeat::One));
                    continue;
                }
                '*' | '+' => {
                    let last = atoms.last_mut()?;
                    if last.1 != Repeat::One
                        || matches!(last.0, ReAtom::LineStart | ReAtom::LineEnd)
                    {
                        return None;
                    }
                    last.1 = if chars[i] == '*' {
                        Repeat::ZeroOrMore
                    } else {
                        Repeat::OneOrMore
                    };
                    i += 1;
                    continue;
                }
                '(' | ')' | '|' | '{' | '}' => return None,
                c => ReAtom::Literal(c),
            };
            atoms.push((atom, Repeat::One));
            i += 1;
        }
        Some(PosixGlob { atoms })
    }

    /// Searches for a match anywhere in `text`.
    pub(super) fn is_match(&self, text: &str) -> bool {
        let chars: Vec<char> = text.chars().collect();
        (0..=chars.len()).any(|start| match_here(&self.atoms, &chars, start))
    }
}

fn atom_matches(atom: &ReAtom, chars: &[char], at: usize) -> bool {
    match (atom, chars.get(at)) {
        (ReAtom::Literal(literal), Some(c)) => literal == c,
        (ReAtom::AnyButNewline, Some(c)) => *c != '\n',
        (ReAtom::Class { negated, ranges }, Some(c)) => {
            ranges.iter().any(|&(lo, hi)| lo <= *c && *c <= hi) != *negated
                && (*c != '\n' || !*negated)
        }
        _ => false,
    }
}

fn match_here(atoms: &[(ReAtom, Repeat)], chars: &[char], at: usize) -> bool {
    let Some(((atom, repeat), rest)) = atoms.split_first() else {
        return true;
    };
    match atom {
        ReAtom::LineStart => {
            return (at == 0 || chars[at - 1] == '\n') && match_here(rest, chars, at);
        }
        ReAtom::LineEnd => {
            return (at == chars.len() || chars[at] == '\n') && match_here(rest, chars, at);
        }
        _ => {}
    }
    match repeat {
        Repeat::One => atom_matches(atom, chars, at) && match_here(rest, chars, at + 1),
        Repeat::ZeroOrMore | Repeat::OneOrMore => {
            let mut end = at;
            while atom_matches(atom, chars, end) {
                end += 1;
            }
            let least = if *repeat == Repeat::OneOrMore {
                at + 1
            } else {
                at
            };
            (least..=end)
                .rev()
                .any(|stop| match_here(rest, chars, stop))
        }
    }
}

/// Parses a POSIX bracket expression body after `[`.
fn parse_bracket(chars: &[char], start: usize) -> Option<(ReAtom, usize)> {
    let mut i = start;
    let negated = chars.get(i) == Some(&'^');
    if negated {
        i += 1;
    }
    let mut ranges = Vec::new();
    let mut first = true;
    while i < chars.len() {
        if chars[i] == ']' && !first {
            return Some((ReAtom::Class { negated, ranges }, i + 1));
        }
        if chars[i] == '[' && matches!(chars.get(i + 1), Some(':' | '.' | '=')) {
            return None;
        }
        first = false;
        let lo = chars[i];
        i += 1;
        if i + 1 < chars.len() && chars[i] == '-' && chars[i + 1] != ']' {
            if chars[i + 1] < lo {
                return None;
            }
            ranges.push((lo, chars[i + 1]));
            i += 2;
        } else {
            ranges.push((lo, lo));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sdf(pattern: &str, name: &str) -> bool {
        SdfGlob::compile(pattern).is_some_and(|glob| glob.is_match(name))
    }

    #[test]
    fn sdf_globs_match_whole_names() {
        assert!(sdf("*Light", "xLight"));
        assert!(!sdf("*Light", "LightRig"));
        assert!(sdf("?Light", "xLight"));
        assert!(sdf("[!a-k]*", "Light"));
        assert!(!sdf("[!a-k]*", "green"));
        assert!(sdf("[a-]x", "-x"));
        assert!(!sdf("[z-a]*", "q"));
        assert!(sdf("a*b*c", "aXbYbc"));
        assert!(sdf("*", ""));
        assert!(!sdf("a?", "a"));
        assert!(SdfGlob::compile("[!]").is_none());
        assert!(SdfGlob::compile("x\\").is_none());
    }

    #[test]
    fn posix_globs_search_anywhere() {
        let glob = |g: &str| {
            PosixGlob::compile(g)
                .map(|compiled| (compiled.is_match("green"), compiled.is_match("")))
        };
        assert_eq!(glob("r?"), Some((true, false)));
        assert_eq!(glob("gr*"), Some((true, false)));
        assert_eq!(glob("*"), Some((true, true)));
        assert_eq!(glob("[gr]*"), Some((true, false)));
        assert_eq!(glob("^e"), Some((false, false)));
        assert_eq!(glob("n$"), Some((true, false)));
        assert!(PosixGlob::compile("").is_none());
        assert!(PosixGlob::compile("[").is_none());
        assert!(PosixGlob::compile("(").is_none());
    }
}
