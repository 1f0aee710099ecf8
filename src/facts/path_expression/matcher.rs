//! Evaluating linked path expressions: one path at a time (as
//! `UsdCollectionMembershipQuery::IsPathIncluded` does) or as an
//! incremental depth-first search with subtree pruning (as
//! `UsdComputeIncludedPathsFromCollection` does).

use std::fmt;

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

/// Which objects a pattern can match (usd-core's `_matchObjType`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Matches {
    Prims,
    Properties,
    /// Patterns ending in a stretch or a predicate-only element.
    Both,
}

/// A pattern split at its stretches into non-empty segments.
#[derive(Clone, Debug)]
struct Pattern {
    prefix: Vec<String>,
    prefix_property: Option<String>,
    matches: Matches,
    stretch_begin: bool,
    stretch_end: bool,
    segments: Vec<Vec<MatchComponent>>,
    /// Per segment: a lone predicate-only element after a stretch
    /// (`//{defined}`), which usd-core 26.11 also lets match the element
    /// before the stretch, so `/A//{defined}` includes `/A` itself (never
    /// the pseudo-root).
    optional: Vec<bool>,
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
            segments: Vec::new(),
            optional: Vec::new(),
        };
        let mut segment = Vec::new();
        for (index, component) in pattern.components.iter().enumerate() {
            if component.is_stretch() {
                if index == 0 {
                    compiled.stretch_begin = true;
                }
                if index + 1 == count {
                    compiled.stretch_end = true;
                }
                if !segment.is_empty() {
                    compiled.segments.push(std::mem::take(&mut segment));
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
            segment.push(MatchComponent { name, predicate });
        }
        if !segment.is_empty() {
            compiled.segments.push(segment);
        }
        compiled.optional = compiled
            .segments
            .iter()
            .enumerate()
            .map(|(index, segment)| {
                (index > 0 || compiled.stretch_begin)
                    && segment.len() == 1
                    && matches!(segment[0].name, NameTest::Any)
                    && segment[0].predicate.is_some()
            })
            .collect();
        let ends_predicate_only = pattern
            .components
            .last()
            .is_some_and(|last| last.text.is_empty() && last.predicate.is_some());
        compiled.matches = if pattern.is_property {
            Matches::Properties
        } else if compiled.stretch_end || ends_predicate_only {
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

    /// Elements the segments need at least (optional ones need none).
    fn component_count(&self) -> usize {
        self.segments
            .iter()
            .zip(&self.optional)
            .filter(|(_, optional)| !**optional)
            .map(|(segment, _)| segment.len())
            .sum()
    }

    /// Evaluates an optional segment's predicate on the object at `depth`
    /// (0 is the pseudo-root, one past the prims is the property).
    fn optional_holds(
        segment: &[MatchComponent],
        path: &QueryPath<'_>,
        depth: usize,
        objects: &dyn ObjectFacts,
    ) -> Outcome {
        let Some(predicate) = segment
            .first()
            .and_then(|component| component.predicate.as_ref())
        else {
            return Outcome::varying(true);
        };
        let object = if depth == 0 {
            Object::Prim("/")
        } else if depth > path.prims.len() {
            Object::Property { prim: path.owner() }
        } else {
            Object::Prim(path.prim_path(depth))
        };
        predicate.evaluate(object, objects)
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

    /// One component against path element `index` (0-based over prims, the
    /// property element at `prims.len()`).
    fn component_matches(
        component: &MatchComponent,
        path: &QueryPath<'_>,
        index: usize,
        names: bool,
        objects: &dyn ObjectFacts,
    ) -> Option<Outcome> {
        let is_property_element = index == path.prims.len();
        let name = if is_property_element {
            path.property.unwrap_or_default()
        } else {
            path.prims[index]
        };
        let explicit = matches!(component.name, NameTest::Any | NameTest::Exact(_));
        if names != explicit {
            return None;
        }
        let name_ok = match &component.name {
            NameTest::Any => true,
            NameTest::Exact(exact) => exact == name,
            NameTest::Glob(glob) => glob.is_match(name),
        };
        if !name_ok {
            return Some(Outcome::varying(false));
        }
        let predicate = component.predicate.as_ref()?;
        let object = if is_property_element {
            Object::Property { prim: path.owner() }
        } else {
            Object::Prim(path.prim_path(index + 1))
        };
        let outcome = predicate.evaluate(object, objects);
        (!outcome.value).then_some(outcome)
    }

    /// Checks `segment` at elements `start..`, explicit names first, then
    /// globs, as usd-core orders its checks; `None` means it matched.
    fn check_segment(
        segment: &[MatchComponent],
        path: &QueryPath<'_>,
        start: usize,
        objects: &dyn ObjectFacts,
    ) -> Option<Outcome> {
        for names in [true, false] {
            for (offset, component) in segment.iter().enumerate().rev() {
                if let Some(failure) =
                    Self::component_matches(component, path, start + offset, names, objects)
                {
                    return Some(failure);
                }
            }
        }
        None
    }

    /// Whether the object kind can match at all: `Some(constant)` when not.
    fn rejects_kind(&self, path: &QueryPath<'_>) -> Option<bool> {
        match (self.matches, path.property.is_some()) {
            (Matches::Properties, false) => Some(false),
            (Matches::Prims, true) => Some(true),
            _ => None,
        }
    }

    /// `_Match`: the value for one path, without search state. Elements
    /// after the prefix (the property name last) are matched segment by
    /// segment: the first at the start unless the pattern begins with a
    /// stretch, the last at the end unless it ends with one, the others at
    /// their leftmost place.
    fn matches(&self, path: &QueryPath<'_>, objects: &dyn ObjectFacts) -> bool {
        if !self.has_prefix(path) || self.rejects_kind(path).is_some() {
            return false;
        }
        let base = self.prefix_depth();
        let end = path.depth();
        if self.segments.is_empty() {
            return self.stretch_begin || self.stretch_end || end == base;
        }
        let mut location = base;
        let mut left = self.component_count();
        let last = self.segments.len() - 1;
        for (index, segment) in self.segments.iter().enumerate() {
            if left > end - location {
                return false;
            }
            if self.optional[index] {
                // Pick the first depth from `location` on whose object
                // satisfies the predicate; a final one must be the path.
                let found = if index == last && !self.stretch_end {
                    Self::optional_holds(segment, path, end, objects)
                        .value
                        .then_some(end)
                } else {
                    (location.max(1)..=end - left)
                        .find(|&depth| Self::optional_holds(segment, path, depth, objects).value)
                };
                match found {
                    Some(depth) => location = depth,
                    None => return false,
                }
                continue;
            }
            left -= segment.len();
            if index == 0 && !self.stretch_begin {
                if Self::check_segment(segment, path, location, objects).is_some() {
                    return false;
                }
                location += segment.len();
                if last == 0 && !self.stretch_end && location != end {
                    return false;
                }
            } else if index == last && !self.stretch_end {
                if Self::check_segment(segment, path, end - segment.len(), objects).is_some() {
                    return false;
                }
                location = end;
            } else {
                let latest = end - left - segment.len();
                match (location..=latest)
                    .find(|&at| Self::check_segment(segment, path, at, objects).is_none())
                {
                    Some(at) => location = at + segment.len(),
                    None => return false,
                }
            }
        }
        true
    }

    /// `_Next`: one step of the depth-first search, for a prim or a
    /// property path (a property is one level below its prim).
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
        if self.segments.is_empty() {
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
        let index = state.matched.len();
        let segment = &self.segments[index];
        let start = if index == 0 {
            base
        } else {
            state.matched[index - 1]
        };
        if self.optional[index] {
            // Self first (the object where the previous segment ended),
            // then the current path.
            let at_start = 0 < start
                && start < depth
                && Self::optional_holds(segment, path, start, objects).value;
            let outcome = if at_start {
                Outcome::varying(true)
            } else {
                Self::optional_holds(segment, path, depth, objects)
            };
            if !outcome.value {
                if outcome.constant {
                    state.constant = Some((depth, false));
                }
                return outcome;
            }
            state.matched.push(if at_start { start } else { depth });
            return self.after_match(state, path, objects);
        }
        let available = depth - start;
        if available < segment.len() {
            return Outcome::varying(false);
        }
        if index == 0 && !self.stretch_begin && available > segment.len() {
            return state.set_constant(depth, false);
        }
        if let Some(failure) = Self::check_segment(segment, path, depth - segment.len(), objects) {
            if failure.constant {
                state.constant = Some((depth, false));
            }
            return failure;
        }
        state.matched.push(depth);
        self.after_match(state, path, objects)
    }

    /// After a segment matched at this path: finish, or let following
    /// optional segments match here too.
    fn after_match(
        &self,
        state: &mut PatternState,
        path: &QueryPath<'_>,
        objects: &dyn ObjectFacts,
    ) -> Outcome {
        let depth = path.depth();
        while state.matched.len() < self.segments.len() && self.optional[state.matched.len()] {
            let segment = &self.segments[state.matched.len()];
            if !Self::optional_holds(segment, path, depth, objects).value {
                return Outcome::varying(false);
            }
            state.matched.push(depth);
        }
        if state.matched.len() == self.segments.len() {
            if self.stretch_end {
                return state.set_constant(depth, true);
            }
            return Outcome::varying(true);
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

/// Evaluates like `_EvalExpr`: short-circuiting, with constancy kept only
/// while every evaluated pattern was constant.
fn evaluate(op: &Op, result: &mut Outcome, pattern: &mut dyn FnMut(usize) -> Outcome) {
    match op {
        Op::Pattern(index) => result.propagate(pattern(*index)),
        Op::Not(inner) => {
            evaluate(inner, result, pattern);
            result.value = !result.value;
        }
        Op::Binary(set_op, left, right) => {
            evaluate(left, result, pattern);
            let deciding = matches!(set_op, SetOp::Union | SetOp::ImpliedUnion);
            if result.value == deciding {
                return;
            }
            evaluate(right, result, pattern);
            if *set_op == SetOp::Difference {
                result.value = !result.value;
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
        let mut result = Outcome::constant(false);
        evaluate(root, &mut result, &mut |index| {
            Outcome::varying(self.patterns[index].matches(&path, objects))
        });
        result.value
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
                        included.push(object.path.to_owned());
                        if include_properties {
                            did_properties = true;
                            included.extend(
                                object
                                    .property_names
                                    .iter()
                                    .map(|name| format!("{}.{name}", object.path)),
                            );
                        }
                    }
                } else {
                    included.push(prim.path.to_owned());
                }
            }
            // Properties are tested unless the prim matched with a varying result.
            if include_properties && !did_properties && (!result.value || result.constant) {
                for name in prim.property_names {
                    let property = format!("{}.{name}", prim.path);
                    if searcher.next(&property, objects).value {
                        included.push(property);
                    }
                }
            }
            index = subtree_end;
        }
        included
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
        let mut result = Outcome::constant(false);
        evaluate(root, &mut result, &mut |index| {
            patterns[index].next(&mut states[index], &query, objects)
        });
        MatchResult {
            value: result.value,
            constant: result.constant,
        }
    }
}
