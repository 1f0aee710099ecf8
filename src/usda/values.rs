//! Value literals: typed values for attributes, dictionaries and registered metadata, and
//! untyped values for fields usd-core does not know. Conversions follow usd-core's text
//! reader (integers range-checked, reals cast to their width, `bool` from numbers and
//! yes/no/true/false strings).

use std::borrow::Cow;

use super::lex::{
    Cursor, Nesting, NumberLiteral, NumberScan, PResult, check_asset_path, number_at, number_value,
    scan_number,
};
use super::names::NameTable;
use super::numeric_array;
use super::path::PathError;
use super::types::{Number, Scalar, ValueType};
use crate::source::Span;
use crate::value::{Precision, Value};

/// One atom of a value literal.
/// Text is borrowed from the layer where it can be: most is interned, never kept as is.
enum Atom<'a> {
    Number(NumberLiteral),
    /// Identifiers (TfToken in usd-core's reader).
    Identifier(Cow<'a, str>),
    String(Cow<'a, str>),
    Asset(Cow<'a, str>),
}

/// Arrays longer than this (in bytes of text) are checked but not converted while reading.
pub const DEFER_ARRAY_BYTES: usize = 2048;

impl<'a> Cursor<'a> {
    fn atom(&mut self) -> PResult<Option<Atom<'a>>> {
        let atom = self.atom_unchecked()?;
        if atom.is_some() {
            self.untyped_samples_pending = false;
        }
        Ok(atom)
    }

    fn atom_unchecked(&mut self) -> PResult<Option<Atom<'a>>> {
        match scan_number(self.rest()) {
            NumberScan::Ok(text) => {
                self.pos += text.len();
                return Ok(Some(Atom::Number(number_value(text))));
            }
            NumberScan::Error(message) => return self.error(self.pos, message),
            NumberScan::None => {}
        }
        if let Some(id) = self.identifier() {
            return Ok(Some(Atom::Identifier(Cow::Borrowed(id))));
        }
        if let Some(s) = self.string_text()? {
            return Ok(Some(Atom::String(s)));
        }
        if let Some(a) = self.asset_ref()? {
            return Ok(Some(Atom::Asset(Cow::Owned(a))));
        }
        Ok(None)
    }

    /// Skips a number without converting it, when only its validity for a real is needed.
    fn skip_real_number(&mut self) -> PResult<bool> {
        match scan_number(self.rest()) {
            NumberScan::Ok(text) => {
                self.pos += text.len();
                Ok(true)
            }
            NumberScan::Error(message) => self.error(self.pos, message),
            NumberScan::None => Ok(false),
        }
    }

    /// `pad<',', InlinePadding, MultilinePadding>`: a list separator.
    fn list_separator(&mut self) -> PResult<bool> {
        let start = self.pos;
        self.inline_pad()?;
        if self.eat(",") {
            self.multiline_pad()?;
            Ok(true)
        } else {
            self.pos = start;
            Ok(false)
        }
    }

    /// Parses the elements of a `ListOf<R>` interior until `close`, calling `item` for
    /// each; the opener has been consumed. Returns the item count.
    pub(crate) fn list_of(
        &mut self,
        close: &str,
        what: &str,
        mut item: impl FnMut(&mut Self) -> PResult<bool>,
    ) -> PResult<usize> {
        self.multiline_pad()?;
        let mut count = 0;
        if item(self)? {
            count += 1;
            loop {
                let save = self.pos;
                if !self.list_separator()? {
                    break;
                }
                if item(self)? {
                    count += 1;
                } else {
                    // A trailing separator (list_tail) is allowed.
                    let _ = save;
                    break;
                }
            }
            self.multiline_pad()?;
        }
        if !self.eat(close) {
            return self.expected(&format!("'{close}' or another {what}"));
        }
        Ok(count)
    }

    /// A typed value (not `None`). With `build` false, a numeric array is only checked.
    ///
    /// A path `<...>` is a value of every type to usd-core's grammar (it stores the path
    /// whatever the declared type), so it is read as [`Value::Path`].
    pub(crate) fn typed_value(&mut self, ty: ValueType, build: bool) -> PResult<Option<Value>> {
        let start = self.pos;
        if self.at("<") {
            return Ok(Some(Value::Path(self.path_ref()?.into())));
        }
        if self.untyped_samples_pending {
            // usd-core's broken value reader (see `untyped_samples_pending`) reads the next
            // value without its type, which repairs it.
            return match self.untyped_value()? {
                Some(value) => Ok(Some(value)),
                None => self.expected("a value"),
            };
        }
        if ty.is_array {
            if !self.at("[") {
                return self.error(start, "type name has [] for a non-shaped value");
            }
            return self.array_value(ty.scalar, build);
        }
        if self.at("[") {
            return self.error(start, "type name missing [] for a shaped value");
        }
        self.scalar_value(ty.scalar, 0).map(Some)
    }

    /// `[` InlinePadding* `]`: the one form of an empty list (a line end or a `#` comment
    /// inside makes it a list that needs an item, as in usd-core's grammar).
    fn empty_list(&mut self) -> PResult<bool> {
        let start = self.pos;
        self.pos += 1;
        self.inline_pad()?;
        if self.eat("]") {
            return Ok(true);
        }
        self.pos = start;
        Ok(false)
    }

    /// A `[...]` value of `scalar` elements. When only checking, the common shape of a
    /// numeric array goes through [`numeric_array::check`] first; anything it does not
    /// accept is read from its start by the general path.
    fn array_value(&mut self, scalar: Scalar, build: bool) -> PResult<Option<Value>> {
        let start = self.pos;
        // The general path nests one level for the list: past the limit that is an error.
        if !build
            && self.can_enter(Nesting::List)
            && let Some(end) = numeric_array::check(self.src.as_bytes(), start, scalar)
        {
            if end - start > DEFER_ARRAY_BYTES {
                self.pos = end;
                return Ok(None);
            }
            // Small: convert it now.
            if let Some(value) = self.checked_numeric_array(scalar, start) {
                debug_assert_eq!(self.pos, end);
                return Ok(Some(value));
            }
            let value = self.general_array_value(scalar, true)?;
            debug_assert_eq!(self.pos, end);
            return Ok(value);
        }
        self.general_array_value(scalar, build)
    }

    /// The array of numbers or real vectors at `start`, which [`numeric_array::check`]
    /// accepted, converted straight from its numbers as the general path converts each
    /// element; None (nothing read) for the element types left to the general path.
    fn checked_numeric_array(&mut self, scalar: Scalar, start: usize) -> Option<Value> {
        /// What each element is made of.
        enum Elements {
            Numbers(Number),
            RealVectors(Precision, usize),
        }
        let elements = match scalar {
            Scalar::Number(number) => Elements::Numbers(number),
            Scalar::Vector(Number::Real(precision), arity) => {
                Elements::RealVectors(precision, arity)
            }
            Scalar::Quat(precision) => Elements::RealVectors(precision, 4),
            _ => return None,
        };
        let (numbers, end) = numeric_array::numbers(self.src.as_bytes(), start, scalar)?;
        let items = match elements {
            Elements::Numbers(number) => {
                let mut items = Vec::with_capacity(numbers.len());
                for &literal in &numbers {
                    items.push(number_from_literal(number, literal)?);
                }
                items
            }
            Elements::RealVectors(precision, arity) => {
                let mut items = Vec::with_capacity(numbers.len() / arity);
                for numbers in numbers.chunks(arity) {
                    items.push(Self::real_vector(numbers, precision)?);
                }
                items
            }
        };
        let items = self.names.array(items);
        Some(self.after_numbers(Value::Array(items), end))
    }

    /// The general path of [`Self::array_value`]: every shape, nesting and error.
    pub(super) fn general_array_value(
        &mut self,
        scalar: Scalar,
        build: bool,
    ) -> PResult<Option<Value>> {
        if self.empty_list()? {
            return Ok(Some(Value::Array(self.names.array(Vec::new()))));
        }
        let start = self.pos;
        // A token array read before (`xformOpOrder` on every prim) is found by its text up
        // to the first `]`: reading the same text gives the same array, and ends there.
        // (A `]` in a string makes that text too short to be found: it is read.)
        let bytes = self.src.as_bytes();
        let up_to_bracket = (scalar == Scalar::Token && self.can_enter(Nesting::List))
            .then(|| memchr::memchr(b']', &bytes[start..]))
            .flatten()
            .map(|len| &self.src[start..=start + len]);
        if let Some(text) = up_to_bracket
            && let Some(items) = self.names.token_array_read_from(text)
        {
            self.pos = start + text.len();
            // As after reading its strings: usd-core's value reader is sound again.
            self.untyped_samples_pending = false;
            return Ok(Some(Value::Array(items)));
        }
        // Token and string arrays are nearly always a flat list of quoted strings: read
        // them without the general path's per-atom dispatch.
        if matches!(scalar, Scalar::Token | Scalar::String)
            && let Some(items) = self
                .quoted_list(|c, text, _| convert_text(scalar, Atom::String(text), &mut c.names))
        {
            let items = self.names.array(items);
            if let Some(text) = up_to_bracket
                && text.len() == self.pos - start
            {
                self.names.keep_token_array_text(text, &items);
            }
            return Ok(Some(Value::Array(items)));
        }
        self.nested_array_value(scalar, build)
    }

    /// A non-empty `[...]` value of any shape, by the general path.
    fn nested_array_value(&mut self, scalar: Scalar, build: bool) -> PResult<Option<Value>> {
        let start = self.pos;
        let mut items = Vec::new();
        let mut shape: Vec<Option<usize>> = Vec::new();
        let quick = !build && scalar.is_numeric();
        self.pos += 1;
        self.nested_list(scalar, quick, 0, &mut shape, &mut items)?;
        if quick && self.pos - start > DEFER_ARRAY_BYTES {
            return Ok(None);
        }
        if quick {
            // Small: convert it now.
            let end = self.pos;
            self.pos = start;
            let value = self.general_array_value(scalar, true)?;
            debug_assert_eq!(self.pos, end);
            return Ok(value);
        }
        // The shared slice is exact: growth by doubling left a third of the list unused.
        Ok(Some(Value::Array(self.names.array(items))))
    }

    /// `[ "a", 'b', ... ]`: one or more quoted strings and nothing else, each made an item
    /// by `item` from its text and span. None, with nothing read, for any other shape (an
    /// error included), which the general path then reads, and reports, from the start.
    pub(crate) fn quoted_list<T>(
        &mut self,
        mut item: impl FnMut(&mut Self, Cow<'a, str>, Span) -> Option<T>,
    ) -> Option<Vec<T>> {
        let start = self.pos;
        // The general path nests one level for the list: at the limit, it reports that.
        if !self.at("[") || !self.can_enter(Nesting::List) {
            return None;
        }
        self.pos += 1;
        let mut items = Vec::new();
        let read = self.list_of("]", "string", |c| {
            let at = c.pos;
            let Some(text) = c.string_text()? else {
                return Ok(false);
            };
            let span = Span::new(at, c.pos);
            match item(c, text, span) {
                Some(value) => items.push(value),
                None => return c.error(at, ""),
            }
            Ok(true)
        });
        if !matches!(read, Ok(n) if n > 0) {
            self.pos = start;
            return None;
        }
        // Atoms were read: as after any atom, usd-core's value reader is sound again.
        self.untyped_samples_pending = false;
        Some(items)
    }

    /// One list level; `shape` records the length at each depth to reject ragged lists.
    fn nested_list(
        &mut self,
        scalar: Scalar,
        quick: bool,
        depth: usize,
        shape: &mut Vec<Option<usize>>,
        items: &mut Vec<Value>,
    ) -> PResult<()> {
        let list_start = self.pos - 1;
        self.enter(Nesting::List)?;
        let mut sub_lists = 0usize;
        let mut atoms = 0usize;
        let count = self.list_of("]", "value", |c| {
            c.inline_pad()?;
            if c.eat("[") {
                sub_lists += 1;
                c.nested_list(scalar, quick, depth + 1, shape, items)?;
                return Ok(true);
            }
            let at = c.pos;
            if c.at("(") || !c.at("]") && !c.at(",") {
                if quick {
                    if !c.check_element(scalar)? {
                        return Ok(false);
                    }
                } else {
                    match c.element(scalar)? {
                        Some(v) => items.push(v),
                        None => {
                            c.pos = at;
                            return Ok(false);
                        }
                    }
                }
                atoms += 1;
                return Ok(true);
            }
            Ok(false)
        })?;
        if count == 0 {
            return self.error(list_start, "expected a value in the list");
        }
        if sub_lists > 0 && atoms > 0 {
            return self.error(list_start, "non-square shaped value");
        }
        // `shape[d]`: the length every list at depth d must have (the first one's), and
        // a list of numbers must be as deep as the first one reached.
        if sub_lists == 0 && !shape.is_empty() && shape.len() != depth + 1 {
            return self.error(list_start, "non-square shaped value");
        }
        if shape.len() <= depth {
            shape.resize(depth + 1, None);
        }
        match shape[depth] {
            None => shape[depth] = Some(count),
            Some(expected) if expected != count => {
                return self.error(list_start, "non-square shaped value");
            }
            Some(_) => {}
        }
        self.leave(Nesting::List);
        Ok(())
    }

    /// One array element: an atom for scalars, a tuple for vectors, quats and matrices.
    fn element(&mut self, scalar: Scalar) -> PResult<Option<Value>> {
        if !self.at("(") && !scalar.dimensions().is_empty() {
            return self.error(self.pos, "tuple dimensions error: expected a tuple");
        }
        if self.at("(") || scalar.dimensions().is_empty() {
            return self.scalar_value(scalar, 0).map(Some);
        }
        Ok(None)
    }

    /// Checks one element of a numeric array without converting reals.
    fn check_element(&mut self, scalar: Scalar) -> PResult<bool> {
        match scalar {
            Scalar::Number(Number::Real(_)) | Scalar::Number(Number::TimeCode) => {
                if self.skip_real_number()? {
                    return Ok(true);
                }
                self.scalar_value(scalar, 0)?;
                Ok(true)
            }
            Scalar::Vector(Number::Real(_), n) => self.check_real_tuple(n),
            Scalar::Number(Number::Int) => {
                // Up to 9 digits always fits an int: skip the conversion.
                if let NumberScan::Ok(text) = scan_number(self.rest()) {
                    let magnitude = text.strip_prefix('-').unwrap_or(text);
                    if magnitude.len() <= 9 && magnitude.bytes().all(|b| b.is_ascii_digit()) {
                        self.pos += text.len();
                        return Ok(true);
                    }
                }
                self.element(scalar)?;
                Ok(true)
            }
            _ => {
                self.element(scalar)?;
                Ok(true)
            }
        }
    }

    fn check_real_tuple(&mut self, n: usize) -> PResult<bool> {
        let start = self.pos;
        if !self.eat("(") {
            return self.error(start, "tuple dimensions error: expected a tuple");
        }
        self.multiline_pad()?;
        for i in 0..n {
            if i > 0 && !self.list_separator()? {
                self.pos = start;
                return self
                    .scalar_value(Scalar::Vector(Number::Real(Precision::Double), n), 0)
                    .map(|_| true);
            }
            if !self.skip_real_number()? {
                self.pos = start;
                return self
                    .scalar_value(Scalar::Vector(Number::Real(Precision::Double), n), 0)
                    .map(|_| true);
            }
        }
        let _ = self.list_separator()?;
        self.multiline_pad()?;
        if !self.eat(")") {
            self.pos = start;
            return self
                .scalar_value(Scalar::Vector(Number::Real(Precision::Double), n), 0)
                .map(|_| true);
        }
        Ok(true)
    }

    /// A scalar value of a (non-array) type at tuple nesting `depth`.
    fn scalar_value(&mut self, scalar: Scalar, depth: usize) -> PResult<Value> {
        let start = self.pos;
        let dims = scalar.dimensions();
        if self.at("(") {
            if depth == 0
                && let Some(value) = self.plain_real_tuple(scalar)
            {
                return Ok(value);
            }
            if dims.len() <= depth {
                return self.error(start, "tuple nesting too deep for this type");
            }
            let numbers = self.tuple(scalar, depth)?;
            if depth > 0 {
                return Ok(Value::Array(numbers.into()));
            }
            return assemble(scalar, numbers).map_or_else(|| self.bad_value(start), Ok);
        }
        if depth < dims.len() {
            return self.error(start, "tuple dimensions error: expected a tuple");
        }
        if let Scalar::Number(number) = scalar
            && let Some(value) = self.number_literal(number)
        {
            return value;
        }
        self.scalar_atom(scalar, start)
    }

    /// The number literal here as a `number` (what `atom` reads first, converted without
    /// its other forms); None, with nothing read, where no literal starts.
    #[inline(always)]
    fn number_literal(&mut self, number: Number) -> Option<PResult<Value>> {
        let start = self.pos;
        let (literal, len) = number_at(self.rest())?;
        Some(match number_from_literal(number, literal) {
            Some(value) => Ok(self.after_numbers(value, start + len)),
            None => self.bad_value(start),
        })
    }

    /// A default of type `ty` written in the form its type's own parser reads first (a
    /// number literal for a number, a plain real tuple or matrix, a quoted token, string
    /// or asset, an `@` asset): what
    /// [`Self::typed_value`] gives for it, without its tries of every other form. None,
    /// with nothing read, for anything else: an array, a path, a value block, another
    /// shape, or a value read without its type (`untyped_samples_pending`).
    #[inline(always)]
    pub(crate) fn common_default(&mut self, ty: ValueType) -> Option<PResult<Value>> {
        if ty.is_array || self.untyped_samples_pending {
            return None;
        }
        match ty.scalar {
            // No literal starts with `<`, `[`, `(` or a keyword's capital.
            Scalar::Number(number) => self.number_literal(number),
            Scalar::Vector(..) | Scalar::Quat(_) | Scalar::Matrix(_) if self.at("(") => {
                self.plain_real_tuple(ty.scalar).map(Ok)
            }
            // No number or identifier starts with a quote or `@`.
            Scalar::Token | Scalar::String | Scalar::Asset => self.quoted_default(ty.scalar),
            _ => None,
        }
    }

    /// A token, string or asset default written quoted or as `@path@`, read as
    /// [`Self::scalar_atom`] reads it; None, with nothing read, for any other form.
    #[inline(always)]
    fn quoted_default(&mut self, scalar: Scalar) -> Option<PResult<Value>> {
        let start = self.pos;
        let atom = match self.src.as_bytes().get(start)? {
            b'"' | b'\'' => self.string_text().transpose()?.map(Atom::String),
            b'@' if scalar == Scalar::Asset => self
                .asset_ref()
                .transpose()?
                .map(|path| Atom::Asset(Cow::Owned(path))),
            _ => return None,
        };
        Some(atom.and_then(|atom| self.text_value(scalar, atom, start)))
    }

    /// A scalar written as one atom (a number, identifier, string or asset path), read by
    /// the general path: [`Self::scalar_value`] reads a number first without it.
    fn scalar_atom(&mut self, scalar: Scalar, start: usize) -> PResult<Value> {
        let Some(atom) = self.atom()? else {
            return self.expected("a value");
        };
        let number = match scalar {
            Scalar::Number(n) | Scalar::Vector(n, _) => n,
            Scalar::Quat(p) => Number::Real(p),
            Scalar::Matrix(_) => Number::Real(Precision::Double),
            _ => return self.text_value(scalar, atom, start),
        };
        convert_number(number, &atom).map_or_else(|| self.bad_value(start), Ok)
    }

    /// The value of a non-number `scalar` written as `atom` (from `start`).
    fn text_value(&mut self, scalar: Scalar, atom: Atom, start: usize) -> PResult<Value> {
        if let (Scalar::Asset, Atom::String(text)) = (scalar, &atom) {
            check_asset_path(text, true).or_else(|m| self.error(start, m))?;
        }
        convert_text(scalar, atom, &mut self.names)
            .ok_or(())
            .or_else(|_| self.bad_value(start))
    }

    /// A real vector or quaternion in the common shape (`(1, 2.5, 3)`), converted
    /// straight into its numbers without the general path's per-number values; None
    /// (nothing read) for any other type or shape. Each number is read as f64 and rounded
    /// to the type's width (half, float, double), as the general path stores it.
    fn plain_real_tuple(&mut self, scalar: Scalar) -> Option<Value> {
        let bytes = self.src.as_bytes();
        let (precision, arity) = match scalar {
            Scalar::Vector(Number::Real(precision), arity) => (precision, arity),
            Scalar::Quat(precision) => (precision, 4),
            Scalar::Matrix(_) => {
                // Rows of doubles, as the general path stores a matrix's entries.
                let n = scalar.dimensions()[0];
                let (numbers, end) = numeric_array::real_matrix(bytes, self.pos, n)?;
                let entries: [f64; 16] = Self::reals(&numbers[..n * n], Precision::Double);
                let value = Value::matrix(&entries[..n * n])?;
                return Some(self.after_numbers(value, end));
            }
            _ => return None,
        };
        let (numbers, end) = numeric_array::real_tuple(bytes, self.pos, arity)?;
        let value = Self::real_vector(&numbers[..arity], precision)?;
        Some(self.after_numbers(value, end))
    }

    /// The vector (or quaternion) of these numbers, each rounded to `precision`; None for
    /// more than 4 or fewer than 2.
    #[inline(always)]
    fn real_vector(numbers: &[NumberLiteral], precision: Precision) -> Option<Value> {
        if numbers.len() > 4 {
            return None;
        }
        // On the stack: a half or float vector is then held in place without an allocation.
        let reals: [f64; 4] = Self::reals(numbers, precision);
        Value::vector(&reals[..numbers.len()], precision)
    }

    /// These number literals, each read as f64 and rounded to `precision`, as the general
    /// path converts a real.
    #[inline(always)]
    fn reals<const N: usize>(numbers: &[NumberLiteral], precision: Precision) -> [f64; N] {
        let mut reals = [0.0; N];
        for (real, &number) in reals.iter_mut().zip(numbers) {
            *real = precision.round(literal_f64(number));
        }
        reals
    }

    /// `value`, read up to `end` by a fast path.
    #[inline(always)]
    fn after_numbers(&mut self, value: Value, end: usize) -> Value {
        self.pos = end;
        // Numbers were read: as after any atom, usd-core's value reader is sound again.
        self.untyped_samples_pending = false;
        value
    }

    fn bad_value<T>(&self, start: usize) -> PResult<T> {
        self.error(start, "failed to parse the value for this type")
    }

    /// `( item, ... )` with exactly the tuple dimension at `depth`.
    ///
    /// As in usd-core, only the sub-tuples of an outer level (a matrix's rows) are counted:
    /// a number among them is kept in the value list without counting, so
    /// `(1, (2, 3), (4, 5))` is a matrix2d (of the first four numbers, see [`assemble`]).
    fn tuple(&mut self, scalar: Scalar, depth: usize) -> PResult<Vec<Value>> {
        let start = self.pos;
        self.pos += 1;
        let dims = scalar.dimensions();
        let want = dims[depth];
        let innermost = depth + 1 == dims.len();
        let mut items = Vec::with_capacity(want);
        let mut counted = 0;
        self.list_of(")", "tuple item", |c| {
            if c.at(")") {
                return Ok(false);
            }
            if innermost || c.at("(") {
                items.push(c.scalar_value(scalar, depth + 1)?);
                counted += 1;
            } else {
                items.push(c.scalar_value(scalar, dims.len())?);
            }
            Ok(true)
        })?;
        if counted != want {
            return self.error(start, "tuple dimensions error for this type");
        }
        Ok(items)
    }

    /// An untyped value (for unregistered metadata): checked against the grammar only.
    pub(crate) fn untyped_value(&mut self) -> PResult<Option<Value>> {
        let value = self.untyped_item(true)?;
        if matches!(value, Some(ref v) if !matches!(v, Value::Path(_))) {
            // Any value but a path repairs usd-core's value reader (`[]` has no atom).
            self.untyped_samples_pending = false;
        }
        Ok(value)
    }

    /// An untyped value; `[]` (the empty-list form) is allowed only at the top level.
    fn untyped_item(&mut self, top_level: bool) -> PResult<Option<Value>> {
        if let Some(atom) = self.atom()? {
            return Ok(Some(untyped_atom(atom, &mut self.names)));
        }
        if self.at("(") {
            let start = self.pos;
            self.pos += 1;
            self.enter(Nesting::Tuple)?;
            let mut items = Vec::new();
            self.list_of(")", "tuple item", |c| {
                if c.at("(") || c.peek().is_some_and(|b| b != b')') {
                    match c.untyped_tuple_item()? {
                        Some(v) => {
                            items.push(v);
                            Ok(true)
                        }
                        None => Ok(false),
                    }
                } else {
                    Ok(false)
                }
            })?;
            if items.is_empty() {
                return self.error(start, "expected a value in the tuple");
            }
            self.leave(Nesting::Tuple);
            return Ok(Some(Value::Array(self.names.array(items))));
        }
        if self.at("[") {
            let start = self.pos;
            if top_level && self.empty_list()? {
                return Ok(Some(Value::Array(self.names.array(Vec::new()))));
            }
            self.pos = start + 1;
            self.enter(Nesting::List)?;
            let mut items = Vec::new();
            self.list_of("]", "value", |c| match c.untyped_item(false)? {
                Some(Value::Path(_)) => c.expected("a list item"),
                Some(v) => {
                    items.push(v);
                    Ok(true)
                }
                None => Ok(false),
            })?;
            if items.is_empty() {
                return self.error(start, "expected a value in the list");
            }
            self.leave(Nesting::List);
            return Ok(Some(Value::Array(self.names.array(items))));
        }
        if self.at("<") {
            let path = self.path_ref()?;
            return Ok(Some(Value::Path(path.into())));
        }
        Ok(None)
    }

    fn untyped_tuple_item(&mut self) -> PResult<Option<Value>> {
        if self.at("[") || self.at("<") {
            return Ok(None);
        }
        self.untyped_item(false)
    }

    /// `<path>`: the path text, checked against the SdfPath grammar.
    pub(crate) fn path_ref(&mut self) -> PResult<String> {
        self.path_ref_text().map(|(path, _)| path.to_string())
    }

    /// [`Self::path_ref`] as the text inside the `<...>`, which is what a path reads as,
    /// and whether it is a plain absolute prim path (as a whole, [`super::path::plain_prim_path_len`]).
    pub(crate) fn path_ref_text(&mut self) -> PResult<(&'a str, bool)> {
        let start = self.pos;
        if !self.eat("<") {
            return self.expected("'<'");
        }
        if self.eat(">") {
            return Ok(("", false));
        }
        // A plain absolute prim path (nearly every target) is valid as it is: no grammar.
        let rest = self.rest();
        if let Some(n) = super::path::plain_prim_path_len(rest.as_bytes())
            && rest.as_bytes().get(n) == Some(&b'>')
        {
            self.pos += n + 1;
            return Ok((&rest[..n], true));
        }
        // Each bracket level recurses (in usd-core too): as many as fit on both stacks.
        let levels = self.levels_that_fit(Nesting::PathBracket);
        let rest = self.rest();
        match super::path::path_prefix(rest, levels) {
            // Not plain: the fast path above takes every plain path before a `>`.
            Ok(n) if rest[n..].starts_with('>') => {
                self.pos += n + 1;
                Ok((&rest[..n], false))
            }
            Err(PathError::TooDeep(at)) => self.too_deep(self.pos + at, levels + 1),
            _ => self.error(start, "expected a valid path and '>'"),
        }
    }
}

fn untyped_atom(atom: Atom, names: &mut NameTable) -> Value {
    match atom {
        Atom::Number(NumberLiteral::Unsigned(v)) => Value::UInt(v),
        Atom::Number(NumberLiteral::Signed(v)) => Value::Int(v),
        Atom::Number(NumberLiteral::Real(v)) => Value::Real(v, Precision::Double),
        Atom::Identifier(s) => Value::Token(names.name(&s)),
        Atom::String(s) => Value::String(s.into_owned().into()),
        Atom::Asset(s) => Value::Asset(names.name(&s)),
    }
}

/// Builds a vector, quaternion or matrix from its converted numbers, in the order they
/// were written; numbers past the type's size (uncounted ones among a matrix's rows push
/// the rest back) are dropped, as usd-core does.
fn assemble(scalar: Scalar, numbers: Vec<Value>) -> Option<Value> {
    let size = scalar.dimensions().iter().product();
    let mut flat: Vec<f64> = Vec::with_capacity(size);
    for number in &numbers {
        match number {
            Value::Array(row) => flat.extend(row.iter().filter_map(Value::as_f64)),
            other => flat.extend(other.as_f64()),
        }
    }
    flat.truncate(size);
    match scalar {
        Scalar::Vector(Number::Real(p), _) | Scalar::Quat(p) => Value::vector(flat, p),
        Scalar::Vector(_, _) => Value::vector(flat, Precision::Double),
        Scalar::Matrix(_) => Value::matrix(flat),
        _ => Some(Value::Array(numbers.into())),
    }
}

/// Sdf_BoolFromString: case-insensitive true/false/yes/no/1/0.
fn bool_from_str(s: &str) -> Option<bool> {
    match s.to_ascii_lowercase().as_str() {
        "true" | "yes" | "1" => Some(true),
        "false" | "no" | "0" => Some(false),
        _ => None,
    }
}

fn special_real(s: &str) -> Option<f64> {
    match s {
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        "nan" => Some(f64::NAN),
        _ => None,
    }
}

/// Integral conversion: range-checked; reals are truncated toward zero.
///
/// A real converts when `min - 1 < v < max + 1` with both bounds computed in f64, which is
/// the range check usd-core applies (boost's numeric_cast). For 64-bit targets the bounds
/// round to ±2^63 (or 2^64), so `-9223372036854775808.0` itself is out of range; so are
/// integer literals too large for 64 bits, which usd-core also reads as doubles.
fn integral(atom: &Atom, min: i128, max: i128) -> Option<i128> {
    let v = match *atom {
        Atom::Number(NumberLiteral::Unsigned(v)) => v as i128,
        Atom::Number(NumberLiteral::Signed(v)) => v as i128,
        Atom::Number(NumberLiteral::Real(v)) => {
            let (low, high) = (min as f64 - 1.0, max as f64 + 1.0);
            if !(v > low && v < high) {
                return None;
            }
            v.trunc() as i128
        }
        _ => return None,
    };
    (min..=max).contains(&v).then_some(v)
}

fn convert_number(number: Number, atom: &Atom) -> Option<Value> {
    Some(match number {
        Number::Bool => Value::Bool(match atom {
            Atom::Number(NumberLiteral::Unsigned(v)) => *v != 0,
            Atom::Number(NumberLiteral::Signed(v)) => *v != 0,
            Atom::Number(NumberLiteral::Real(v)) => *v != 0.0,
            Atom::Identifier(s) | Atom::String(s) => bool_from_str(s)?,
            Atom::Asset(_) => return None,
        }),
        Number::UChar => Value::Int(integral(atom, 0, u8::MAX as i128)? as i64),
        Number::Int => Value::Int(integral(atom, i32::MIN as i128, i32::MAX as i128)? as i64),
        Number::Int64 => Value::Int(integral(atom, i64::MIN as i128, i64::MAX as i128)? as i64),
        Number::UInt => Value::UInt(integral(atom, 0, u32::MAX as i128)? as u64),
        Number::UInt64 => Value::UInt(integral(atom, 0, u64::MAX as i128)? as u64),
        Number::Real(p) => Value::Real(p.round(real(atom)?), p),
        Number::TimeCode => Value::TimeCode(real(atom)?),
    })
}

/// What [`convert_number`] makes of a number literal, without its atom for a real.
#[inline(always)]
fn number_from_literal(number: Number, literal: NumberLiteral) -> Option<Value> {
    match number {
        Number::Real(precision) => Some(Value::Real(
            precision.round(literal_f64(literal)),
            precision,
        )),
        _ => convert_number(number, &Atom::Number(literal)),
    }
}

/// A number literal as a real: integers are converted to the nearest f64.
#[inline(always)]
fn literal_f64(number: NumberLiteral) -> f64 {
    match number {
        NumberLiteral::Unsigned(v) => v as f64,
        NumberLiteral::Signed(v) => v as f64,
        NumberLiteral::Real(v) => v,
    }
}

fn real(atom: &Atom) -> Option<f64> {
    match atom {
        Atom::Number(number) => Some(literal_f64(*number)),
        Atom::Identifier(s) | Atom::String(s) => special_real(s),
        Atom::Asset(_) => None,
    }
}

fn convert_text(scalar: Scalar, atom: Atom, names: &mut NameTable) -> Option<Value> {
    match (scalar, atom) {
        (Scalar::String, Atom::String(s)) => Some(Value::String(s.into_owned().into())),
        // A TfToken is made from the string as a C string: a NUL ends it.
        (Scalar::Token, Atom::String(s)) => Some(Value::Token(
            names.name(s.split_once('\0').map_or(&*s, |(before, _)| before)),
        )),
        (Scalar::Asset, Atom::String(s) | Atom::Asset(s)) => Some(Value::Asset(names.name(&s))),
        (Scalar::PathExpression, Atom::String(s)) => {
            Some(Value::PathExpression(s.into_owned().into()))
        }
        _ => None,
    }
}

/// Parses a value text on its own (a deferred array, or a literal a rule wants typed).
pub fn parse_value_text(text: &str, ty: ValueType) -> PResult<Value> {
    let mut cursor = Cursor::new(text);
    match cursor.typed_value(ty, true)? {
        Some(v) => Ok(v),
        None => cursor.expected("a value"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::usda::types::value_type;

    fn parse(ty: &str, text: &str) -> PResult<Value> {
        parse_value_text(text, value_type(ty).unwrap())
    }

    /// A default that its type's own parser reads ([`Cursor::common_default`]) is what the
    /// general path ([`Cursor::typed_value`]) reads from the same text, with the same end
    /// or error; any other text it leaves unread, and so does a value read untyped.
    #[test]
    fn common_defaults_read_as_the_general_path() {
        let types = [
            "bool",
            "uchar",
            "int",
            "uint",
            "int64",
            "uint64",
            "half",
            "float",
            "double",
            "timecode",
            "token",
            "asset",
            "string",
            "float2",
            "half3",
            "color3f",
            "double3",
            "int3",
            "float4",
            "quatf",
            "quath",
            "quatd",
            "matrix2d",
            "matrix3d",
            "matrix4d",
            "opaque",
            "float[]",
            "double3[]",
        ];
        let values = [
            "0",
            "1",
            "-1",
            "255",
            "256",
            "-0",
            "1.5",
            "-2.25",
            "3.5e38",
            "1e-3",
            ".5",
            "5.",
            "inf",
            "-inf",
            "nan",
            "70000",
            "4294967296",
            "99999999999999999999",
            "None",
            "</a>",
            "[1]",
            "\"x\"",
            "'y'",
            "\"\"\"t\nu\"\"\"",
            "\"a\\0b\\n\"",
            "\"a\u{0}b\"",
            "\"a\nb\"",
            "\"open",
            "\"a@b\"",
            "\"@a@\"",
            "@a@",
            "@@@a@b@@@",
            "@a",
            "@a\nb@",
            "foo",
            "true",
            "(1, 2)",
            "(1, 2, 3)",
            "(1,2,3)",
            "( 1, 2, 3 )",
            "(1, 2, 3, 4)",
            "(0.5, -1, 2.5e3, 7)",
            "(1e400, -0, .5, 5.)",
            "((1, 0), (0, 1))",
            "((1,0,0),(0,1,0),(0,0,1))",
            "((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (5, 6, 7, 1))",
            "(1, (2, 3))",
        ];
        let mut taken = 0;
        for type_name in types {
            let ty = value_type(type_name).unwrap();
            for value in values {
                let text = format!("{value} (doc = \"\")\n");
                let mut general = Cursor::new(&text);
                let expected = general.typed_value(ty, false).map(|v| (v, general.pos));
                let mut common = Cursor::new(&text);
                match common.common_default(ty) {
                    Some(read) => {
                        taken += 1;
                        let read = read.map(|v| (Some(v), common.pos));
                        // Debug text: NaN is equal to itself there.
                        assert_eq!(
                            format!("{read:?}"),
                            format!("{expected:?}"),
                            "{type_name} {value}"
                        );
                    }
                    None => assert_eq!(common.pos, 0, "{type_name} {value}"),
                }
                let mut untyped = Cursor::new(&text);
                untyped.untyped_samples_pending = true;
                assert!(untyped.common_default(ty).is_none());
            }
        }
        assert!(taken > 200, "{taken}");
    }

    #[test]
    fn conversions_follow_usd_core() {
        assert_eq!(
            parse("float", "3.5e38").unwrap(),
            Value::Real(f64::INFINITY, Precision::Float)
        );
        assert_eq!(parse("int", "1.5").unwrap(), Value::Int(1));
        assert!(parse("uint", "-1").is_err());
        assert!(parse("uchar", "256").is_err());
        assert_eq!(parse("bool", "yes").unwrap(), Value::Bool(true));
        assert!(parse("token", "foo").is_err());
        assert_eq!(
            parse("asset", "\"a.usd\"").unwrap(),
            Value::Asset("a.usd".into())
        );
        assert!(parse("float3", "(1, 2)").is_err());
        assert!(parse("double", "(1)").is_err());
        assert_eq!(
            parse("matrix2d", "((1, 2), (3, 4))").unwrap(),
            Value::matrix(vec![1.0, 2.0, 3.0, 4.0]).unwrap()
        );
        assert!(parse("int[]", "[1, 2, [3, 4]]").is_err());
        assert!(parse("int", "[1]").is_err());
        assert!(parse("int[]", "1").is_err());
        assert_eq!(
            parse("half", "0.1").unwrap(),
            Value::Real(0.0999755859375, Precision::Half)
        );
    }

    /// A fast path's reading of `text` as `ty` against the general path's (a comment after
    /// the first `(` sends the text down the general path): the same value, or both fail.
    fn assert_fast_path_matches_general(ty: &str, text: &str) {
        let fast = parse(ty, text).map(|v| format!("{v:?}"));
        let general_text = text.replacen('(', "(/**/", 1);
        let general = parse(ty, &general_text).map(|v| format!("{v:?}"));
        match (&fast, &general) {
            (Ok(a), Ok(b)) => assert_eq!(a, b, "{ty} {text}"),
            (Err(_), Err(_)) => {}
            _ => panic!("{ty} {text}: fast {fast:?}, general {general:?}"),
        }
    }

    /// The real-tuple fast path against the general path on the same numbers: a comment
    /// after `(` is padding to the grammar, and sends the text down the general path.
    #[test]
    fn plain_real_tuples_match_the_general_path() {
        for (ty, text) in [
            ("float3", "(1, 2, 3)"),
            ("float3", "( 0.1 , -2.5e3 ,\n 3e39 , )"),
            ("half3", "(0.1, 65519, 65520)"),
            ("half3", "(1e-8, -0, 6.1e-5)"),
            ("double3", "(1e400, -1e400, 1e-400)"),
            (
                "double3",
                "(18446744073709551616, -9223372036854775809, -0)",
            ),
            ("color3f", "(inf, -inf, nan)"),
            ("float2", "(.5, 5.)"),
            ("double4", "(1, 2, 3, 4)"),
            ("quatf", "(1, 0, 0, 0)"),
            ("quath", "(0.7071, 0, 0.7071, 0)"),
            ("float3", "(1, 2)"),
            ("float3", "(1, 2, 3, 4)"),
            ("float3", "(1, 2, -nan)"),
            ("float3", "(1, 2, +3)"),
            ("float3", "(1 2 3)"),
            // Converted as scanned: the one-pass forms and the literals it leaves to the
            // general conversion (long mantissas, long exponents), and what may follow.
            ("double3", "(1e5, -2.5E-3, 7e+22)"),
            (
                "double3",
                "(0.30000001192092896, 9007199254740993, 1e00005)",
            ),
            ("double3", "(1.5.3, 2, 3)"),
            ("double3", "(1e5x, 2, 3)"),
            ("double3", "(1e, 2, 3)"),
            ("double3", "(-, 2, 3)"),
            ("float3", "(-.5, 5.e1, 00012)"),
        ] {
            assert_fast_path_matches_general(ty, text);
        }
        let mut cursor = Cursor::new("(1, 2, 3) rest");
        let ty = value_type("float3").unwrap();
        assert_eq!(
            cursor.typed_value(ty, true).unwrap(),
            Value::vector(vec![1.0, 2.0, 3.0], Precision::Float)
        );
        assert_eq!(cursor.rest(), " rest");
    }

    /// The matrix fast path against the general path on the same numbers (a comment after
    /// the first `(` sends the text down the general path): the same value, or both fail.
    #[test]
    fn plain_real_matrices_match_the_general_path() {
        for (ty, text) in [
            ("matrix2d", "((1, 2), (3, 4))"),
            ("matrix2d", "( (1,2) ,\n (3, 4,) , )"),
            ("matrix2d", "((1e400, -1e400), (nan, -0))"),
            (
                "matrix2d",
                "((18446744073709551616, -9223372036854775809), (.5, 5.))",
            ),
            (
                "matrix2d",
                "((4.9e-324, 2.2250738585072011e-308), (1e-400, 123456789012345678901234567890))",
            ),
            ("matrix3d", "((1, 0, 0), (0, 1, 0), (0, 0, 1))"),
            (
                "matrix4d",
                "((0.8547275, 0, 0.519077, 0), (0, 1, 0, 0), (-0.519077, 0, 0.8547275, 0), (196.7136, 424.9539, -494.5547, 1))",
            ),
            (
                "frame4d",
                "((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))",
            ),
            ("matrix2d", "((1, 2), (3, 4), (5, 6))"),
            ("matrix2d", "((1, 2))"),
            ("matrix2d", "((1, 2, 3), (3, 4))"),
            ("matrix2d", "((1), (3, 4))"),
            ("matrix2d", "(1, (2, 3), (4, 5))"),
            ("matrix2d", "((1, 2), 7, (3, 4))"),
            ("matrix2d", "((1, 2), (3, -nan))"),
            ("matrix2d", "((1, 2), (3, +4))"),
            ("matrix2d", "((1, 2), (3, 1e))"),
            ("matrix2d", "((1, 2) (3, 4))"),
            ("matrix2d", "((1, 2), ((3, 4)))"),
            ("matrix2d", "((1, 2), (3, 4)"),
            ("matrix2d", "((1e5, 0.30000001192092896), (1e00005, -7E-3))"),
        ] {
            assert_fast_path_matches_general(ty, text);
        }
        let mut cursor = Cursor::new("((1, 2), (3, 4)) rest");
        let ty = value_type("matrix2d").unwrap();
        assert_eq!(
            cursor.typed_value(ty, true).unwrap(),
            Value::matrix([1.0, 2.0, 3.0, 4.0])
        );
        assert_eq!(cursor.rest(), " rest");
    }

    /// A scalar number read by `scalar_value`'s number path against the general atom path:
    /// the same value and end, or the same error at the same offset, for every number type
    /// on literals at the edges of each conversion.
    #[test]
    fn scalar_numbers_match_the_general_path() {
        let many_digits = format!("{}.{}e-300", "7".repeat(400), "3".repeat(400));
        let mut literals = vec![
            "0",
            "-0",
            "1",
            "-1",
            "255",
            "256",
            "-128",
            "2147483647",
            "2147483648",
            "-2147483648",
            "-2147483649",
            "4294967295",
            "4294967296",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "18446744073709551615",
            "18446744073709551616",
            "0.5",
            ".5",
            "5.",
            "-.5",
            "1.e5",
            "1e5",
            "1E+5",
            "1e-5",
            "2.5e-3",
            "3.4028234663852886e38",
            "3.4028235677973366e38",
            "3.5e38",
            "-3.5e38",
            "1e39",
            "1.401298464324817e-45",
            "7e-46",
            "1e-46",
            "4.9e-324",
            "2.4703282292062328e-324",
            "1e-400",
            "1e400",
            "-1e400",
            "2.2250738585072011e-308",
            "65504",
            "65519",
            "65520",
            "6.1e-5",
            "5.96e-8",
            "0.1",
            "0.3",
            "9007199254740993",
            "123456789012345678901234567890",
            "inf",
            "-inf",
            "nan",
            "-nan",
            "infinity",
            "nanx",
            "Inf",
            "1e",
            "1e+",
            ".",
            "-",
            "-.",
            "+1",
            "1.5abc",
            "1,",
            "true",
            "no",
            "\"inf\"",
            "\"yes\"",
            "\"1\"",
            "@a@",
            "yes",
            "0x10",
            "00012",
            "-00.00e-00",
        ];
        literals.push(&many_digits);
        for ty in [
            "bool", "uchar", "int", "uint", "int64", "uint64", "half", "float", "double",
            "timecode",
        ] {
            let Scalar::Number(_) = value_type(ty).unwrap().scalar else {
                panic!("{ty} is not a number type");
            };
            let scalar = value_type(ty).unwrap().scalar;
            for literal in &literals {
                let text = format!("{literal} rest");
                // Set, so that clearing it after a number is compared too.
                let mut fast = Cursor::new(&text);
                fast.untyped_samples_pending = true;
                let fast_value = fast.scalar_value(scalar, 0);
                let mut general = Cursor::new(&text);
                general.untyped_samples_pending = true;
                let general_value = general.scalar_atom(scalar, 0);
                let show = |r: &PResult<Value>| match r {
                    Ok(v) => format!("{v:?}"),
                    Err(e) => format!("error at {}: {}", e.offset, e.message),
                };
                assert_eq!(show(&fast_value), show(&general_value), "{ty} {literal}");
                if fast_value.is_ok() {
                    assert_eq!(fast.pos, general.pos, "{ty} {literal}");
                    assert_eq!(
                        fast.untyped_samples_pending, general.untyped_samples_pending,
                        "{ty} {literal}"
                    );
                }
            }
        }
    }

    /// The quoted-list fast path against the general path on the same text: the same
    /// value and end, or the same error; at the nesting limit, the general path's error.
    #[test]
    fn quoted_lists_match_the_general_path() {
        let texts = [
            r#"["a", "b"] rest"#,
            r#"['a', "b" , ]"#,
            "[ \"a\" ,\n  'b' # note\n , \"\" ]",
            "[\"\"\"x\ny\"\"\", '''z''']",
            r#"["a\"b", 'c\'d', "e\\f", "g\nh"]"#,
            "[\"a\0b\"]",
            "[\"é\", '\\u00e9']",
            "[\n]",
            "[ /* c */ ]",
            "[,]",
            r#"["a",,]"#,
            r#"["a" "b"]"#,
            "[a]",
            r#"["a", b]"#,
            r#"["a", 1]"#,
            r#"["a", ["b"]]"#,
            r#"[["a"], ["b"]]"#,
            r#"[("a")]"#,
            r#"["a", <b>]"#,
            r#"["a"#,
            "[\"a\nb\"]",
            r#"["a", @b@]"#,
        ];
        for ty in ["token[]", "string[]"] {
            let ty = value_type(ty).unwrap();
            for text in texts {
                for limited in [false, true] {
                    let cursor = || {
                        let mut c = Cursor::new(text);
                        if limited {
                            c.depth = c.depth_limit;
                        }
                        c
                    };
                    let mut fast = cursor();
                    let fast_value = fast.typed_value(ty, true);
                    let mut general = cursor();
                    let general_value = match general.empty_list() {
                        Ok(false) => general.nested_array_value(ty.scalar, true),
                        empty => empty.map(|_| Some(Value::Array(Vec::new().into()))),
                    };
                    let context = format!("{text:?} {ty:?} limited {limited}");
                    assert_eq!(fast_value, general_value, "{context}");
                    if fast_value.is_ok() {
                        assert_eq!(fast.pos, general.pos, "{context}");
                    }
                    assert_eq!(fast.depth_limit_hit, general.depth_limit_hit, "{context}");
                }
            }
        }
    }

    /// Token arrays read one after another on one cursor (which finds the texts it read
    /// before) are what each reads as alone, and end in the same place: repeats, a `]`
    /// inside a string (twice, with other strings after it), escapes and other spacing.
    #[test]
    fn repeated_token_arrays_read_as_they_do_alone() {
        let texts = [
            r#"["a", "b"]"#,
            r#"["a", "b"]"#,
            r#"[ "a" , "b" ]"#,
            r#"["a]", "b"]"#,
            r#"["a]", "c"]"#,
            r#"["a]"]"#,
            r#"["a]"]"#,
            r#"["q\"]", "r"]"#,
            r#"["q\"]", "s"]"#,
            "[\"x\0y\"]",
            "[\"x\0y\"]",
            r#"["a", "b"]"#,
            r#"["a", 'b']"#,
            r#"["a"]"#,
        ];
        let ty = value_type("token[]").unwrap();
        let layer = texts.join("\n");
        let mut c = Cursor::new(&layer);
        for text in texts {
            let start = c.pos;
            let value = c.typed_value(ty, false).unwrap();
            let mut alone = Cursor::new(text);
            assert_eq!(value, alone.typed_value(ty, false).unwrap(), "{text}");
            assert_eq!(c.pos - start, alone.pos, "{text}");
            c.pos += 1;
        }
    }

    /// A short numeric array the reader converts from the checker's numbers is what the
    /// general path builds from the same text, with the same end; texts the checker does
    /// not accept (and element types it leaves) read as before.
    #[test]
    fn short_numeric_arrays_read_as_the_general_path() {
        let cases: &[(&str, &[&str])] = &[
            (
                "int[]",
                &[
                    "[4]",
                    "[0, 1, 2, 3]",
                    "[-2147483648, 2147483647]",
                    "[1,\n 2 ,]",
                ],
            ),
            ("int[]", &["[2147483648]", "[1.5]", "[00012, -0]"]),
            ("uint[]", &["[4294967295, 0]", "[-0]", "[-1]"]),
            ("int64[]", &["[-9223372036854775808, 9223372036854775807]"]),
            (
                "uint64[]",
                &["[18446744073709551615]", "[18446744073709551616]"],
            ),
            ("uchar[]", &["[255, 0]", "[256]"]),
            ("bool[]", &["[1, 0]"]),
            (
                "float[]",
                &["[1.5, -2.5e3, 3e39, .5, 5.]", "[inf, -inf, nan]"],
            ),
            (
                "double[]",
                &["[0.30000001192092896, 9007199254740993, 1e400]"],
            ),
            ("half[]", &["[0.1, 65519, 65520, 1e-8]"]),
            ("timecode[]", &["[1, 2.5]"]),
            (
                "point3f[]",
                &["[(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, 1)]"],
            ),
            (
                "point3f[]",
                &["[( 0.1 , -2.5e3 ,\n 3e39 , ),\n(1,2,3),]", "[(1, 2)]"],
            ),
            (
                "double3[]",
                &["[(1e400, -1e400, 1e-400), (18446744073709551616, 0, -0)]"],
            ),
            ("color3h[]", &["[(0.1, 65519, 65520)]"]),
            ("texCoord2f[]", &["[(0.5, 1), (0, 0)]"]),
            ("float4[]", &["[(1, 2, 3, 4)]"]),
            ("quatf[]", &["[(1, 0, 0, 0), (0.7071, 0, 0.7071, 0)]"]),
            ("quath[]", &["[(0.7071, 0, 0.7071, 0)]"]),
            ("int3[]", &["[(1, 2, 3)]"]),
            ("float[]", &["[1 2]", "[1, # c\n 2]", "[[1], [2]]"]),
        ];
        let mut converted = 0;
        for &(name, texts) in cases {
            let ty = value_type(name).unwrap();
            for text in texts {
                let mut reader = Cursor::new(text);
                let read = reader.typed_value(ty, false).map(|v| format!("{v:?}"));
                let general = parse_value_text(text, ty).map(|v| format!("{:?}", Some(v)));
                let context = format!("{name} {text}");
                // The cases the short path itself converts, so that it is what is compared.
                if numeric_array::check(text.as_bytes(), 0, ty.scalar).is_some()
                    && Cursor::new(text)
                        .checked_numeric_array(ty.scalar, 0)
                        .is_some()
                {
                    converted += 1;
                }
                match (&read, &general) {
                    (Ok(a), Ok(b)) => {
                        assert_eq!(a, b, "{context}");
                        assert_eq!(reader.pos, text.len(), "{context}");
                    }
                    (Err(_), Err(_)) => {}
                    _ => panic!("{context}: read {read:?}, general {general:?}"),
                }
            }
        }
        assert!(
            converted >= 20,
            "the short path converted {converted} cases"
        );
    }

    #[test]
    fn long_numeric_arrays_are_checked_not_built() {
        let text = format!("[{}]", vec!["(1.5, 2, 3e2)"; 1000].join(", "));
        let mut c = Cursor::new(&text);
        let ty = value_type("point3f[]").unwrap();
        assert_eq!(c.typed_value(ty, false).unwrap(), None);
        assert_eq!(c.pos, text.len());
        let bad = text.replace("3e2)", "x)");
        let mut c = Cursor::new(&bad);
        assert!(c.typed_value(ty, false).is_err());
        let Value::Array(items) = parse_value_text(&text, ty).unwrap() else {
            panic!("an array");
        };
        assert_eq!(items.len(), 1000);
    }
}
