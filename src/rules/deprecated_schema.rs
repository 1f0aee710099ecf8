//! deprecated-schema: a prim typed GeometryLight, or a ListAPI entry in apiSchemas.
//! UsdLux keeps both only for old files; renderers are dropping them.

use super::common::api_schema_entry_site;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "deprecated-schema",
    category: Category::Schema,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a deprecated UsdLux schema (GeometryLight, ListAPI)",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/deprecated-schema.md"),
};

/// Typed schemas UsdLux documents as deprecated, with what replaces them.
const DEPRECATED_TYPES: &[(&str, &str)] = &[(
    "GeometryLight",
    "apply MeshLightAPI (or VolumeLightAPI) to the geometry itself",
)];

/// API schemas UsdLux documents as deprecated, with what replaces them.
const DEPRECATED_API_SCHEMAS: &[(&str, &str)] = &[("ListAPI", "apply LightListAPI instead")];

pub struct DeprecatedSchema;

impl Rule for DeprecatedSchema {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for (id, prim) in ctx.stage.prims.iter().enumerate() {
            if !ctx.in_scene(id) {
                continue;
            }
            for (name, instead) in DEPRECATED_TYPES {
                if prim.type_name != *name {
                    continue;
                }
                if let Some((layer, span)) = ctx.type_site(id) {
                    out.push(
                        Diagnostic::new(META, format!("`{name}` is deprecated"), layer, span)
                            .prim(&prim.path)
                            .help(*instead),
                    );
                }
            }
            for (name, instead) in DEPRECATED_API_SCHEMAS {
                if !prim.api_schemas.iter().any(|s| s == name) {
                    continue;
                }
                if let Some((layer, span)) = api_schema_entry_site(ctx, id, name) {
                    out.push(
                        Diagnostic::new(META, format!("`{name}` is deprecated"), layer, span)
                            .prim(&prim.path)
                            .help(*instead),
                    );
                }
            }
        }
    }
}
