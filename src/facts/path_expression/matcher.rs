//! Evaluating linked path expressions: one path at a time (as
//! `UsdCollectionMembershipQuery::IsPathIncluded` does) or as an
//! incremental depth-first search with subtree pruning (as
//! `UsdComputeIncludedPathsFromCollection` does).

use std::fmt;
use std::ops::{ControlFlow, Range};

use super::glob::SdfGlob;
use super::predicate::{LinkedPredicate, Object, Outcome};
use super::{Node, ObjectFacts, PathExpression, PathPattern, SetOp};

/// Why an expression cannot be evaluated; usd-core then evaluates it as
/// matching nothing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LinkError {
    pub message: String,
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LinkError {}

/// A result and whether it also holds for every descendant of the object.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MatchResult {
    pub value: bool,
    pub constant: bool,
}

/// A prim in traversal order, with the names of its properties.
#[derive(Clone, Copy, Debug)]
pub struct SearchObject<'a> {
    /// Absolute prim path.
    pub path: &'a str,
    /// Property names ("inputs:intensity"), in the order to report them.
    pub property_names: &'a [String],
}

/// A linked, ready-to-evaluate path expression.
#[derive(Clone, Debug)]
pub struct Matcher {
    root: Option<Op>,
    patterns: Vec<Pattern>,
}

#[derive(Clone, Debug)]
enum Op {
    Pattern(usize),
    Not(Box<Op>),
    Binary(SetOp, Box<Op>, Box<Op>),
}

#[derive(Clone, Debug)]
enum NameTest {
    Any,
    Exact(String),
    Glob(SdfGlob),
}

#[derive(Clone, Debug)]
struct MatchComponent {
    name: NameTest,
    predicate: Option<LinkedPredicate>,
}

impl MatchComponent {
    /// A predicate-only element (`{defined}`): any name.
    fn is_bare(&self) -> bool {
        matches!(self.name, NameTest::Any) && self.predicate.is_some()
    }
}

/// Which objects a pattern can match (usd-core's `_matchObjType`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Matches {
    Prims,
    Properties,
    /// Patterns ending in a stretch or a predicate-only element.
    Both,
}

/// A pattern's components, split at its stretches into segments.
#[derive(Clone, Debug)]
struct Pattern {
    prefix: Vec<String>,
    prefix_property: Option<String>,
    matches: Matches,
    stretch_begin: bool,
    stretch_end: bool,
    components: Vec<MatchComponent>,
    /// Ranges of `components` between stretches, never empty.
    segments: Vec<Range<usize>>,
}
/// A parsed absolute object path.
struct QueryPath<'a> {
    text: &'a str,
    prims: Vec<&'a str>,
    /// Byte end of each prim's path in `text`.
    ends: Vec<usize>,
    property: Option<&'a str>,
}

impl<'a> QueryPath<'a> {
    fn parse(text: &'a str) -> Option<QueryPath<'a>> {
        let rest = text.strip_prefix('/')?;
        let (prim_part, property) = match rest.split_once('.') {
            Some((prims, property)) if !property.is_empty() => (prims, Some(property)),
            Some(_) => return None,
            None => (rest, None),
        };
        let mut prims = Vec::new();
        let mut ends = Vec::new();
        if !prim_part.is_empty() {
            let mut offset = 1;
            for name in prim_part.split('/') {
                if name.is_empty() {
                    return None;
                }
                offset += name.len();
                prims.push(name);
                ends.push(offset);
                offset += 1;
            }
        }
        if property.is_some() && prims.is_empty() {
            return None;
        }
        Some(QueryPath {
            text,
            prims,
            ends,
            property,
        })
    }

    /// Element count (`SdfPath::GetPathElementCount`).
    fn depth(&self) -> usize {
        self.prims.len() + usize::from(self.property.is_some())
    }

    fn prim_path(&self, depth: usize) -> &'a str {
        &self.text[..self.ends[depth - 1]]
    }

