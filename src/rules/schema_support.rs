//! What the schema rules share: near-miss name matching for "did you mean" suggestions,
//! reporting each authored spec once, one walk over a prim's authored properties, and
//! the values value resolution can return.

use std::collections::{HashMap, HashSet};

use crate::compose::{LayerId, Prim, default_opinion};
use crate::lint::Diagnostic;
use crate::source::Span;
use crate::usda::model::{PropertyKind, PropertySpec, SlotRef};

/// Optimal-string-alignment distance (insertions, deletions, substitutions and adjacent
/// transpositions) between two names compared ASCII case-insensitively, so `Rectlight` is 0
/// from `RectLight`. Names whose lengths differ by more than `limit` return `limit + 1`
/// without running the quadratic table, which keeps hostile kilobyte-long names cheap.
pub(crate) fn typo_distance(a: &str, b: &str, limit: usize) -> usize {
    // The length gap is a lower bound: most candidates are ruled out before allocating.
    if a.chars().count().abs_diff(b.chars().count()) > limit {
        return limit + 1;
    }
    let a: Vec<char> = a.chars().map(|c| c.to_ascii_lowercase()).collect();
    let b: Vec<char> = b.chars().map(|c| c.to_ascii_lowercase()).collect();
    // Three rows: the one two back is needed for transpositions.
    let mut before: Vec<usize> = vec![0; b.len() + 1];
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut current: Vec<usize> = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        current[0] = i;
        for j in 1..=b.len() {
            let substitution = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (previous[j] + 1)
                .min(current[j - 1] + 1)
                .min(previous[j - 1] + substitution);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(before[j - 2] + 1);
            }
            current[j] = best;
        }
        // Distances never shrink down the table (a transposition reaches back two rows,
        // so both must be past the limit): stop once no cell is within it.
        if i > 1 && current.iter().chain(&previous).all(|&d| d > limit) {
            return limit + 1;
        }
        std::mem::swap(&mut before, &mut previous);
        std::mem::swap(&mut previous, &mut current);
    }
    previous[b.len()]
}

/// How many edits still read as a typo of a name with `len` characters: none for very
/// short names (`Foo` is not a typo of `Bar`), one up to 9 characters (`DomeLight2`), two
/// beyond. Kept tight on purpose: plugin types such as `PxrRectLight` (3 edits from
/// `RectLight`) must not be mistaken for typos.
fn typo_budget(len: usize) -> usize {
    match len {
        0..=3 => 0,
        4..=9 => 1,
        _ => 2,
    }
}

/// The candidate `name` most likely misspells: the nearest one within the typo budget of
/// that candidate's length (a case-only difference always counts). Ties go to the first
/// candidate, so pass them sorted. `None` when nothing is close, or `name` is a candidate.
pub(crate) fn nearest<'c>(
    name: &str,
    candidates: impl IntoIterator<Item = &'c str>,
) -> Option<&'c str> {
    let mut best: Option<(&'c str, usize)> = None;
    for candidate in candidates {
        if candidate == name {
            return None;
        }
        let budget = typo_budget(candidate.chars().count());
        let limit = best.map_or(budget, |(_, d)| budget.min(d.saturating_sub(1)));
        let distance = typo_distance(name, candidate, limit);
        if distance <= limit && best.is_none_or(|(_, d)| distance < d) {
            best = Some((candidate, distance));
        }
    }
    best.map(|(candidate, _)| candidate)
}

/// The (layer, span) pairs already reported by one rule on one stage: a spec shared by
/// several prims (instances, an inherited class, a layer referenced twice) is reported once.
#[derive(Default)]
pub(crate) struct Reported(HashSet<(LayerId, Span)>);

impl Reported {
    /// True the first time a site is seen.
    pub(crate) fn first(&mut self, layer: LayerId, span: Span) -> bool {
        self.0.insert((layer, span))
    }
}

/// [`crate::lint::Rule::merge_chunks`] for a rule that reports each site once
/// ([`Reported`] within a chunk): a finding at a site an earlier chunk reported goes.
pub(crate) fn first_per_site(chunks: &mut [Vec<Diagnostic>]) {
    if chunks.len() < 2 {
        return;
    }
    let mut reported = HashSet::new();
    for chunk in chunks {
        chunk.retain(|finding| reported.insert((finding.layer, finding.span)));
    }
}

/// One (opinion index, spec) of a property, strongest first within each property.
pub(crate) type OpinionSpec<'a> = (usize, &'a PropertySpec);

