//! SdfPathExpression: parsing, canonical text, reference resolution and
//! evaluation, following usd-core 26.11 (the test oracle).
//!
//! An expression combines path patterns (`/World//`, `//*.inputs:*`,
//! `//{isa:SphereLight}`) and expression references (`%/World:lightLink`,
//! `%_`) with `~` (complement), implied union (blanks), `+`, `&` and `-`.
//! Binding, tightest first: `~`, implied union, `+`, `&`, `-`; binary
//! operators are left-associative.
//!
//! [`parse`] builds the tree exactly as usd-core's builder does, including
//! its simplifications (`// + x` is `//`, `~~x` is `x`, `x - //` is nothing),
//! so [`PathExpression`]'s `Display` reproduces `SdfPathExpression::GetText()`.
//! [`PathExpression::link`] binds embedded predicates against the Usd
//! collection predicate library and yields a [`Matcher`];
//! [`Matcher::search`] walks a stage's prims in traversal order the way
//! `UsdComputeIncludedPathsFromCollection` does.

mod format;
mod glob;
mod matcher;
mod parser;
mod predicate;

pub use matcher::{LinkError, MatchResult, Matcher, SearchObject, Searcher};
pub use predicate::{ArgValue, CallKind, FnArg, FnCall, PredicateExpression, PredicateOp};

use std::borrow::Cow;
use std::fmt;

/// A parse failure, positioned as usd-core positions it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExpressionError {
    /// 1-based column in Unicode scalar values.
    pub column: usize,
    /// 0-based byte offset into the expression text (usd-core reports
    /// `byte_offset + 1` as its "character").
    pub byte_offset: usize,
    /// What was expected, in usd-core's words where it has any.
    pub message: String,
}

impl fmt::Display for ExpressionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "column {}: {}", self.column, self.message)
    }
}

impl std::error::Error for ExpressionError {}

/// Parses path expression text. The empty string is the empty expression
/// (matches nothing); blanks alone are an error, as in usd-core. Anything
/// after a line end is ignored, as usd-core's grammar stops there.
pub fn parse(text: &str) -> Result<PathExpression, ExpressionError> {
    parser::parse_path_expression(text)
}

/// A prim's specifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Specifier {
    Def,
    Over,
    Class,
}

/// What the collection predicate library needs to know about composed-stage
/// objects. Prim arguments are absolute prim paths ("/World/Key").
pub trait ObjectFacts {
    /// `UsdPrim::IsAbstract` (a class, or under one).
    fn is_abstract(&self, prim: &str) -> bool;
    /// `UsdPrim::IsDefined` (the prim and all ancestors have defining specifiers).
    fn is_defined(&self, prim: &str) -> bool;
    /// `UsdPrim::IsModel`.
    fn is_model(&self, prim: &str) -> bool;
    /// `UsdPrim::IsGroup`.
    fn is_group(&self, prim: &str) -> bool;
    /// The authored `kind` metadata, if any.
    fn kind(&self, prim: &str) -> Option<String>;
    /// `KindRegistry::HasKind`. Defaults to the built-in kinds.
    fn has_kind(&self, kind: &str) -> bool {
        builtin_kind_base(kind).is_some()
    }
    /// `KindRegistry::IsA(kind, base)`. Defaults to the built-in hierarchy.
    fn kind_is_a(&self, kind: &str, base: &str) -> bool {
        let mut current = Some(kind);
        while let Some(k) = current {
            if k == base {
                return true;
            }
            current = builtin_kind_base(k).flatten();
        }
        false
    }
    /// The composed specifier.
    fn specifier(&self, prim: &str) -> Specifier;
    /// Whether the prim's schema type is (`strict`: exactly) the schema type
    /// named `type_name` ("Mesh", "Boundable", "SphereLight"); false for
    /// names that are not schema type names.
    fn type_is_a(&self, prim: &str, type_name: &str, strict: bool) -> bool;
    /// `UsdPrim::HasAPI` for the applied API schema named `api`
    /// ("CollectionAPI"), with an instance name for multiple-apply schemas.
    fn has_api(&self, prim: &str, api: &str, instance: Option<&str>) -> bool;
    /// The variant selection for `set`, if any.
    fn variant_selection(&self, prim: &str, set: &str) -> Option<String>;
}

/// The built-in kind registry: `Some(base)` for a known kind.
fn builtin_kind_base(kind: &str) -> Option<Option<&'static str>> {
    match kind {
        "model" | "subcomponent" => Some(None),
        "component" | "group" => Some(Some("model")),
        "assembly" => Some(Some("group")),
        _ => None,
    }
}

