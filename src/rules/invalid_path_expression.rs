//! invalid-path-expression: a collection's `membershipExpression` whose text does not parse
//! as a path expression. A `pathExpression`-typed value that does not parse makes usd-core
//! (and luxlint's reader) reject the whole layer, which `syntax-error` reports; this rule
//! catches the text authored with another type (`string`, `token`), which reads fine but
//! usd-core ignores, and says where the text goes wrong.

use crate::facts::collection::split_collection_property;
use crate::facts::path_expression;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::usda::model::{AuthoredValue, SlotRef};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "invalid-path-expression",
    category: Category::Linking,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a membershipExpression does not parse",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/invalid-path-expression.md"),
};

pub struct InvalidPathExpression;

impl Rule for InvalidPathExpression {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let facts = ctx.collections();
        for id in facts.prims_authoring_collections() {
            let prim = ctx.prim(id);
            for name in facts.collection_properties(id) {
                if split_collection_property(name)
                    .is_none_or(|(_, base)| base != "membershipExpression")
                {
                    continue;
                }
                let Some(property) = ctx.stage.property(prim, name) else {
                    continue;
                };
                // The strongest spec is the one usd-core reads.
                let (opinion, spec) = property.specs[0];
                let (Some(type_name), Some(type_span)) = (spec.type_name(), spec.type_span())
                else {
                    continue;
                };
                let layer = prim.opinions[opinion].layer;
                let slots = spec.default().into_iter().chain(
                    spec.time_samples()
                        .into_iter()
                        .flat_map(|s| s.value.iter().map(|t| t.value.slot())),
                );
                for slot in slots {
                    let Some(text) = authored_text(slot) else {
                        continue;
                    };
                    let Err(error) = path_expression::parse(text) else {
                        continue;
                    };
                    out.push(
                        Diagnostic::new(
                            META,
                            format!(
                                "`{name}` does not parse: column {}: {}",
                                error.column, error.message
                            ),
                            layer,
                            slot.span,
                        )
                        .prim(&prim.path)
                        .property(name)
                        .label(
                            layer,
                            type_span,
                            format!("authored as `{type_name}`, so usd-core ignores it"),
                        )
                        .help("fix the expression and author it as `uniform pathExpression`"),
                    );
                }
            }
        }
    }
}

/// The text of a string or token value (pathExpression values were checked by the reader).
fn authored_text(slot: SlotRef<'_>) -> Option<&str> {
    match slot.value {
        AuthoredValue::Value(text @ (Value::String(_) | Value::Token(_))) => text.as_str(),
        _ => None,
    }
}