    fn owner(&self) -> &'a str {
        self.ends.last().map_or("/", |end| &self.text[..*end])
    }
}

impl Pattern {
    fn compile(pattern: &PathPattern, objects: &dyn ObjectFacts) -> Result<Pattern, LinkError> {
        let count = pattern.components.len();
        let mut compiled = Pattern {
            prefix: pattern.prefix.prims.clone(),
            prefix_property: pattern.prefix.property.clone(),
            matches: Matches::Prims,
            stretch_begin: false,
            stretch_end: false,
            components: Vec::new(),
            segments: Vec::new(),
        };
        let mut segment_start = 0;
        for (index, component) in pattern.components.iter().enumerate() {
            if component.is_stretch() {
                if index + 1 == count {
                    compiled.stretch_end = true;
                }
                if compiled.components.is_empty() {
                    compiled.stretch_begin = true;
                } else {
                    compiled
                        .segments
                        .push(segment_start..compiled.components.len());
                    segment_start = compiled.components.len();
                }
                continue;
            }
            let name = if component.text.is_empty() {
                NameTest::Any
            } else if component.is_literal {
                NameTest::Exact(component.text.clone())
            } else {
                NameTest::Glob(SdfGlob::compile(&component.text).ok_or_else(|| LinkError {
                    message: format!("invalid glob pattern '{}'", component.text),
                })?)
            };
            let predicate = match &component.predicate {
                Some(predicate) => Some(
                    predicate
                        .link(objects)
                        .map_err(|message| LinkError { message })?,
                ),
                None => None,
            };
            compiled.components.push(MatchComponent { name, predicate });
        }
        if !compiled.stretch_end && !compiled.components.is_empty() {
            compiled
                .segments
                .push(segment_start..compiled.components.len());
        }
        let ends_any_name = compiled
            .components
            .last()
            .is_some_and(|last| matches!(last.name, NameTest::Any));
        compiled.matches = if pattern.is_property {
            Matches::Properties
        } else if compiled.stretch_end || ends_any_name {
            Matches::Both
        } else {
            Matches::Prims
        };
        Ok(compiled)
    }

    /// `GetPathElementCount` of the prefix.
    fn prefix_depth(&self) -> usize {
        self.prefix.len() + usize::from(self.prefix_property.is_some())
    }

    /// Whether the segment starts with a predicate-only element
    /// (`{defined}`), which may also match the element before it, so
    /// `/A//{defined}` includes `/A` and `//{model}//{group}` can match
    /// both at one prim.
    fn starts_bare(&self, segment: &Range<usize>) -> bool {
        self.components[segment.start].is_bare()
    }

    /// Elements a segment needs: one fewer when it starts bare.
    fn min_elements(&self, segment: &Range<usize>) -> usize {
        segment.len() - usize::from(self.starts_bare(segment))
    }

    /// Whether the path lies under the prefix (a property prefix must be
    /// the path itself).
    fn has_prefix(&self, path: &QueryPath<'_>) -> bool {
        let n = self.prefix.len();
        if path.prims.len() < n || path.prims[..n] != self.prefix[..] {
            return false;
        }
        match &self.prefix_property {
            Some(property) => path.prims.len() == n && path.property == Some(property.as_str()),
            None => true,
        }
    }

    /// Whether the path is an ancestor of the prefix (so descendants may
    /// still reach it).
    fn prefix_is_below(&self, path: &QueryPath<'_>) -> bool {
        path.property.is_none()
            && path.prims.len() <= self.prefix.len()
            && path.prims[..] == self.prefix[..path.prims.len()]
            && (path.prims.len() < self.prefix.len() || self.prefix_property.is_some())
    }

    /// Whether the object kind can match at all: `Some(constant)` when not.
    fn rejects_kind(&self, path: &QueryPath<'_>) -> Option<bool> {
        match (self.matches, path.property.is_some()) {
            (Matches::Properties, false) => Some(false),
            (Matches::Prims, true) => Some(true),
            _ => None,
        }
    }

