//! unknown-api-schema: an `apiSchemas` entry usd-core drops without a word: a name no
//! schema has that looks like an applied API schema (`ShapingApi`, `UsdLuxShadowAPI`), a
//! multiple-apply schema without an instance name (`CollectionAPI`), or a single-apply one
//! with an instance name (`ShadowAPI:key`). The prim then lacks the API and all its
//! properties. Names that are nowhere near a known API schema are plugin schemas, not this
//! rule's business.

use crate::compose::{LayerId, Prim};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::rules::schema_support::{Reported, nearest};
use crate::schema::{CannotApply, split_schema_instance};
use crate::source::Span;
use crate::usda::model::{FieldValue, ListOpKind};

pub const META: &RuleMeta = &RuleMeta {
    id: "unknown-api-schema",
    category: Category::Schema,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "an apiSchemas entry usd-core drops: a misspelled API or a missing instance name",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/unknown-api-schema.md"),
};

pub struct UnknownApiSchema;

/// The strongest authored `apiSchemas` item naming `entry` (deletions do not apply it).
fn entry_site(prim: &Prim, entry: &str) -> Option<(LayerId, Span)> {
    prim.opinions.iter().find_map(|opinion| {
        let field = opinion.spec.fields.get("apiSchemas")?;
        let FieldValue::Tokens(op) = &field.value else {
            return None;
        };
        op.edits
            .iter()
            .filter(|edit| edit.kind != ListOpKind::Delete)
            .flat_map(|edit| &edit.items)
            .find(|item| item.value == entry)
            .map(|item| (opinion.layer, item.span))
    })
}

impl Rule for UnknownApiSchema {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let registry = ctx.registry;
        let mut reported = Reported::default();
        for (_, prim) in (ctx.stage.prims.iter().enumerate()).filter(|&(id, _)| ctx.in_scene(id)) {
            for entry in &prim.api_schemas {
                let (schema_name, instance) = split_schema_instance(entry);
                let with_instance = |schema: &str| match instance {
                    "" => schema.to_string(),
                    _ => format!("{schema}:{instance}"),
                };
                let (message, help) = match registry.can_apply(
                    prim.type_name,
                    &[] as &[&str],
                    entry,
                ) {
                    Err(CannotApply::UnknownSchema) => {
                        let by_class = registry
                            .schemas()
                            .find(|s| s.kind.is_applied_api() && s.tf_type == schema_name)
                            .map(|s| s.name.as_str());
                        let Some(suggestion) =
                            by_class.or_else(|| nearest(schema_name, registry.api_schema_names()))
                        else {
                            continue;
                        };
                        (
                            format!("`{schema_name}` is not an API schema"),
                            format!(
                                "did you mean `{}`? usd-core drops unknown entries, so the prim lacks the API",
                                with_instance(suggestion)
                            ),
                        )
                    }
                    Err(CannotApply::MissingInstanceName) => (
                        format!(
                            "`{schema_name}` is a multiple-apply API schema and needs an instance name"
                        ),
                        format!("write `{schema_name}:<name>`; usd-core drops the entry as it is"),
                    ),
                    Err(CannotApply::UnexpectedInstanceName) => (
                        format!(
                            "`{schema_name}` is a single-apply API schema and takes no instance name"
                        ),
                        format!("write `{schema_name}`; usd-core drops the entry as it is"),
                    ),
                    _ => continue,
                };
                let Some((layer, span)) = entry_site(prim, entry) else {
                    continue;
                };
                if !reported.first(layer, span) {
                    continue;
                }
                out.push(
                    Diagnostic::new(META, message, layer, span)
                        .prim(&prim.path)
                        .help(help),
                );
            }
        }
    }
}
