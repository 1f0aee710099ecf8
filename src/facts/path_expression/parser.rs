//! A recursive-descent parser that follows usd-core 26.11's PEG grammar
//! rule for rule, including where it reports failures.
//!
//! Conventions mirror PEGTL's: a rule that fails returns `Ok(None)` and
//! leaves `pos` where it stopped (callers that backtrack restore it, as
//! `sor`, `opt`, `star` and `at` do); a failure inside a committed rule
//! (`must`, `if_must`) is an `Err` carrying that position and usd-core's
//! message.

use super::format::unescape;
use super::predicate::{
    ArgValue, CallKind, FnArg, FnCall, PredNode, PredicateExpression, PredicateOp,
};
use super::{
    ExpressionError, ExpressionReference, Node, PathExpression, PathPattern, SetOp,
    make_complement, make_op,
};

/// A committed-rule failure: byte offset and message ("" where usd-core has
/// none; the fallback says what we were reading then).
struct Fail {
    pos: usize,
    message: &'static str,
    fallback: &'static str,
}

type Step<T> = Result<Option<T>, Fail>;

/// Deepest nesting of groups accepted; deeper input is rejected rather than
/// exhausting the stack.
const MAX_DEPTH: usize = 256;

pub(super) fn parse_path_expression(text: &str) -> Result<PathExpression, ExpressionError> {
    if text.is_empty() {
        return Ok(PathExpression::nothing());
    }
    let mut parser = Parser {
        text,
        bytes: text.as_bytes(),
        pos: 0,
        depth: 0,
    };
    parser.run().map_err(|fail| {
        let column = text[..fail.pos].chars().count() + 1;
        let message = if fail.message.is_empty() {
            fail.fallback
        } else {
            fail.message
        };
        ExpressionError {
            column,
            byte_offset: fail.pos,
            message: message.to_owned(),
        }
    })
}

struct Parser<'a> {
    text: &'a str,
    bytes: &'a [u8],
    pos: usize,
    depth: usize,
}

fn is_blank(b: u8) -> bool {
    b == b' ' || b == b'\t'
}

fn is_ident_first(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_'
}