    /// One component against the path element at `depth` (1-based; one
    /// past the prims is the property). Only the value counts: usd-core
    /// 26.11 drops a failed predicate's constancy.
    fn element_matches(
        component: &MatchComponent,
        path: &QueryPath<'_>,
        depth: usize,
        objects: &dyn ObjectFacts,
    ) -> bool {
        let is_property_element = depth > path.prims.len();
        let name = if is_property_element {
            path.property.unwrap_or_default()
        } else {
            path.prims[depth - 1]
        };
        let name_ok = match &component.name {
            NameTest::Any => true,
            NameTest::Exact(exact) => exact == name,
            NameTest::Glob(glob) => glob.is_match(name),
        };
        if !name_ok {
            return false;
        }
        let Some(predicate) = &component.predicate else {
            return true;
        };
        let object = if is_property_element {
            Object::Property { prim: path.owner() }
        } else {
            Object::Prim(path.prim_path(depth))
        };
        predicate.evaluate(object, objects).value
    }

    /// `_CheckExactMatch`: the segment at elements `at..`, within `..end`.
    fn matches_at(
        &self,
        segment: &Range<usize>,
        path: &QueryPath<'_>,
        at: usize,
        end: usize,
        objects: &dyn ObjectFacts,
    ) -> bool {
        segment.len() <= end.saturating_sub(at)
            && self.components[segment.clone()]
                .iter()
                .enumerate()
                .all(|(offset, component)| {
                    Self::element_matches(component, path, at + offset, objects)
                })
    }

    /// `_CheckMatch`: the segment at `*location`, or one element earlier
    /// (not before `begin`) when it starts bare; on a match `*location`
    /// moves past it.
    fn matches_near(
        &self,
        segment: &Range<usize>,
        path: &QueryPath<'_>,
        begin: usize,
        end: usize,
        location: &mut usize,
        objects: &dyn ObjectFacts,
    ) -> bool {
        if *location > begin
            && self.starts_bare(segment)
            && self.matches_at(segment, path, *location - 1, end, objects)
        {
            *location += segment.len() - 1;
            return true;
        }
        if self.matches_at(segment, path, *location, end, objects) {
            *location += segment.len();
            return true;
        }
        false
    }

    /// The depths of the path elements a match may use: `count` elements
    /// ending at the path, as `SdfPath::GetPrefixes(count)` (which never
    /// yields the pseudo-root) returns them. `None` when there are none.
    fn element_window(path_depth: usize, count: usize) -> Option<(usize, usize)> {
        let count = count.min(path_depth);
        (count > 0).then(|| (path_depth + 1 - count, path_depth + 1))
    }

    /// `_Match`: the value for one path, without search state. The first
    /// segment must match at the start unless the pattern begins with a
    /// stretch, the last at the end unless it ends with one, the others at
    /// their leftmost place.
    fn matches(&self, path: &QueryPath<'_>, objects: &dyn ObjectFacts) -> bool {
        if !self.has_prefix(path) || self.rejects_kind(path).is_some() {
            return false;
        }
        let base = self.prefix_depth();
        let depth = path.depth();
        if self.components.is_empty() {
            return self.stretch_begin || self.stretch_end || depth == base;
        }
        // A leading bare predicate may match the prefix's own last element.
        let extra = self.stretch_begin && self.components[0].is_bare() && base != 0;
        let Some((begin, end)) = Self::element_window(depth, depth - base + usize::from(extra))
        else {
            return false;
        };
        let last_component = self.components.len();
        let mut location = begin;
        for segment in &self.segments {
            if !self.stretch_begin && segment.start == 0 {
                if !self.matches_near(segment, path, begin, end, &mut location, objects) {
                    return false;
                }
                if !self.stretch_end && segment.end == last_component && location != end {
                    return false;
                }
            } else if !self.stretch_end && segment.end == last_component {
                if end - location < self.min_elements(segment) {
                    return false;
                }
                // usd-core reads before the path when the window is one
                // short (and may crash); nothing matches there.
                let Some(at) = end.checked_sub(segment.len()).filter(|at| *at >= begin) else {
                    return false;
                };
                if !self.matches_at(segment, path, at, end, objects) {
                    return false;
                }
                location = end;
            } else {
                if segment.len() > end - location {
                    return false;
                }
                let found = (location..=end - segment.len()).find_map(|start| {
                    let mut at = start;
                    self.matches_near(segment, path, begin, end, &mut at, objects)
                        .then_some(at)
                });
                match found {
                    Some(after) => location = after,
                    None => return false,
                }
            }
        }
        true
    }