/// A parsed path expression. The default value is the empty expression,
/// which matches nothing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathExpression {
    root: Option<Node>,
}

#[derive(Clone, Debug, PartialEq)]
enum Node {
    Pattern(PathPattern),
    Reference(ExpressionReference),
    Complement(Box<Node>),
    Op(SetOp, Box<Node>, Box<Node>),
}

/// Binary set operators, in usd-core's precedence order (tightest first).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SetOp {
    /// Blanks between operands.
    ImpliedUnion,
    Union,
    Intersection,
    Difference,
}

impl SetOp {
    /// Rank used for reduction and parenthesization; complement is 0.
    fn rank(self) -> u8 {
        match self {
            SetOp::ImpliedUnion => 1,
            SetOp::Union => 2,
            SetOp::Intersection => 3,
            SetOp::Difference => 4,
        }
    }

    fn text(self) -> &'static str {
        match self {
            SetOp::ImpliedUnion => " ",
            SetOp::Union => " + ",
            SetOp::Intersection => " & ",
            SetOp::Difference => " - ",
        }
    }
}

/// `%path:name`, or the weaker reference `%_` (name `_`, empty path).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExpressionReference {
    /// The prim path as written ("/World", "..", ""); empty for `%:name` and `%_`.
    pub path: String,
    /// The collection name; `_` means the weaker expression.
    pub name: String,
}

impl ExpressionReference {
    /// Whether this refers to the weaker expression. usd-core decides by
    /// name alone, so `%/A:_` is weaker too.
    pub fn is_weaker(&self) -> bool {
        self.name == "_"
    }
}

/// A path pattern: a literal prefix path, then match components.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PathPattern {
    prefix: PatternPrefix,
    components: Vec<Component>,
    is_property: bool,
}

/// The literal leading part of a pattern, as an SdfPath.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct PatternPrefix {
    absolute: bool,
    /// Leading `..` elements of a relative path.
    parents: usize,
    prims: Vec<String>,
    property: Option<String>,
}

/// One match component. A stretch (`//`) has empty text and no predicate.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Component {
    text: String,
    predicate: Option<PredicateExpression>,
    is_literal: bool,
}

impl Component {
    fn is_stretch(&self) -> bool {
        self.text.is_empty() && self.predicate.is_none()
    }
}

impl PatternPrefix {
    fn is_reflexive(&self) -> bool {
        !self.absolute && self.parents == 0 && self.prims.is_empty() && self.property.is_none()
    }

    fn is_absolute_root(&self) -> bool {
        self.absolute && self.prims.is_empty() && self.property.is_none()
    }

    /// `SdfPath::MakeAbsolutePath`; `None` when `..` climbs above the root.
    fn make_absolute(&self, anchor: &[String]) -> Option<PatternPrefix> {
        if self.absolute {
            return Some(self.clone());
        }
        let keep = anchor.len().checked_sub(self.parents)?;
        let mut prims: Vec<String> = anchor[..keep].to_vec();
        prims.extend(self.prims.iter().cloned());
        Some(PatternPrefix {
            absolute: true,
            parents: 0,
            prims,
            property: self.property.clone(),
        })
    }
}

impl fmt::Display for PatternPrefix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.absolute {
            write!(f, "/{}", self.prims.join("/"))?;
        } else {
            let mut parts: Vec<&str> = vec![".."; self.parents];
            parts.extend(self.prims.iter().map(String::as_str));
            if parts.is_empty() {
                f.write_str(".")?;
            } else {
                f.write_str(&parts.join("/"))?;
            }
        }
        if let Some(property) = &self.property {
            write!(f, ".{property}")?;
        }
        Ok(())
    }
}

impl PathPattern {
    fn new() -> Self {
        PathPattern {
            prefix: PatternPrefix::default(),
            components: Vec::new(),
            is_property: false,
        }
    }

    fn is_everything(&self) -> bool {
        self.prefix.is_absolute_root()
            && !self.is_property
            && self.components.len() == 1
            && self.components[0].is_stretch()
    }

    fn has_trailing_stretch(&self) -> bool {
        !self.is_property && self.components.last().is_some_and(Component::is_stretch)
    }

    /// `SdfPathPattern::AppendChild`.
    fn append_child(&mut self, text: &str, predicate: Option<PredicateExpression>) {
        if self.is_property
            || (text.is_empty() && predicate.is_none() && self.has_trailing_stretch())
        {
            return;
        }
        let is_literal = is_identifier(text);
        if (is_literal || text == "..") && predicate.is_none() && self.components.is_empty() {
            if text == ".." {
                if self.prefix.prims.is_empty() && !self.prefix.absolute {
                    self.prefix.parents += 1;
                } else {
                    self.prefix.prims.pop();
                }
            } else {
                self.prefix.prims.push(text.to_owned());
            }
        } else {
            self.components.push(Component {
                text: text.to_owned(),
                predicate,
                is_literal,
            });
        }
    }