/// A prim's authored properties: what `Stage::property_names` and `Stage::property` give,
/// gathered in one pass over the opinions (rules walk every property of every prim). A
/// single-opinion prim, the common case, is read in place without allocating.
pub(crate) enum AuthoredProperties<'a> {
    OneSpec(&'a [PropertySpec]),
    Merged {
        /// Grouped by property, each group strongest first.
        specs: Vec<OpinionSpec<'a>>,
        /// Names in first-seen (strongest) order, with their range in `specs`.
        names: Vec<(&'a str, std::ops::Range<usize>)>,
    },
}

/// One property's specs, strongest first.
pub(crate) enum PropertySpecs<'s, 'a> {
    One([OpinionSpec<'a>; 1]),
    Grouped(&'s [OpinionSpec<'a>]),
}

impl<'a> std::ops::Deref for PropertySpecs<'_, 'a> {
    type Target = [OpinionSpec<'a>];

    fn deref(&self) -> &Self::Target {
        match self {
            PropertySpecs::One(one) => one,
            PropertySpecs::Grouped(specs) => specs,
        }
    }
}

impl<'a> AuthoredProperties<'a> {
    pub(crate) fn of(prim: &Prim<'a>) -> Self {
        // One spec holds each name once: the common single-opinion prim needs no merging.
        if let [only] = prim.opinions.as_slice() {
            return AuthoredProperties::OneSpec(&only.spec.properties);
        }
        let mut group_of: HashMap<&'a str, usize> = HashMap::new();
        let mut first_seen: Vec<&'a str> = Vec::new();
        let mut grouped: Vec<(usize, OpinionSpec<'a>)> = Vec::new();
        for (opinion, o) in prim.opinions.iter().enumerate() {
            for spec in &o.spec.properties {
                let group = *group_of.entry(spec.name()).or_insert_with(|| {
                    first_seen.push(spec.name());
                    first_seen.len() - 1
                });
                grouped.push((group, (opinion, spec)));
            }
        }
        // Stable: within a group the opinions stay strongest first.
        grouped.sort_by_key(|(group, _)| *group);
        let mut names = Vec::with_capacity(first_seen.len());
        let mut start = 0;
        for (group, name) in first_seen.into_iter().enumerate() {
            let len = grouped[start..]
                .iter()
                .take_while(|(g, _)| *g == group)
                .count();
            names.push((name, start..start + len));
            start += len;
        }
        AuthoredProperties::Merged {
            specs: grouped.into_iter().map(|(_, spec)| spec).collect(),
            names,
        }
    }

    /// The number of property names.
    pub(crate) fn len(&self) -> usize {
        match self {
            AuthoredProperties::OneSpec(properties) => properties.len(),
            AuthoredProperties::Merged { names, .. } => names.len(),
        }
    }

    /// Each property name with its specs, strongest first.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (&'a str, PropertySpecs<'_, 'a>)> + '_ {
        match self {
            AuthoredProperties::OneSpec(properties) => OneOrOther::One(
                (properties.iter()).map(|spec| (spec.name(), PropertySpecs::One([(0, spec)]))),
            ),
            AuthoredProperties::Merged { specs, names } => OneOrOther::Other(
                names
                    .iter()
                    .map(|(name, range)| (*name, PropertySpecs::Grouped(&specs[range.clone()]))),
            ),
        }
    }
}

/// One of two iterators, chosen once: a `Chain` of both asks the first again for every
/// item, and the fat build made that an out-of-line call per property walked.
enum OneOrOther<A, B> {
    One(A),
    Other(B),
}

impl<T, A: Iterator<Item = T>, B: Iterator<Item = T>> Iterator for OneOrOther<A, B> {
    type Item = T;

    fn next(&mut self) -> Option<T> {
        match self {
            OneOrOther::One(one) => one.next(),
            OneOrOther::Other(other) => other.next(),
        }
    }
}

/// One value value resolution can return, with the spec and layer that author it.
pub(crate) struct EffectiveValue<'a> {
    pub layer: LayerId,
    pub spec: &'a PropertySpec,
    pub slot: SlotRef<'a>,
    /// The sample's time in the spec's layer (`None` for the default).
    pub time: Option<f64>,
}

/// The values of an attribute that value resolution can return: the strongest default
/// (what `Get()` at the default time reads) and the time samples of the strongest spec that
/// authors samples or a default (what `Get(t)` reads at every numeric time: a stronger
/// default hides weaker samples). Weaker, shadowed opinions are left out. Walked, not
/// collected, and no value is read: the caller reads the slots it needs.
pub(crate) fn effective_values<'s, 'a>(
    prim: &'s Prim<'a>,
    specs: &'s [OpinionSpec<'a>],
) -> impl Iterator<Item = EffectiveValue<'a>> + 's {
    let default = default_opinion(specs).map(|(opinion, spec, slot, _)| EffectiveValue {
        layer: prim.opinions[opinion].layer,
        spec,
        slot,
        time: None,
    });
    let timed = specs
        .iter()
        .find_map(|&(opinion, spec)| match (spec.time_samples(), &spec.kind) {
            (Some(samples), _) => Some(Some((opinion, spec, samples))),
            (
                None,
                PropertyKind::Attribute {
                    default: Some(_), ..
                },
            ) => Some(None),
            _ => None,
        });
    let samples = timed
        .flatten()
        .into_iter()
        .flat_map(move |(opinion, spec, samples)| {
            let layer = prim.opinions[opinion].layer;
            samples.value.iter().map(move |sample| EffectiveValue {
                layer,
                spec,
                slot: sample.value.slot(),
                time: Some(sample.time),
            })
        });
    default.into_iter().chain(samples)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_counts_edits_and_transpositions_case_insensitively() {
        assert_eq!(typo_distance("Rectlight", "RectLight", 3), 0);
        assert_eq!(typo_distance("RectLigth", "RectLight", 3), 1);
        assert_eq!(typo_distance("DomeLight2", "DomeLight", 3), 1);
        assert_eq!(typo_distance("inputs:intensty", "inputs:intensity", 3), 1);
        assert_eq!(typo_distance("PxrRectLight", "RectLight", 5), 3);
        assert_eq!(typo_distance("", "", 0), 0);
        assert_eq!(typo_distance("", "abc", 5), 3);
    }

    #[test]
    fn distance_gives_up_early_on_very_different_lengths() {
        let long = "x".repeat(1_000_000);
        assert_eq!(typo_distance(&long, "RectLight", 2), 3);
    }

    /// A small limit stops the table early; within the limit the answer is still the full
    /// distance, beyond it still beyond (random names over a small alphabet, so near misses
    /// occur).
    #[test]
    fn distance_with_a_limit_is_the_capped_full_distance() {
        let mut seeded = crate::seeded::Seeded::new(0x9e37_79b9_7f4a_7c15);
        let mut next = |bound: usize| seeded.below(bound);
        let word = |next: &mut dyn FnMut(usize) -> usize| -> String {
            (0..next(9)).map(|_| b"abAB:"[next(5)] as char).collect()
        };
        for _ in 0..3000 {
            let (a, b) = (word(&mut next), word(&mut next));
            let full = typo_distance(&a, &b, 100);
            for limit in 0..4 {
                let limited = typo_distance(&a, &b, limit);
                if full <= limit {
                    assert_eq!(limited, full, "{a:?} {b:?} {limit}");
                } else {
                    assert!(
                        limited > limit,
                        "{a:?} {b:?} {limit}: {limited}, full {full}"
                    );
                }
            }
        }
    }

    #[test]
    fn distance_handles_non_ascii_names() {
        assert_eq!(typo_distance("Lümière", "Lumière", 2), 1);
    }

    #[test]
    fn nearest_keeps_plugin_types_apart() {
        let lux = [
            "CylinderLight",
            "DiskLight",
            "DomeLight",
            "RectLight",
            "SphereLight",
        ];
        assert_eq!(nearest("Rectlight", lux), Some("RectLight"));
        assert_eq!(nearest("DomeLight2", lux), Some("DomeLight"));
        assert_eq!(nearest("SphereLigt", lux), Some("SphereLight"));
        assert_eq!(nearest("PxrRectLight", lux), None);
        assert_eq!(nearest("PxrAovLight", lux), None);
        assert_eq!(nearest("ArnoldSkydomeLight", lux), None);
        assert_eq!(nearest("RectLight", lux), None);
        assert_eq!(nearest("", lux), None);
    }

    #[test]
    fn nearest_prefers_the_closest_then_the_first() {
        assert_eq!(
            nearest("DiskLigh", ["DiskLights", "DiskLight"]),
            Some("DiskLight")
        );
        assert_eq!(nearest("abcde", ["abcdx", "abcdy"]), Some("abcdx"));
    }

    #[test]
    fn short_names_need_an_exact_case_insensitive_match() {
        assert_eq!(nearest("Foo", ["Bar", "Fob"]), None);
        assert_eq!(nearest("fOO", ["Foo"]), Some("Foo"));
    }
}
