//! api-not-applied: light attributes authored on a prim that lacks the API schema
//! defining them. `inputs:shaping:*` without ShapingAPI and `inputs:shadow:*` without
//! ShadowAPI on a light; LightAPI / ShapingAPI / ShadowAPI inputs on a prim that is not
//! a light at all. Renderers read a light's inputs through its schemas, so such values
//! are ignored. Shading prims (Shader, NodeGraph, Material, LightFilter) own their
//! `inputs:` namespace and are not judged.

use super::common::{Connectable, connectable, layer_text};
use crate::compose::LayerId;
use std::sync::OnceLock;

use crate::lint::{
    AuthoredPrim, Category, Context, Diagnostic, Edit, Fix, FixAvailability, Needs, Rule, RuleMeta,
    Severity,
};
use crate::schema::{PrimDefinition, SchemaRegistry};
use crate::source::Span;
use crate::usda::model::{FieldValue, ListOpKind, PrimSpec};

pub const META: &RuleMeta = &RuleMeta {
    id: "api-not-applied",
    category: Category::Schema,
    severity: Severity::Warning,
    fix: FixAvailability::Safe,
    usd_core: None,
    summary: "a light attribute authored without the API schema that defines it",
    needs: Needs::EachPrim,
    options: &[],
    doc: include_str!("../../rules/api-not-applied.md"),
};

/// The API schemas whose attributes a light can carry without them being built in.
const OPTIONAL_LIGHT_APIS: [&str; 2] = ["ShapingAPI", "ShadowAPI"];

pub struct ApiNotApplied;

/// The text edit that adds `apis` to the `apiSchemas` metadata of `spec` (a prim
/// statement in `layer`): into an existing prepend or explicit list, as a new statement
/// in an existing metadata block, or as a new block after the prim name. None when the
/// spec is not a plain prim statement (a variant's spec has no header to edit).
fn prepend_api_edit(ctx: &Context, layer: LayerId, spec: &PrimSpec, apis: &[&str]) -> Option<Edit> {
    let text = layer_text(ctx, layer);
    let header = text.get(spec.span.range())?;
    if !["def", "over", "class"]
        .iter()
        .any(|k| header.starts_with(k))
    {
        return None;
    }
    let line_start = text[..spec.span.start as usize]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let before = &text[line_start..spec.span.start as usize];
    let indent = if before.trim().is_empty() { before } else { "" };
    let inner = format!("{indent}    ");
    let entry = apis
        .iter()
        .map(|api| format!("\"{api}\""))
        .collect::<Vec<_>>()
        .join(", ");
    let insert = |at: u32, replacement: String| Edit {
        layer,
        span: Span { start: at, end: at },
        replacement,
    };
    if let Some(field) = spec.fields.get("apiSchemas") {
        let FieldValue::Tokens(op) = &field.value else {
            return None;
        };
        let kind = if op.is_explicit() {
            ListOpKind::Explicit
        } else {
            ListOpKind::Prepend
        };
        return match op.items(kind) {
            Some(edit) => {
                // The statement ends with its list's `]` (the reader gives list items
                // no spans of their own); add the entry before it.
                let statement = text.get(edit.span.range())?;
                let close = statement.rfind(']')?;
                let before = statement[..close].trim_end();
                let separator = if before.ends_with('[') {
                    ""
                } else if before.ends_with(',') {
                    " "
                } else {
                    ", "
                };
                let at = edit.span.start + before.len() as u32;
                Some(insert(at, format!("{separator}{entry}")))
            }
            None => {
                let field_line_start = text[..field.span.start as usize]
                    .rfind('\n')
                    .map_or(0, |i| i + 1);
                let field_indent = &text[field_line_start..field.span.start as usize];
                let field_indent = if field_indent.trim().is_empty() {
                    field_indent
                } else {
                    " "
                };
                Some(insert(
                    field.span.start,
                    format!("prepend apiSchemas = [{entry}]\n{field_indent}"),
                ))
            }
        };
    }
    // Metadata statements end before the first body item (body `variantSet`s also
    // record a field, which must not be mistaken for the metadata block).
    let body_start = spec
        .properties
        .iter()
        .map(|p| p.span.start)
        .chain(spec.children.iter().map(|c| c.span.start))
        .chain(spec.variant_sets.iter().map(|v| v.span.start))
        .min()
        .unwrap_or(spec.span.end);
    let last_metadata = spec
        .fields
        .entries
        .iter()
        .map(|f| f.span.end)
        .filter(|&end| end <= body_start)
        .max();
    if let Some(end) = last_metadata {
        return Some(insert(
            end,
            format!("\n{inner}prepend apiSchemas = [{entry}]"),
        ));
    }
    let after_name = spec.name_span.end as usize;
    let rest = text.get(after_name..)?;
    let gap = rest.len() - rest.trim_start().len();
    if rest.trim_start().starts_with('(') {
        // An empty metadata block.
        let open = (after_name + gap + 1) as u32;
        return Some(insert(
            open,
            format!("\n{inner}prepend apiSchemas = [{entry}]\n{indent}"),
        ));
    }
    Some(insert(
        spec.name_span.end,
        format!(" (\n{inner}prepend apiSchemas = [{entry}]\n{indent})"),
    ))
}