    /// `_Next`: one step of the depth-first search, for a prim or a
    /// property path (a property is one level below its prim). A failed
    /// component is always a varying false, whatever its predicate said.
    fn next(
        &self,
        state: &mut PatternState,
        path: &QueryPath<'_>,
        objects: &dyn ObjectFacts,
    ) -> Outcome {
        let depth = path.depth();
        let base = self.prefix_depth();
        if let Some((_, value)) = state.constant {
            return Outcome::constant(value);
        }
        if state.matched.is_empty() && !self.has_prefix(path) {
            if self.prefix_is_below(path) {
                return Outcome::varying(false);
            }
            return state.set_constant(base, false);
        }
        match self.rejects_kind(path) {
            Some(true) => return Outcome::constant(false),
            Some(false) => return Outcome::varying(false),
            None => {}
        }
        if self.components.is_empty() {
            if self.stretch_begin || self.stretch_end {
                return state.set_constant(base, true);
            }
            if depth > base {
                return state.set_constant(base, false);
            }
            return Outcome::varying(true);
        }
        if state.matched.len() == self.segments.len() {
            state.matched.pop();
        }
        // Segments starting bare can match without consuming an element,
        // so several may complete at one path.
        loop {
            let index = state.matched.len();
            let segment = &self.segments[index];
            let is_final = index + 1 == self.segments.len();
            let from = state.matched.last().copied().unwrap_or(base);
            let available = depth.saturating_sub(from);
            if available < self.min_elements(segment) {
                return Outcome::varying(false);
            }
            let after_stretch = index > 0 || self.stretch_begin;
            if !after_stretch && available > segment.len() {
                return state.set_constant(depth, false);
            }
            let extra = after_stretch && self.starts_bare(segment);
            let Some((begin, end)) = Self::element_window(depth, available + usize::from(extra))
            else {
                return Outcome::varying(false);
            };
            // usd-core reads before the path when the window is one short
            // (and may crash); nothing matches there.
            let Some(at) = end.checked_sub(segment.len()).filter(|at| *at >= begin) else {
                return Outcome::varying(false);
            };
            let mut location = at;
            let matched = if is_final {
                let found = self.matches_at(segment, path, at, end, objects);
                location = end;
                found
            } else {
                self.matches_near(segment, path, begin, end, &mut location, objects)
            };
            if matched {
                state
                    .matched
                    .push(if location == end { depth } else { depth - 1 });
            }
            if !matched || is_final {
                break;
            }
        }
        if state.matched.len() == self.segments.len() {
            let last = state.matched.last().copied().unwrap_or(depth);
            if self.stretch_end {
                return state.set_constant(last, true);
            }
            if last == depth {
                return Outcome::varying(true);
            }
            return state.set_constant(last, false);
        }
        Outcome::varying(false)
    }
}

/// Per-pattern incremental search state.
#[derive(Clone, Debug, Default)]
struct PatternState {
    /// Depth at which each matched segment ended.
    matched: Vec<usize>,
    /// A result fixed for the subtree at this depth.
    constant: Option<(usize, bool)>,
}