    /// `SdfPathPattern::AppendProperty`.
    fn append_property(&mut self, text: &str, predicate: Option<PredicateExpression>) {
        if self.is_property || (text.is_empty() && predicate.is_none()) {
            return;
        }
        let is_literal = is_namespaced_identifier(text);
        if is_literal && predicate.is_none() && self.components.is_empty() {
            self.prefix.property = Some(text.to_owned());
        } else {
            if self.has_trailing_stretch() {
                self.append_child("*", None);
            }
            self.components.push(Component {
                text: text.to_owned(),
                predicate,
                is_literal,
            });
        }
        self.is_property = true;
    }

    fn is_absolute(&self) -> bool {
        self.prefix.absolute
    }
}

impl fmt::Display for PathPattern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut text = String::new();
        if self.prefix.is_reflexive() {
            if self.components.first().is_none_or(Component::is_stretch) {
                text.push('.');
            }
        } else {
            text = self.prefix.to_string();
        }
        let root_prefix = self.prefix.is_absolute_root();
        let count = self.components.len();
        for (index, component) in self.components.iter().enumerate() {
            if component.is_stretch() {
                text.push_str(if index == 0 && root_prefix { "/" } else { "//" });
                continue;
            }
            if index + 1 == count && self.is_property {
                text.push('.');
            } else if !text.is_empty() && !text.ends_with('/') {
                text.push('/');
            }
            text.push_str(&component.text);
            if let Some(predicate) = &component.predicate {
                text.push('{');
                text.push_str(&predicate.to_string());
                text.push('}');
            }
        }
        f.write_str(&text)
    }
}

/// `SdfPath::IsValidIdentifier` for the ASCII text patterns can hold.
fn is_identifier(text: &str) -> bool {
    let mut bytes = text.bytes();
    bytes
        .next()
        .is_some_and(|b| b.is_ascii_alphabetic() || b == b'_')
        && bytes.all(|b| b.is_ascii_alphanumeric() || b == b'_')
}

/// `SdfPath::IsValidNamespacedIdentifier`: identifiers joined by `:`.
fn is_namespaced_identifier(text: &str) -> bool {
    text.split(':').all(is_identifier)
}

impl Node {
    fn is_everything(&self) -> bool {
        matches!(self, Node::Pattern(pattern) if pattern.is_everything())
    }
}

/// `SdfPathExpression::MakeComplement`, with its simplifications.
fn make_complement(operand: Option<Node>) -> Option<Node> {
    match operand {
        None => Some(everything()),
        Some(node) if node.is_everything() => None,
        Some(Node::Complement(inner)) => Some(*inner),
        Some(node) => Some(Node::Complement(Box::new(node))),
    }
}

/// `SdfPathExpression::MakeOp`, with its simplifications for operands that
/// are nothing (`None`) or everything (`//`).
fn make_op(op: SetOp, left: Option<Node>, right: Option<Node>) -> Option<Node> {
    let is_extreme = |side: &Option<Node>| side.as_ref().is_none_or(Node::is_everything);
    let (op, right) = if op == SetOp::Difference && (is_extreme(&left) || is_extreme(&right)) {
        (SetOp::Intersection, make_complement(right))
    } else {
        (op, right)
    };
    let intersect = op == SetOp::Intersection;
    match (left, right) {
        (None, right) => {
            if intersect {
                None
            } else {
                right
            }
        }
        (left, None) => {
            if intersect {
                None
            } else {
                left
            }
        }
        (Some(left), Some(right)) if left.is_everything() => {
            if intersect {
                Some(right)
            } else {
                Some(left)
            }
        }
        (Some(left), Some(right)) if right.is_everything() => {
            if intersect {
                Some(left)
            } else {
                Some(right)
            }
        }
        (Some(left), Some(right)) => Some(Node::Op(op, Box::new(left), Box::new(right))),
    }
}

fn everything() -> Node {
    let mut pattern = PathPattern::new();
    pattern.prefix.absolute = true;
    pattern.append_child("", None);
    Node::Pattern(pattern)
}

impl PathExpression {
    /// The empty expression: matches nothing.
    pub fn nothing() -> Self {
        PathExpression { root: None }
    }

    /// `//`: matches every prim and property.
    pub fn everything() -> Self {
        PathExpression {
            root: Some(everything()),
        }
    }

