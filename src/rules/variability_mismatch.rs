//! variability-mismatch: a UsdLux attribute spec authored `uniform` where its schema
//! declares it varying, or varying (no `uniform`) where the schema declares it uniform
//! (`token light:materialSyncMode`). usd-core takes the variability from the prim
//! definition and ignores the authored one, so the layer says something the stage does
//! not do, and tools reading the layer directly disagree with the stage.
//!
//! Only properties a UsdLux schema declares are judged, on any prim: `light:*`, `inputs:*`,
//! the light-link collections' `includeRoot`, `poleAxis`... Properties a light inherits from
//! UsdGeom (`xformOpOrder`, `purpose`) are left to a general USD validator: authoring them
//! without `uniform` is common and harmless.

use std::collections::HashMap;

use crate::lint::{
    AuthoredPrim, Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::rules::schema_support::{Reported, first_per_site};
use crate::schema::{
    PropertyKind as SchemaPropertyKind, SchemaRegistry, Variability as SchemaVariability,
};
use crate::source::Span;
use crate::usda::model::Variability;

pub const META: &RuleMeta = &RuleMeta {
    id: "variability-mismatch",
    category: Category::Schema,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "an attribute is authored uniform where its schema is varying, or the reverse",
    needs: Needs::EachPrim,
    options: &[],
    doc: include_str!("../../rules/variability-mismatch.md"),
};

pub struct VariabilityMismatch;

/// Whether the property `name` that `schema` holds is UsdLux's own: the schema is a UsdLux
/// one and no base from another plugin declares the property (a typed schema holds its
/// inherited properties too: `RectLight` holds UsdGeom's `xformOpOrder`).
fn is_lux_property(registry: &SchemaRegistry, schema: &str, name: &str) -> bool {
    let Some(info) = registry.schema(schema) else {
        return false;
    };
    info.is_lux()
        && !info.bases.iter().any(|base| {
            registry.schema(base).is_some_and(|b| !b.is_lux())
                && registry
                    .schema_definition(base)
                    .is_some_and(|d| d.property(name).is_some())
        })
}

impl Rule for VariabilityMismatch {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_prims(&self, ctx: &Context, prims: &[AuthoredPrim], out: &mut Vec<Diagnostic>) {
        let mut reported = Reported::default();
        // Asked only once a spec disagrees: most properties never need the answer.
        let mut lux_owned: HashMap<(&str, &str), bool> = HashMap::new();
        for authored in prims {
            let prim = authored.prim;
            for (name, specs, def) in authored.properties() {
                let Some(def) = def.filter(|def| def.kind() == SchemaPropertyKind::Attribute)
                else {
                    continue;
                };
                let schema = def.schema();
                let schema_uniform = def.variability() == SchemaVariability::Uniform;
                for &(opinion, spec) in specs.iter() {
                    let authored_uniform = spec.variability() == Variability::Uniform;
                    if authored_uniform == schema_uniform {
                        continue;
                    }
                    let (Some(type_name), Some(type_span)) = (spec.type_name(), spec.type_span())
                    else {
                        continue;
                    };
                    if !*lux_owned
                        .entry((schema, name))
                        .or_insert_with(|| is_lux_property(ctx.registry, schema, name))
                    {
                        continue;
                    }
                    // `uniform` sits before the type: the span from the statement's start
                    // through the type covers it; a missing one belongs before the type.
                    let span = if authored_uniform {
                        Span::new(spec.span.start as usize, type_span.end as usize)
                    } else {
                        type_span
                    };
                    let layer = prim.opinions[opinion].layer;
                    if !reported.first(layer, span) {
                        continue;
                    }
                    let (message, help) = if schema_uniform {
                        (
                            format!(
                                "`{name}` is authored varying, but {schema} declares it uniform"
                            ),
                            format!(
                                "write `uniform {} {name}`: usd-core treats it as uniform whatever the layer says",
                                type_name
                            ),
                        )
                    } else {
                        (
                            format!(
                                "`{name}` is authored uniform, but {schema} declares it varying"
                            ),
                            format!(
                                "drop `uniform`: usd-core treats `{name}` as varying whatever the layer says"
                            ),
                        )
                    };
                    out.push(
                        Diagnostic::new(META, message, layer, span)
                            .prim(&prim.path)
                            .property(name)
                            .help(help),
                    );
                }
            }
        }
    }

    fn merge_chunks(&self, chunks: &mut [Vec<Diagnostic>]) {
        first_per_site(chunks);
    }
}
