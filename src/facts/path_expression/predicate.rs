//! Predicate expressions (`{isa:Mesh and not abstract}`) and the Usd
//! collection predicate library they are bound against.

use std::fmt;

use super::format::{format_double, quote};
use super::glob::PosixGlob;
use super::{ObjectFacts, Specifier};

/// A parsed predicate expression.
#[derive(Clone, Debug, PartialEq)]
pub struct PredicateExpression {
    pub(super) root: PredNode,
}

#[derive(Clone, Debug, PartialEq)]
pub(super) enum PredNode {
    Call(FnCall),
    Not(Box<PredNode>),
    Op(PredicateOp, Box<PredNode>, Box<PredNode>),
}

/// Binary predicate operators, tightest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum PredicateOp {
    /// Blanks between operands.
    ImpliedAnd,
    And,
    Or,
}

impl PredicateOp {
    /// Rank for reduction and parenthesization; `not` is 1.
    pub(super) fn rank(self) -> u8 {
        match self {
            PredicateOp::ImpliedAnd => 2,
            PredicateOp::And => 3,
            PredicateOp::Or => 4,
        }
    }
}

/// How a call was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CallKind {
    /// `name`
    Bare,
    /// `name:a,b`
    Colon,
    /// `name(a, k=v)`
    Paren,
}

/// One predicate function call.
#[derive(Clone, Debug, PartialEq)]
pub struct FnCall {
    pub kind: CallKind,
    pub name: String,
    pub args: Vec<FnArg>,
}

/// A call argument; `name` is empty for positional arguments.
#[derive(Clone, Debug, PartialEq)]
pub struct FnArg {
    pub name: String,
    pub value: ArgValue,
}

/// An argument value as usd-core's parser types it.
#[derive(Clone, Debug, PartialEq)]
pub enum ArgValue {
    Bool(bool),
    Int(i64),
    /// Parsed as f64 (`TfStringToDouble`); overflow gives infinity.
    Float(f64),
    String(String),
}

impl fmt::Display for ArgValue {
    /// `Sdf_FileIOUtility::StringFromVtValue`: bools print as 1 and 0.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArgValue::Bool(value) => f.write_str(if *value { "1" } else { "0" }),
            ArgValue::Int(value) => write!(f, "{value}"),
            ArgValue::Float(value) => f.write_str(&format_double(*value)),
            ArgValue::String(value) => f.write_str(&quote(value)),
        }
    }
}

impl fmt::Display for FnCall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)?;
        match self.kind {
            CallKind::Bare => Ok(()),
            CallKind::Colon => {
                let args: Vec<String> = self.args.iter().map(|arg| arg.value.to_string()).collect();
                if !args.is_empty() {
                    write!(f, ":{}", args.join(","))?;
                }
                Ok(())
            }
            CallKind::Paren => {
                let args: Vec<String> = self
                    .args
                    .iter()
                    .map(|arg| {
                        if arg.name.is_empty() {
                            arg.value.to_string()
                        } else {
                            format!("{}={}", arg.name, arg.value)
                        }
                    })
                    .collect();
                write!(f, "({})", args.join(", "))
            }
        }
    }
}

impl fmt::Display for PredicateExpression {
    /// `SdfPredicateExpression::GetText()`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn write(node: &PredNode, parent: Option<(u8, bool)>, out: &mut String) {
            match node {
                PredNode::Call(call) => out.push_str(&call.to_string()),
                PredNode::Not(inner) => {
                    out.push_str("not ");
                    write(inner, Some((1, false)), out);
                }
                PredNode::Op(op, left, right) => {
                    let rank = op.rank();
                    let parenthesize = parent.is_some_and(|(parent_rank, is_right)| {
                        parent_rank < rank || (parent_rank == rank && is_right)
                    });
                    if parenthesize {
                        out.push('(');
                    }
                    write(left, Some((rank, false)), out);
                    out.push_str(match op {
                        PredicateOp::ImpliedAnd => " ",
                        PredicateOp::And => " and ",
                        PredicateOp::Or => " or ",
                    });
                    write(right, Some((rank, true)), out);
                    if parenthesize {
                        out.push(')');
                    }
                }
            }
        }
        let mut out = String::new();
        write(&self.root, None, &mut out);
        f.write_str(&out)
    }
}