impl PatternState {
    fn set_constant(&mut self, depth: usize, value: bool) -> Outcome {
        self.constant = Some((depth, value));
        Outcome::constant(value)
    }

    /// Forgets what was learned at `depth` and below, before visiting a
    /// path at `depth` (a sibling or an ancestor's sibling).
    fn pop(&mut self, depth: usize) {
        while self.matched.last().is_some_and(|&d| d >= depth) {
            self.matched.pop();
        }
        if self.constant.is_some_and(|(d, _)| depth <= d) {
            self.constant = None;
        }
    }
}

/// Evaluates like usd-core 26.11's `_EvalExpr`. A binary operator skips
/// its right operand only when the left one decides the result for the
/// whole subtree (constant and deciding); otherwise both are evaluated and
/// the result is constant when either operand decides it constantly or both
/// are constant (`c(A or B) = (A and cA) or (B and cB) or (cA and cB)`, and
/// dually for `and`).
fn evaluate(op: &Op, pattern: &mut dyn FnMut(usize) -> Outcome) -> Outcome {
    match op {
        Op::Pattern(index) => pattern(*index),
        Op::Not(inner) => {
            let inner = evaluate(inner, pattern);
            Outcome {
                value: !inner.value,
                constant: inner.constant,
            }
        }
        Op::Binary(set_op, left, right) => {
            let union = matches!(set_op, SetOp::Union | SetOp::ImpliedUnion);
            let left = evaluate(left, pattern);
            if left.value == union && left.constant {
                return left;
            }
            let mut right = evaluate(right, pattern);
            if *set_op == SetOp::Difference {
                right.value = !right.value;
            }
            // The value that decides the operator (true for union).
            let decides = |side: Outcome| side.value == union && side.constant;
            Outcome {
                value: if union {
                    left.value || right.value
                } else {
                    left.value && right.value
                },
                constant: decides(left) || decides(right) || (left.constant && right.constant),
            }
        }
    }
}

impl Matcher {
    /// The matcher for the empty expression.
    pub fn nothing() -> Matcher {
        Matcher {
            root: None,
            patterns: Vec::new(),
        }
    }

    pub(super) fn new(
        expression: &PathExpression,
        objects: &dyn ObjectFacts,
    ) -> Result<Matcher, LinkError> {
        if !expression.is_complete() {
            return Err(LinkError {
                message: format!(
                    "cannot evaluate incomplete expression '{expression}': it must contain only absolute paths and no references"
                ),
            });
        }
        fn build(
            node: &Node,
            patterns: &mut Vec<Pattern>,
            objects: &dyn ObjectFacts,
        ) -> Result<Op, LinkError> {
            Ok(match node {
                Node::Pattern(pattern) => {
                    patterns.push(Pattern::compile(pattern, objects)?);
                    Op::Pattern(patterns.len() - 1)
                }
                Node::Reference(_) => {
                    return Err(LinkError {
                        message: "unresolved expression reference".to_owned(),
                    });
                }
                Node::Complement(inner) => Op::Not(Box::new(build(inner, patterns, objects)?)),
                Node::Op(op, left, right) => Op::Binary(
                    *op,
                    Box::new(build(left, patterns, objects)?),
                    Box::new(build(right, patterns, objects)?),
                ),
            })
        }
        let mut patterns = Vec::new();
        let root = match &expression.root {
            Some(node) => Some(build(node, &mut patterns, objects)?),
            None => None,
        };
        Ok(Matcher { root, patterns })
    }

    /// Whether the object at `path` matches. Malformed paths never match.
    pub fn matches(&self, path: &str, objects: &dyn ObjectFacts) -> bool {
        let (Some(root), Some(path)) = (&self.root, QueryPath::parse(path)) else {
            return false;
        };
        evaluate(root, &mut |index| {
            Outcome::varying(self.patterns[index].matches(&path, objects))
        })
        .value
    }