fn is_ident_other(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

const RESERVED: [&str; 6] = ["not", "and", "or", "inf", "true", "false"];

impl<'a> Parser<'a> {
    fn fail<T>(&self, message: &'static str, fallback: &'static str) -> Result<T, Fail> {
        Err(Fail {
            pos: self.pos,
            message,
            fallback,
        })
    }

    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.pos).copied()
    }

    fn peek_at(&self, offset: usize) -> Option<u8> {
        self.bytes.get(self.pos + offset).copied()
    }

    fn eat(&mut self, b: u8) -> bool {
        if self.peek() == Some(b) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn at_str(&self, s: &str) -> bool {
        self.bytes[self.pos..].starts_with(s.as_bytes())
    }

    fn blanks(&mut self) {
        while self.peek().is_some_and(is_blank) {
            self.pos += 1;
        }
    }

    /// PEGTL `identifier`; consumes only on success.
    fn identifier(&mut self) -> Option<&str> {
        let start = self.pos;
        if !self.peek().is_some_and(is_ident_first) {
            return None;
        }
        self.pos += 1;
        while self.peek().is_some_and(is_ident_other) {
            self.pos += 1;
        }
        Some(&self.text[start..self.pos])
    }

    /// `minus<identifier, ReservedWord>`; consumes only on success.
    fn name(&mut self) -> Option<String> {
        let start = self.pos;
        let word = self.identifier()?.to_owned();
        if RESERVED.contains(&word.as_str()) {
            self.pos = start;
            return None;
        }
        Some(word)
    }

    /// PEGTL `keyword`: the word not followed by an identifier character.
    fn keyword(&mut self, word: &str) -> bool {
        if self.at_str(word) && !self.peek_at(word.len()).is_some_and(is_ident_other) {
            self.pos += word.len();
            true
        } else {
            false
        }
    }

    fn enter(&mut self) -> Result<(), Fail> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return self.fail("", "expression nested too deeply");
        }
        Ok(())
    }

    fn run(&mut self) -> Result<PathExpression, Fail> {
        self.blanks();
        let Some(root) = self.path_expr()? else {
            return self.fail("expected path expression", "");
        };
        self.blanks();
        let at_end = self.pos == self.bytes.len() || self.at_str("\n") || self.at_str("\r\n");
        if !at_end {
            return self.fail("expected end of path expression", "");
        }
        Ok(PathExpression { root })
    }

    // ── Path expressions ────────────────────────────────────────────

    /// `PathExpr`: factors joined by operators, reduced by precedence as
    /// `Sdf_PathExprBuilder` reduces them. `Some(None)` is a factor that
    /// simplified to nothing.
    fn path_expr(&mut self) -> Step<Option<Node>> {
        self.enter()?;
        let Some(first) = self.path_factor()? else {
            self.depth -= 1;
            return Ok(None);
        };
        let mut operands = vec![first];
        let mut ops: Vec<SetOp> = Vec::new();
        loop {
            let save = self.pos;
            self.blanks();
            let op = match self.peek() {
                Some(b'+') => Some(SetOp::Union),
                Some(b'&') => Some(SetOp::Intersection),
                Some(b'-') => Some(SetOp::Difference),
                _ => None,
            };
            let (op, factor) = if let Some(op) = op {
                self.pos += 1;
                self.blanks();
                match self.path_factor()? {
                    Some(factor) => (op, factor),
                    None => return self.fail("expected path expression after operator", ""),
                }
            } else {
                self.pos = save;
                if !self.peek().is_some_and(is_blank) {
                    break;
                }
                self.blanks();
                match self.path_factor()? {
                    Some(factor) => (SetOp::ImpliedUnion, factor),
                    None => {
                        self.pos = save;
                        break;
                    }
                }
            };
            while ops.last().is_some_and(|top| top.rank() <= op.rank()) {
                reduce_set(&mut operands, &mut ops);
            }
            ops.push(op);
            operands.push(factor);
        }
        while !ops.is_empty() {
            reduce_set(&mut operands, &mut ops);
        }
        self.depth -= 1;
        Ok(operands.pop())
    }

    /// `PathFactor`: an optional `~`, then an atom.
    fn path_factor(&mut self) -> Step<Option<Node>> {
        let save = self.pos;
        self.blanks();
        let complement = self.eat(b'~');
        if complement {
            self.blanks();
        } else {
            self.pos = save;
        }
        let Some(atom) = self.path_atom()? else {
            return Ok(None);
        };
        Ok(Some(if complement {
            make_complement(atom)
        } else {
            atom
        }))
    }

    /// `PathExprAtom`: a reference, a pattern or a parenthesized group.
    fn path_atom(&mut self) -> Step<Option<Node>> {
        let start = self.pos;
        if let Some(reference) = self.reference()? {
            return Ok(Some(Some(Node::Reference(reference))));
        }
        self.pos = start;
        if let Some(pattern) = self.pattern()? {
            return Ok(Some(Some(Node::Pattern(pattern))));
        }
        self.pos = start;
        if !self.eat(b'(') {
            return Ok(None);
        }
        self.blanks();
        let Some(inner) = self.path_expr()? else {
            return self.fail("expected path expression after '('", "");
        };
        self.blanks();
        if !self.eat(b')') {
            return self.fail("expected ')' to close expression group", "");
        }
        Ok(Some(inner))
    }

    /// `ExpressionReference`: `%_`, or `%` and a reference path.
    fn reference(&mut self) -> Step<ExpressionReference> {
        if !self.eat(b'%') {
            return Ok(None);
        }
        if self.peek() == Some(b'_')
            && !self
                .peek_at(1)
                .is_some_and(|b| is_ident_other(b) || b == b':')
        {
            self.pos += 1;
            return Ok(Some(ExpressionReference {
                path: String::new(),
                name: "_".to_owned(),
            }));
        }
        let start = self.pos;
        const AFTER_SLASH: &str = "expected expression reference path after '/'";
        if self.eat(b'/') {
            self.reference_path_and_name(AFTER_SLASH)?;
        } else {
            if self.at_str("..") {
                self.pos += 2;
                while self.at_str("/..") {
                    self.pos += 3;
                }
            }
            if self.eat(b'/') {
                self.reference_path_and_name(AFTER_SLASH)?;
            } else if !self.reference_name()? {
                return self.fail("", "expected '_', ':name' or a path after '%'");
            }
        }
        let written = &self.text[start..self.pos];
        let (path, name) = written.rsplit_once(':').unwrap_or(("", written));
        Ok(Some(ExpressionReference {
            path: path.to_owned(),
            name: name.to_owned(),
        }))
    }

    /// `ExpressionRefPathAndName`, committed: `a/b:name`.
    fn reference_path_and_name(&mut self, message: &'static str) -> Result<(), Fail> {
        if self.identifier().is_none() {
            return self.fail(message, "");
        }
        while self.eat(b'/') {
            if self.identifier().is_none() {
                return self.fail("expected identifier", "");
            }
        }
        if !self.reference_name()? {
            return self.fail(message, "");
        }
        Ok(())
    }

    /// `ExpressionRefName`: `:` commits to an identifier.
    fn reference_name(&mut self) -> Result<bool, Fail> {
        if !self.eat(b':') {
            return Ok(false);
        }
        if self.identifier().is_none() {
            return self.fail("expected identifier", "");
        }
        Ok(true)
    }

    // ── Path patterns ───────────────────────────────────────────────

    /// `PathPattern`.
    fn pattern(&mut self) -> Step<PathPattern> {
        let mut pattern = PathPattern::new();
        let start = self.pos;
        if self.peek() == Some(b'/') {
            pattern.prefix.absolute = true;
            if self.at_str("//") {
                self.pos += 2;
                pattern.append_child("", None);
            } else {
                self.pos += 1;
            }
            self.optional_elements(&mut pattern)?;
            return Ok(Some(pattern));
        }
        if self.at_str("..") {
            self.pos += 2;
            pattern.append_child("..", None);
            while self.at_str("/..") {
                self.pos += 3;
                pattern.append_child("..", None);
            }
            if self.at_str("//") {
                self.pos += 2;
                pattern.append_child("", None);
                self.optional_elements(&mut pattern)?;
            } else if self.peek() == Some(b'/') {
                self.pos += 1;
                if self.elements(&mut pattern)?.is_none() {
                    return self.fail("expected path pattern element after '/'", "");
                }
            }
            return Ok(Some(pattern));
        }
        if self.elements(&mut pattern)?.is_some() {
            return Ok(Some(pattern));
        }
        self.pos = start;
        if !self.eat(b'.') {
            return Ok(None);
        }
        if self.at_str("//") {
            self.pos += 2;
            pattern.append_child("", None);
            self.optional_elements(&mut pattern)?;
        }
        Ok(Some(pattern))
    }

    /// `opt<PathPatternElems>`.
    fn optional_elements(&mut self, pattern: &mut PathPattern) -> Result<(), Fail> {
        let save = self.pos;
        if self.elements(pattern)?.is_none() {
            self.pos = save;
        }
        Ok(())
    }

    /// `PathPatternElems`: prim elements joined by `/` or `//`, then a
    /// `.property` element or a trailing `//`.
    fn elements(&mut self, pattern: &mut PathPattern) -> Step<()> {
        let Some((text, predicate)) = self.element(false)? else {
            return Ok(None);
        };
        pattern.append_child(text, predicate);
        loop {
            if self.at_str("//") {
                let save = self.pos;
                self.pos += 2;
                let ahead = self.element(false)?;
                match ahead {
                    Some((text, predicate)) => {
                        pattern.append_child("", None);
                        pattern.append_child(text, predicate);
                        continue;
                    }
                    None => {
                        self.pos = save;
                        break;
                    }
                }
            }
            if self.eat(b'/') {
                match self.element(false)? {
                    Some((text, predicate)) => pattern.append_child(text, predicate),
                    None => return self.fail("expected path pattern element", ""),
                }
                continue;
            }
            break;
        }
        if self.eat(b'.') {
            match self.element(true)? {
                Some((text, predicate)) => pattern.append_property(text, predicate),
                None => return self.fail("expected property pattern element after '.'", ""),
            }
        } else if self.at_str("//") {
            self.pos += 2;
            pattern.append_child("", None);
        }
        Ok(Some(()))
    }

    /// `PrimPathPatternElem` / `PropPathPatternElem`: wildcard text with an
    /// optional `{predicate}`, or a predicate alone.
    fn element(&mut self, property: bool) -> Step<(&'a str, Option<PredicateExpression>)> {
        let start = self.pos;
        loop {
            match self.peek() {
                Some(b'[') => {
                    self.pos += 1;
                    let body = self.pos;
                    while self.peek().is_some_and(|b| {
                        is_ident_other(b) || matches!(b, b'!' | b'-' | b'?' | b'*')
                    }) {
                        self.pos += 1;
                    }
                    if self.pos == body {
                        return self.fail("", "expected character class contents after '['");
                    }
                    if !self.eat(b']') {
                        return self.fail("expected ']' to close bracket class", "");
                    }
                }
                Some(b)
                    if is_ident_other(b) || b == b'?' || b == b'*' || (property && b == b':') =>
                {
                    self.pos += 1;
                }
                _ => break,
            }
        }
        // Borrowed: the pattern copies what it keeps.
        let whole: &'a str = self.text;
        let text = &whole[start..self.pos];
        let predicate = if self.peek() == Some(b'{') {
            Some(self.braced_predicate()?)
        } else {
            None
        };
        if text.is_empty() && predicate.is_none() {
            return Ok(None);
        }
        Ok(Some((text, predicate)))
    }

    /// `BracedPredExpr`: `{` commits to a predicate expression and `}`.
    fn braced_predicate(&mut self) -> Result<PredicateExpression, Fail> {
        self.pos += 1;
        self.blanks();
        let Some(root) = self.pred_expr()? else {
            return self.fail("", "expected predicate expression");
        };
        self.blanks();
        if !self.eat(b'}') {
            return self.fail("expected '}' to close predicate expression", "");
        }
        Ok(PredicateExpression { root })
    }

    // ── Predicate expressions ───────────────────────────────────────

    /// `PredExpr`: factors joined by `and`, `or` or blanks.
    fn pred_expr(&mut self) -> Step<PredNode> {
        self.enter()?;
        let Some(first) = self.pred_factor()? else {
            self.depth -= 1;
            return Ok(None);
        };
        let mut operands = vec![first];
        let mut ops: Vec<PredicateOp> = Vec::new();
        loop {
            let save = self.pos;
            self.blanks();
            let op = if self.keyword("and") {
                Some(PredicateOp::And)
            } else if self.keyword("or") {
                Some(PredicateOp::Or)
            } else {
                None
            };
            let (op, factor) = if let Some(op) = op {
                self.blanks();
                match self.pred_factor()? {
                    Some(factor) => (op, factor),
                    None => return self.fail("expected predicate expression after operator", ""),
                }
            } else {
                self.pos = save;
                if !self.peek().is_some_and(is_blank) {
                    break;
                }
                self.blanks();
                match self.pred_factor()? {
                    Some(factor) => (PredicateOp::ImpliedAnd, factor),
                    None => {
                        self.pos = save;
                        break;
                    }
                }
            };
            while ops.last().is_some_and(|top| top.rank() <= op.rank()) {
                reduce_pred(&mut operands, &mut ops);
            }
            ops.push(op);
            operands.push(factor);
        }
        while !ops.is_empty() {
            reduce_pred(&mut operands, &mut ops);
        }
        self.depth -= 1;
        Ok(operands.pop())
    }

    /// `PredFactor`: `not`s, then an atom.
    fn pred_factor(&mut self) -> Step<PredNode> {
        let save = self.pos;
        self.blanks();
        let mut nots = 0;
        if self.keyword("not") {
            nots = 1;
            loop {
                let before = self.pos;
                self.blanks();
                if self.pos > before && self.keyword("not") {
                    nots += 1;
                } else {
                    self.pos = before;
                    break;
                }
            }
            self.blanks();
        } else {
            self.pos = save;
        }
        let Some(mut atom) = self.pred_atom()? else {
            return Ok(None);
        };
        for _ in 0..nots {
            atom = PredNode::Not(Box::new(atom));
        }
        Ok(Some(atom))
    }

    /// `PredAtom`: a colon call, a parenthesized call, a bare call or a group.
    fn pred_atom(&mut self) -> Step<PredNode> {
        let start = self.pos;
        if let Some(name) = self.name() {
            if self.eat(b':') {
                let args = self.colon_args()?;
                return Ok(Some(call(CallKind::Colon, name, args)));
            }
            self.blanks();
            if self.eat(b'(') {
                self.blanks();
                let args = self.paren_args()?;
                self.blanks();
                if !self.eat(b')') {
                    return self.fail("expected ')' to close function call", "");
                }
                return Ok(Some(call(CallKind::Paren, name, args)));
            }
            self.pos = start + name.len();
            return Ok(Some(call(CallKind::Bare, name, Vec::new())));
        }
        if !self.eat(b'(') {
            return Ok(None);
        }
        self.blanks();
        let Some(inner) = self.pred_expr()? else {
            return self.fail("expected predicate expression after '('", "");
        };
        self.blanks();
        if !self.eat(b')') {
            return self.fail("expected ')' to close predicate expression group", "");
        }
        Ok(Some(inner))
    }

    /// `PredColonArgs`: values joined by bare commas.
    fn colon_args(&mut self) -> Result<Vec<FnArg>, Fail> {
        let mut args = vec![positional(self.arg_value()?)];
        while self.eat(b',') {
            args.push(positional(self.arg_value()?));
        }
        Ok(args)
    }

    /// `PredParenArgs`: positional values, then keyword arguments.
    fn paren_args(&mut self) -> Result<Vec<FnArg>, Fail> {
        let mut args = Vec::new();
        if self.at_keyword_prefix() {
            let save = self.pos;
            match self.keyword_args()? {
                Some(keyword_args) => args.extend(keyword_args),
                None => self.pos = save,
            }
            return Ok(args);
        }
        args.push(positional(self.arg_value()?));
        loop {
            let save = self.pos;
            self.blanks();
            if self.eat(b',') {
                self.blanks();
                if !self.at_keyword_prefix() {
                    args.push(positional(self.arg_value()?));
                    continue;
                }
            }
            self.pos = save;
            break;
        }
        let save = self.pos;
        self.blanks();
        if self.eat(b',') {
            self.blanks();
            match self.keyword_args()? {
                Some(keyword_args) => args.extend(keyword_args),
                None => return self.fail("expected keyword argument after ','", ""),
            }
        } else {
            self.pos = save;
        }
        Ok(args)
    }

    /// Lookahead for `PredKWArgPrefix`: `name =`.
    fn at_keyword_prefix(&mut self) -> bool {
        let save = self.pos;
        let found = self.name().is_some() && {
            self.blanks();
            self.peek() == Some(b'=')
        };
        self.pos = save;
        found
    }

    /// `PredKWArgs`: keyword arguments joined by commas; a comma commits.
    fn keyword_args(&mut self) -> Step<Vec<FnArg>> {
        let Some(first) = self.keyword_arg()? else {
            return Ok(None);
        };
        let mut args = vec![first];
        loop {
            let save = self.pos;
            self.blanks();
            if !self.eat(b',') {
                self.pos = save;
                break;
            }
            self.blanks();
            match self.keyword_arg()? {
                Some(arg) => args.push(arg),
                None => return self.fail("expected keyword argument after ','", ""),
            }
        }
        Ok(Some(args))
    }

    /// `PredKWArg`: `name = value`.
    fn keyword_arg(&mut self) -> Step<FnArg> {
        let Some(name) = self.name() else {
            return Ok(None);
        };
        self.blanks();
        if !self.eat(b'=') {
            return Ok(None);
        }
        self.blanks();
        let value = self.arg_value()?;
        Ok(Some(FnArg { name, value }))
    }

    /// `PredArgVal`: a float, an integer, a bool or a (possibly empty) string.
    fn arg_value(&mut self) -> Result<ArgValue, Fail> {
        let start = self.pos;
        if let Some(value) = self.float()? {
            return Ok(ArgValue::Float(value));
        }
        self.pos = start;
        self.eat(b'-');
        let digits = self.pos;
        while self.peek().is_some_and(|b| b.is_ascii_digit()) {
            self.pos += 1;
        }
        // Out-of-range integers fail here and become strings below.
        if self.pos > digits
            && let Ok(value) = self.text[start..self.pos].parse::<i64>()
        {
            return Ok(ArgValue::Int(value));
        }
        self.pos = start;
        if self.keyword("true") {
            return Ok(ArgValue::Bool(true));
        }
        if self.keyword("false") {
            return Ok(ArgValue::Bool(false));
        }
        if let Some(quote) = self.peek().filter(|b| *b == b'"' || *b == b'\'') {
            return self.quoted_string(quote).map(ArgValue::String);
        }
        while self.peek().is_some_and(|b| {
            is_ident_other(b)
                || matches!(
                    b,
                    b'~' | b'!'
                        | b'@'
                        | b'#'
                        | b'$'
                        | b'%'
                        | b'^'
                        | b'&'
                        | b'*'
                        | b'-'
                        | b'+'
                        | b'='
                        | b'|'
                        | b'\\'
                        | b'.'
                        | b'?'
                        | b'/'
                )
        }) {
            self.pos += 1;
        }
        Ok(ArgValue::String(unescape(&self.text[start..self.pos])))
    }

    /// `PredArgFloat`: `inf`, or digits with a fraction and/or exponent.
    fn float(&mut self) -> Step<f64> {
        let start = self.pos;
        let negative = self.eat(b'-');
        if self.keyword("inf") {
            return Ok(Some(if negative {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }));
        }
        if !self.digits() {
            return Ok(None);
        }
        if self.eat(b'.') {
            if !self.digits() {
                return self.fail("expected digits", "");
            }
            if matches!(self.peek(), Some(b'e' | b'E')) {
                self.exponent()?;
            }
        } else if matches!(self.peek(), Some(b'e' | b'E')) {
            self.exponent()?;
        } else {
            return Ok(None);
        }
        // Rust's parse, like strtod, rounds to nearest and overflows to inf.
        let value = self.text[start..self.pos]
            .parse::<f64>()
            .unwrap_or(f64::NAN);
        Ok(Some(value))
    }

    fn digits(&mut self) -> bool {
        let start = self.pos;
        while self.peek().is_some_and(|b| b.is_ascii_digit()) {
            self.pos += 1;
        }
        self.pos > start
    }

    /// `Exp`: `e` commits to optional sign and digits.
    fn exponent(&mut self) -> Result<(), Fail> {
        self.pos += 1;
        if matches!(self.peek(), Some(b'+' | b'-')) {
            self.pos += 1;
        }
        if !self.digits() {
            return self.fail("expected digits", "");
        }
        Ok(())
    }

    /// `QuotedString`: escapes limited to the quote, `\\` and `bfnrt`; raw
    /// characters below U+0020 are not allowed.
    fn quoted_string(&mut self, quote: u8) -> Result<String, Fail> {
        let start = self.pos;
        self.pos += 1;
        loop {
            let Some(c) = self.text[self.pos..].chars().next() else {
                return self.fail("", "unterminated quoted string");
            };
            if c as u32 == u32::from(quote) {
                self.pos += 1;
                break;
            }
            if c == '\\' {
                self.pos += 1;
                match self.peek() {
                    Some(b)
                        if b == quote || matches!(b, b'\\' | b'b' | b'f' | b'n' | b'r' | b't') =>
                    {
                        self.pos += 1;
                    }
                    _ => return self.fail("expected escape character after '\\'", ""),
                }
                continue;
            }
            if (c as u32) < 0x20 {
                return self.fail("", "control character in quoted string");
            }
            self.pos += c.len_utf8();
        }
        Ok(unescape(&self.text[start + 1..self.pos - 1]))
    }
}

fn call(kind: CallKind, name: String, args: Vec<FnArg>) -> PredNode {
    PredNode::Call(FnCall { kind, name, args })
}

fn positional(value: ArgValue) -> FnArg {
    FnArg {
        name: String::new(),
        value,
    }
}

fn reduce_set(operands: &mut Vec<Option<Node>>, ops: &mut Vec<SetOp>) {
    if let (Some(op), Some(right), Some(left)) = (ops.pop(), operands.pop(), operands.pop()) {
        operands.push(make_op(op, left, right));
    }
}

fn reduce_pred(operands: &mut Vec<PredNode>, ops: &mut Vec<PredicateOp>) {
    if let (Some(op), Some(right), Some(left)) = (ops.pop(), operands.pop(), operands.pop()) {
        operands.push(PredNode::Op(op, Box::new(left), Box::new(right)));
    }
}