/// A predicate result and whether it holds for all descendants too
/// (`SdfPredicateFunctionResult`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    pub value: bool,
    pub constant: bool,
}

impl Outcome {
    pub(super) fn constant(value: bool) -> Self {
        Outcome {
            value,
            constant: true,
        }
    }

    pub(super) fn varying(value: bool) -> Self {
        Outcome {
            value,
            constant: false,
        }
    }

    /// `SetAndPropagateConstancy`: take `other`'s value; stay constant only
    /// while every result so far was constant.
    pub(super) fn propagate(&mut self, other: Outcome) {
        self.value = other.value;
        self.constant = self.constant && other.constant;
    }
}

/// The object a predicate is asked about.
#[derive(Clone, Copy, Debug)]
pub(super) enum Object<'a> {
    Prim(&'a str),
    /// A property, with its owning prim's path.
    Property {
        prim: &'a str,
    },
}

/// A library function bound to its arguments.
#[derive(Clone, Debug)]
pub(super) enum Bound {
    Abstract(bool),
    Defined(bool),
    Model(bool),
    Group(bool),
    Kind {
        kinds: Vec<String>,
        sub_kinds: bool,
    },
    Specifier {
        over: bool,
        def: bool,
        class: bool,
    },
    IsA {
        types: Vec<String>,
        strict: bool,
    },
    HasApi {
        apis: Vec<String>,
        instance: Option<String>,
    },
    Variant {
        exact: Vec<(String, String)>,
        globs: Vec<(String, PosixGlob)>,
    },
}

/// A predicate expression bound against the library.
#[derive(Clone, Debug)]
pub(super) enum LinkedPredicate {
    Call(Bound),
    Not(Box<LinkedPredicate>),
    Op(PredicateOp, Box<LinkedPredicate>, Box<LinkedPredicate>),
}

impl PredicateExpression {
    /// Binds every call, or names the first that the library rejects.
    pub(super) fn link(&self, objects: &dyn ObjectFacts) -> Result<LinkedPredicate, String> {
        fn walk(node: &PredNode, objects: &dyn ObjectFacts) -> Result<LinkedPredicate, String> {
            Ok(match node {
                PredNode::Call(call) => LinkedPredicate::Call(bind(call, objects)?),
                PredNode::Not(inner) => LinkedPredicate::Not(Box::new(walk(inner, objects)?)),
                PredNode::Op(op, left, right) => LinkedPredicate::Op(
                    *op,
                    Box::new(walk(left, objects)?),
                    Box::new(walk(right, objects)?),
                ),
            })
        }
        walk(&self.root, objects)
    }
}

/// `VtValue::Cast<bool>` of a parsed argument: numbers convert, strings do not.
fn cast_bool(value: &ArgValue) -> Option<bool> {
    match value {
        ArgValue::Bool(value) => Some(*value),
        ArgValue::Int(value) => Some(*value != 0),
        ArgValue::Float(value) => Some(*value != 0.0),
        ArgValue::String(_) => None,
    }
}

/// Binds a one-bool-parameter function (`abstract(isAbstract=true)`), as
/// `SdfPredicateLibrary::Define` does: at most one argument; a positional
/// one must cast to bool; a keyword one binds only under the parameter's
/// name, otherwise the default (true) is used and the argument ignored.
fn bind_flag(call: &FnCall, parameter: &str) -> Result<bool, String> {
    match call.args.as_slice() {
        [] => Ok(true),
        [arg] if arg.name.is_empty() || arg.name == parameter => {
            cast_bool(&arg.value).ok_or_else(|| failed(call))
        }
        [_] => Ok(true),
        _ => Err(failed(call)),
    }
}