    /// A fresh incremental searcher.
    pub fn searcher(&self) -> Searcher<'_> {
        Searcher {
            matcher: self,
            states: vec![PatternState::default(); self.patterns.len()],
            last_depth: 0,
        }
    }

    /// The prims (and, with `include_properties`, properties) that
    /// `UsdComputeIncludedPathsFromCollection` includes for this expression,
    /// given the stage's prims in traversal order. A constant result copies
    /// or skips the whole subtree; a prim that matches but may vary over
    /// descendants is included without its properties, as usd-core does.
    pub fn search(
        &self,
        prims: &[SearchObject<'_>],
        include_properties: bool,
        objects: &dyn ObjectFacts,
    ) -> Vec<String> {
        let mut included = Vec::new();
        // The visitor never breaks, so the whole set is collected.
        let _ = self.visit_included(prims, include_properties, objects, &mut |path| {
            included.push(path.to_owned());
            ControlFlow::Continue(())
        });
        included
    }

    /// [`Matcher::search`] as a visit: hands each included path to `emit`, in
    /// search order, until `emit` breaks (so a caller that needs only the
    /// first match stops there).
    pub fn visit_included(
        &self,
        prims: &[SearchObject<'_>],
        include_properties: bool,
        objects: &dyn ObjectFacts,
        emit: &mut dyn FnMut(&str) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let mut searcher = self.searcher();
        let mut index = 0;
        while index < prims.len() {
            let prim = prims[index];
            let result = searcher.next(prim.path, objects);
            let subtree_end = if result.constant {
                let mut end = index + 1;
                while end < prims.len() && is_descendant(prims[end].path, prim.path) {
                    end += 1;
                }
                end
            } else {
                index + 1
            };
            let mut did_properties = false;
            if result.value {
                if result.constant {
                    for object in &prims[index..subtree_end] {
                        emit(object.path)?;
                        if include_properties {
                            did_properties = true;
                            for name in object.property_names {
                                emit(&format!("{}.{name}", object.path))?;
                            }
                        }
                    }
                } else {
                    emit(prim.path)?;
                }
            }
            // Properties are tested unless the prim matched with a varying result.
            if include_properties && !did_properties && (!result.value || result.constant) {
                for name in prim.property_names {
                    let property = format!("{}.{name}", prim.path);
                    if searcher.next(&property, objects).value {
                        emit(&property)?;
                    }
                }
            }
            index = subtree_end;
        }
        ControlFlow::Continue(())
    }
}

fn is_descendant(path: &str, ancestor: &str) -> bool {
    if ancestor == "/" {
        return path != "/";
    }
    path.len() > ancestor.len()
        && path.starts_with(ancestor)
        && path.as_bytes()[ancestor.len()] == b'/'
}

/// Stateful depth-first evaluation (`SdfPathExpressionEval::
/// IncrementalSearcher`). Each path must be a child, a sibling, or a
/// sibling of an ancestor of the previous one; a property path counts as a
/// child of its prim.
pub struct Searcher<'m> {
    matcher: &'m Matcher,
    states: Vec<PatternState>,
    last_depth: usize,
}

impl Searcher<'_> {
    /// Advances to `path` and evaluates the expression there.
    pub fn next(&mut self, path: &str, objects: &dyn ObjectFacts) -> MatchResult {
        let (Some(root), Some(query)) = (&self.matcher.root, QueryPath::parse(path)) else {
            return MatchResult {
                value: false,
                constant: true,
            };
        };
        let depth = query.depth();
        if depth <= self.last_depth {
            for state in &mut self.states {
                state.pop(depth);
            }
        }
        self.last_depth = depth;
        let patterns = &self.matcher.patterns;
        let states = &mut self.states;
        let result = evaluate(root, &mut |index| {
            patterns[index].next(&mut states[index], &query, objects)
        });
        MatchResult {
            value: result.value,
            constant: result.constant,
        }
    }
}