    /// Whether this is the empty expression.
    pub fn is_empty(&self) -> bool {
        self.root.is_none()
    }

    /// Whether any `%...` reference remains.
    pub fn contains_references(&self) -> bool {
        fn walk(node: &Node) -> bool {
            match node {
                Node::Reference(_) => true,
                Node::Pattern(_) => false,
                Node::Complement(inner) => walk(inner),
                Node::Op(_, left, right) => walk(left) || walk(right),
            }
        }
        self.root.as_ref().is_some_and(walk)
    }

    /// Whether a `%_` (or any `%...:_`) reference remains.
    pub fn contains_weaker_reference(&self) -> bool {
        self.references()
            .iter()
            .any(|reference| reference.is_weaker())
    }

    /// The references, in text order.
    pub fn references(&self) -> Vec<&ExpressionReference> {
        fn walk<'a>(node: &'a Node, out: &mut Vec<&'a ExpressionReference>) {
            match node {
                Node::Reference(reference) => out.push(reference),
                Node::Pattern(_) => {}
                Node::Complement(inner) => walk(inner, out),
                Node::Op(_, left, right) => {
                    walk(left, out);
                    walk(right, out);
                }
            }
        }
        let mut out = Vec::new();
        if let Some(root) = &self.root {
            walk(root, &mut out);
        }
        out
    }

    /// Whether every pattern and reference path is absolute.
    pub fn is_absolute(&self) -> bool {
        fn walk(node: &Node) -> bool {
            match node {
                Node::Reference(reference) => {
                    reference.path.is_empty() || reference.path.starts_with('/')
                }
                Node::Pattern(pattern) => pattern.is_absolute(),
                Node::Complement(inner) => walk(inner),
                Node::Op(_, left, right) => walk(left) && walk(right),
            }
        }
        self.root.as_ref().is_none_or(walk)
    }

    /// Whether usd-core can evaluate this: absolute, with no references.
    pub fn is_complete(&self) -> bool {
        self.is_absolute() && !self.contains_references()
    }

    /// Replaces `%_` by `weaker` and `%path:name` references via `resolve`
    /// (called with the path as written and the name). A `None` from
    /// either matches nothing, as usd-core's `UsdCollectionAPI` substitutes
    /// the empty expression for unresolvable references. The result is
    /// simplified as usd-core's `ResolveReferences` does.
    pub fn resolve_references(
        &self,
        weaker: Option<&PathExpression>,
        resolve: &mut dyn FnMut(&str, &str) -> Option<PathExpression>,
    ) -> PathExpression {
        fn walk(
            node: &Node,
            weaker: Option<&PathExpression>,
            resolve: &mut dyn FnMut(&str, &str) -> Option<PathExpression>,
        ) -> Option<Node> {
            match node {
                Node::Reference(reference) if reference.is_weaker() => {
                    weaker.and_then(|w| w.root.clone())
                }
                Node::Reference(reference) => {
                    resolve(&reference.path, &reference.name).and_then(|e| e.root)
                }
                Node::Pattern(_) => Some(node.clone()),
                Node::Complement(inner) => make_complement(walk(inner, weaker, resolve)),
                Node::Op(op, left, right) => {
                    let left = walk(left, weaker, resolve);
                    let right = walk(right, weaker, resolve);
                    make_op(*op, left, right)
                }
            }
        }
        PathExpression {
            root: self
                .root
                .as_ref()
                .and_then(|root| walk(root, weaker, resolve)),
        }
    }

    /// `SdfPathExpression::ComposeOver`: replaces only `%_` by `weaker`.
    pub fn compose_over(&self, weaker: &PathExpression) -> PathExpression {
        fn walk(node: &Node, weaker: &PathExpression) -> Option<Node> {
            match node {
                Node::Reference(reference) if reference.is_weaker() => weaker.root.clone(),
                Node::Reference(_) | Node::Pattern(_) => Some(node.clone()),
                Node::Complement(inner) => make_complement(walk(inner, weaker)),
                Node::Op(op, left, right) => make_op(*op, walk(left, weaker), walk(right, weaker)),
            }
        }
        PathExpression {
            root: self.root.as_ref().and_then(|root| walk(root, weaker)),
        }
    }

    /// `SdfPathExpression::MakeAbsolute`: anchors relative patterns and
    /// reference paths at the absolute prim path `anchor` (a collection's
    /// prim). A pattern whose `..` climbs above the root stays relative,
    /// as usd-core leaves it, so the expression then matches nothing.
    pub fn make_absolute(&self, anchor: &str) -> PathExpression {
        self.absolute(anchor).into_owned()
    }

    /// [`Self::make_absolute`], borrowing the expression when it is absolute already: most
    /// collections author no expression, and most expressions are absolute, so there is
    /// nothing to anchor and no tree to copy.
    pub fn absolute(&self, anchor: &str) -> Cow<'_, PathExpression> {
        if self.is_absolute() {
            return Cow::Borrowed(self);
        }
        let anchor_prims: Vec<String> = anchor
            .trim_start_matches('/')
            .split('/')
            .filter(|name| !name.is_empty())
            .map(str::to_owned)
            .collect();
        fn walk(node: &Node, anchor: &[String]) -> Node {
            match node {
                Node::Pattern(pattern) => {
                    let mut pattern = pattern.clone();
                    if let Some(prefix) = pattern.prefix.make_absolute(anchor) {
                        pattern.prefix = prefix;
                    }
                    Node::Pattern(pattern)
                }
                Node::Reference(reference) => {
                    let mut reference = reference.clone();
                    if !reference.path.is_empty() && !reference.path.starts_with('/') {
                        let relative = parse_reference_path(&reference.path);
                        if let Some(prefix) = relative.make_absolute(anchor) {
                            reference.path = prefix.to_string();
                        }
                    }
                    Node::Reference(reference)
                }
                Node::Complement(inner) => Node::Complement(Box::new(walk(inner, anchor))),
                Node::Op(op, left, right) => Node::Op(
                    *op,
                    Box::new(walk(left, anchor)),
                    Box::new(walk(right, anchor)),
                ),
            }
        }
        Cow::Owned(PathExpression {
            root: self.root.as_ref().map(|root| walk(root, &anchor_prims)),
        })
    }

    /// Binds the embedded predicates against the collection predicate
    /// library and compiles a [`Matcher`]. usd-core's evaluator is empty
    /// (matches nothing) when the expression is incomplete or a predicate
    /// fails to bind; the error says why.
    pub fn link(&self, objects: &dyn ObjectFacts) -> Result<Matcher, LinkError> {
        Matcher::new(self, objects)
    }

    /// Does the object at `path` (a prim path like "/World/A" or a property
    /// path "/World/A.inputs:x") match, as `UsdCollectionMembershipQuery::
    /// IsPathIncluded` decides for an expression collection? Links on every
    /// call; use [`PathExpression::link`] for repeated queries.
    pub fn matches(&self, path: &str, objects: &dyn ObjectFacts) -> bool {
        self.link(objects)
            .is_ok_and(|matcher| matcher.matches(path, objects))
    }
}