fn failed(call: &FnCall) -> String {
    format!("Failed to bind call of {}", call.name)
}

/// `_IsStrict`: the first `strict` argument; bools count, strings count when
/// they start with 1, y or Y; usd-core's test for C++ `int` never sees the
/// parser's 64-bit integers, so integers and floats mean not strict.
fn is_strict(args: &[FnArg]) -> bool {
    args.iter()
        .find(|arg| arg.name == "strict")
        .is_some_and(|arg| match &arg.value {
            ArgValue::Bool(value) => *value,
            ArgValue::String(text) => text.starts_with(['1', 'y', 'Y']),
            ArgValue::Int(_) | ArgValue::Float(_) => false,
        })
}

fn positional_strings(args: &[FnArg]) -> impl Iterator<Item = &str> {
    args.iter().filter_map(|arg| match &arg.value {
        ArgValue::String(text) if arg.name.is_empty() => Some(text.as_str()),
        _ => None,
    })
}

fn bind(call: &FnCall, objects: &dyn ObjectFacts) -> Result<Bound, String> {
    match call.name.as_str() {
        "abstract" => Ok(Bound::Abstract(bind_flag(call, "isAbstract")?)),
        "defined" => Ok(Bound::Defined(bind_flag(call, "isDefined")?)),
        "model" => Ok(Bound::Model(bind_flag(call, "isModel")?)),
        "group" => Ok(Bound::Group(bind_flag(call, "isGroup")?)),
        "kind" => {
            let kinds: Vec<String> = positional_strings(&call.args)
                .filter(|kind| objects.has_kind(kind))
                .map(str::to_owned)
                .collect();
            if kinds.is_empty() {
                return Err(failed(call));
            }
            Ok(Bound::Kind {
                kinds,
                sub_kinds: !is_strict(&call.args),
            })
        }
        "specifier" => {
            let (mut over, mut def, mut class) = (false, false, false);
            for arg in &call.args {
                match (&arg.value, arg.name.is_empty()) {
                    (ArgValue::String(text), true) if text == "over" => over = true,
                    (ArgValue::String(text), true) if text == "def" => def = true,
                    (ArgValue::String(text), true) if text == "class" => class = true,
                    _ => return Err(failed(call)),
                }
            }
            Ok(Bound::Specifier { over, def, class })
        }
        "isa" => Ok(Bound::IsA {
            types: positional_strings(&call.args).map(str::to_owned).collect(),
            strict: is_strict(&call.args),
        }),
        "hasAPI" => {
            let mut instance = None;
            if let Some(arg) = call.args.iter().find(|arg| arg.name == "instanceName") {
                match &arg.value {
                    ArgValue::String(text) => {
                        instance = Some(text.clone()).filter(|t| !t.is_empty())
                    }
                    _ => return Err(failed(call)),
                }
            }
            Ok(Bound::HasApi {
                apis: positional_strings(&call.args).map(str::to_owned).collect(),
                instance,
            })
        }
        "variant" => {
            let mut exact = Vec::new();
            let mut globs = Vec::new();
            for arg in &call.args {
                let ArgValue::String(selection) = &arg.value else {
                    return Err(failed(call));
                };
                if arg.name.is_empty() {
                    return Err(failed(call));
                }
                if super::is_identifier(selection) {
                    exact.push((arg.name.clone(), selection.clone()));
                } else {
                    let glob = PosixGlob::compile(selection).ok_or_else(|| failed(call))?;
                    globs.push((arg.name.clone(), glob));
                }
            }
            Ok(Bound::Variant { exact, globs })
        }
        name => Err(format!("No registered function '{name}'")),
    }
}

