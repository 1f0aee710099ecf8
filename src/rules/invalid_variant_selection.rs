//! invalid-variant-selection: a variant selection naming a variant the variant set does
//! not define. The prim silently composes without any variant of that set.

use crate::compose::CompositionErrorKind;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::usda::model::FieldValue;

pub const META: &RuleMeta = &RuleMeta {
    id: "invalid-variant-selection",
    category: Category::Composition,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a variant selection names a variant that does not exist",
    needs: Needs::File,
    options: &[],
    doc: include_str!("../../rules/invalid-variant-selection.md"),
};

pub struct InvalidVariantSelection;

impl Rule for InvalidVariantSelection {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for error in &ctx.stage.errors {
            let CompositionErrorKind::InvalidVariantSelection { set, selection } = &error.kind
            else {
                continue;
            };
            let Some(prim) = ctx.stage.prim(&error.prim) else {
                continue;
            };
            // Point at the strongest authored selection.
            let site = prim.opinions.iter().find_map(|o| {
                let field = o.spec.fields.get("variantSelection")?;
                match &field.value {
                    FieldValue::Map(m) if m.iter().any(|(s, _)| s == set) => {
                        Some((o.layer, field.span))
                    }
                    _ => None,
                }
            });
            let (layer, span) = site.unwrap_or((error.origin.layer, error.origin.span));
            let variants: Vec<&str> = prim
                .opinions
                .iter()
                .flat_map(|o| o.spec.variant_sets.iter().filter(|s| &s.name == set))
                .flat_map(|s| s.variants.iter().map(|v| v.name.as_str()))
                .collect();
            out.push(
                Diagnostic::new(
                    META,
                    format!("variant set `{set}` has no variant `{selection}`"),
                    layer,
                    span,
                )
                .prim(&prim.path)
                .help(format!("select one of: {}", variants.join(", "))),
            );
        }
    }
}