/// Splits a relative reference path ("../A", "A/B") into a prefix.
fn parse_reference_path(path: &str) -> PatternPrefix {
    let mut prefix = PatternPrefix::default();
    for element in path.split('/') {
        if element == ".." && prefix.prims.is_empty() {
            prefix.parents += 1;
        } else if !element.is_empty() && element != "." {
            prefix.prims.push(element.to_owned());
        }
    }
    prefix
}

impl fmt::Display for PathExpression {
    /// The canonical text, as `SdfPathExpression::GetText()` prints it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn write(node: &Node, parent: Option<(u8, bool)>, out: &mut String) {
            match node {
                Node::Pattern(pattern) => out.push_str(&pattern.to_string()),
                Node::Reference(reference) => {
                    out.push('%');
                    out.push_str(&reference.path);
                    if reference.is_weaker() {
                        out.push('_');
                    } else {
                        out.push(':');
                        out.push_str(&reference.name);
                    }
                }
                Node::Complement(inner) => {
                    out.push('~');
                    write(inner, Some((0, false)), out);
                }
                Node::Op(op, left, right) => {
                    let rank = op.rank();
                    let parenthesize = parent.is_some_and(|(parent_rank, is_right)| {
                        parent_rank < rank || (parent_rank == rank && is_right)
                    });
                    if parenthesize {
                        out.push('(');
                    }
                    write(left, Some((rank, false)), out);
                    out.push_str(op.text());
                    write(right, Some((rank, true)), out);
                    if parenthesize {
                        out.push(')');
                    }
                }
            }
        }
        let mut out = String::new();
        if let Some(root) = &self.root {
            write(root, None, &mut out);
        }
        f.write_str(&out)
    }
}

#[cfg(test)]
mod tests;

/// Checks that a `pathExpression` value parses (an ill-formed one makes usd-core reject
/// the whole layer); the error message says where and what was expected.
pub fn validate(text: &str) -> Result<(), String> {
    parse(text)
        .map(|_| ())
        .map_err(|e| format!("column {}: {}", e.column, e.message))
}