impl Bound {
    fn evaluate(&self, object: Object<'_>, objects: &dyn ObjectFacts) -> Outcome {
        let prim = match object {
            Object::Prim(prim) => Some(prim),
            Object::Property { .. } => None,
        };
        let owner = match object {
            Object::Prim(prim) | Object::Property { prim } => prim,
        };
        match self {
            Bound::Abstract(wanted) => {
                let is_abstract = objects.is_abstract(owner);
                let outcome = is_abstract == *wanted;
                if is_abstract || prim.is_none() {
                    Outcome::constant(outcome)
                } else {
                    Outcome::varying(outcome)
                }
            }
            Bound::Defined(wanted) => {
                let is_defined = objects.is_defined(owner);
                let outcome = is_defined == *wanted;
                if !is_defined || prim.is_none() {
                    Outcome::constant(outcome)
                } else {
                    Outcome::varying(outcome)
                }
            }
            Bound::Model(wanted) | Bound::Group(wanted) => {
                let Some(prim) = prim else {
                    return Outcome::constant(false);
                };
                let flag = if matches!(self, Bound::Model(_)) {
                    objects.is_model(prim)
                } else {
                    objects.is_group(prim)
                };
                if flag {
                    Outcome::varying(flag == *wanted)
                } else {
                    Outcome::constant(flag == *wanted)
                }
            }
            _ => match prim {
                Some(prim) => Outcome::varying(self.evaluate_prim(prim, objects)),
                None => Outcome::constant(false),
            },
        }
    }

    /// The varying predicates, on a prim.
    fn evaluate_prim(&self, prim: &str, objects: &dyn ObjectFacts) -> bool {
        match self {
            Bound::Kind { kinds, sub_kinds } => objects.kind(prim).is_some_and(|kind| {
                kinds.iter().any(|query| {
                    if *sub_kinds {
                        objects.kind_is_a(&kind, query)
                    } else {
                        kind == *query
                    }
                })
            }),
            Bound::Specifier { over, def, class } => match objects.specifier(prim) {
                Specifier::Over => *over,
                Specifier::Def => *def,
                Specifier::Class => *class,
            },
            Bound::IsA { types, strict } => types
                .iter()
                .any(|name| objects.type_is_a(prim, name, *strict)),
            Bound::HasApi { apis, instance } => apis
                .iter()
                .any(|api| objects.has_api(prim, api, instance.as_deref())),
            Bound::Variant { exact, globs } => {
                let selection =
                    |set: &str| objects.variant_selection(prim, set).unwrap_or_default();
                exact.iter().all(|(set, wanted)| selection(set) == *wanted)
                    && globs
                        .iter()
                        .all(|(set, glob)| glob.is_match(&selection(set)))
            }
            Bound::Abstract(_) | Bound::Defined(_) | Bound::Model(_) | Bound::Group(_) => false,
        }
    }
}

impl LinkedPredicate {
    /// Evaluates with short-circuiting and constancy propagated as
    /// `SdfPredicateProgram` does: constant only if every call evaluated
    /// was constant.
    pub(super) fn evaluate(&self, object: Object<'_>, objects: &dyn ObjectFacts) -> Outcome {
        fn walk(
            node: &LinkedPredicate,
            object: Object<'_>,
            objects: &dyn ObjectFacts,
            result: &mut Outcome,
        ) {
            match node {
                LinkedPredicate::Call(bound) => result.propagate(bound.evaluate(object, objects)),
                LinkedPredicate::Not(inner) => {
                    walk(inner, object, objects, result);
                    result.value = !result.value;
                }
                LinkedPredicate::Op(op, left, right) => {
                    walk(left, object, objects, result);
                    let deciding = *op == PredicateOp::Or;
                    if result.value != deciding {
                        walk(right, object, objects, result);
                    }
                }
            }
        }
        let mut result = Outcome::constant(false);
        walk(self, object, objects, &mut result);
        result
    }
}