/// Which of the optional light APIs (or LightAPI) defines `name`.
fn defining_api<'r>(
    name: &str,
    definitions: &'r [(&'static str, PrimDefinition<'r>)],
) -> Option<&'static str> {
    definitions
        .iter()
        .find(|(_, d)| d.property(name).is_some())
        .map(|(api, _)| *api)
}

/// The definitions of the optional light APIs and of LightAPI, with their names: fixed
/// data of the embedded registry, made once per run.
fn light_api_definitions() -> &'static [(&'static str, PrimDefinition<'static>)] {
    static DEFINITIONS: OnceLock<Vec<(&'static str, PrimDefinition<'static>)>> = OnceLock::new();
    DEFINITIONS.get_or_init(|| {
        let registry = SchemaRegistry::get();
        OPTIONAL_LIGHT_APIS
            .iter()
            .chain(&["LightAPI"])
            .filter_map(|api| Some((*api, registry.schema_definition(api)?)))
            .collect()
    })
}

impl Rule for ApiNotApplied {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_prims(&self, ctx: &Context, prims: &[AuthoredPrim], out: &mut Vec<Diagnostic>) {
        let definitions = light_api_definitions();
        for authored in prims {
            let (id, prim, is_light) = (authored.id, authored.prim, authored.is_light);
            // Most prims author no inputs: asked first, it spares the rest.
            if !authored
                .properties()
                .any(|(name, ..)| name.starts_with("inputs:"))
                || !is_light && connectable(ctx, id) != Connectable::No
            {
                continue;
            }
            // (name, defining API, opinion index of its strongest spec, its name span)
            let mut missing = Vec::new();
            for (name, specs, defined) in authored.properties() {
                if defined.is_some() || !name.starts_with("inputs:") {
                    continue;
                }
                let Some(api) = defining_api(name, definitions) else {
                    continue;
                };
                let Some(&(opinion, spec)) = specs.first() else {
                    continue;
                };
                missing.push((name, api, opinion, spec.name_span()));
            }
            for &(name, api, opinion_index, name_span) in &missing {
                let opinion = &prim.opinions[opinion_index];
                let diagnostic = if is_light {
                    // One edit applies every API this prim spec lacks, so the fixes of
                    // its several diagnostics are the same edit and apply together.
                    let mut apis: Vec<&str> = Vec::new();
                    for &(_, other_api, other_opinion, _) in &missing {
                        if other_opinion == opinion_index && !apis.contains(&other_api) {
                            apis.push(other_api);
                        }
                    }
                    let fix =
                        prepend_api_edit(ctx, opinion.layer, opinion.spec, &apis).map(|edit| Fix {
                            applicability: FixAvailability::Safe,
                            message: format!(
                                "prepend {} to the prim's apiSchemas",
                                apis.join(", ")
                            ),
                            edits: vec![edit],
                        });
                    let d = Diagnostic::new(
                        META,
                        format!("`{name}` is authored but {api} is not applied"),
                        opinion.layer,
                        name_span,
                    )
                    .help(format!("apply {api}: `prepend apiSchemas = [\"{api}\"]`"));
                    match fix {
                        Some(fix) => d.fix(fix),
                        None => d,
                    }
                } else {
                    Diagnostic::new(
                        META,
                        format!("`{name}` ({api}) is authored on a prim that is not a light"),
                        opinion.layer,
                        name_span,
                    )
                    .help("make the prim a light (MeshLightAPI on a Mesh, VolumeLightAPI on a Volume), or remove the attribute")
                };
                out.push(diagnostic.prim(&prim.path).property(name));
            }
        }
    }
}
