//! api-on-wrong-prim-type: a UsdLux API schema applied to a prim it cannot describe:
//! MeshLightAPI on a non-Mesh, VolumeLightAPI on a non-Volume, ShapingAPI or ShadowAPI
//! on a prim that is not a light, and LightAPI applied directly to a Mesh (where
//! MeshLightAPI is meant). usd-core applies them anyway (it does not enforce
//! `canOnlyApplyTo`, and these schemas declare none); renderers ignore or misread them.

use super::common::api_schema_entry_site;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "api-on-wrong-prim-type",
    category: Category::Schema,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a light API schema applied to a prim type it does not fit",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/api-on-wrong-prim-type.md"),
};

pub struct ApiOnWrongPrimType;

/// What is wrong with `entry` applied to prim `id`, and what to do, if anything is.
fn misfit(ctx: &Context, id: usize, entry: &str) -> Option<(String, &'static str)> {
    let type_name = &ctx.prim(id).type_name;
    // The type after fallbackPrimTypes decides; the message names the authored one.
    let is_a = |base: &str| ctx.is_a(id, base);
    // Named only in a finding: every applied entry of every prim is asked about.
    let shown = || {
        if type_name.is_empty() {
            "an untyped prim".to_string()
        } else {
            format!("a `{type_name}`")
        }
    };
    match entry {
        "MeshLightAPI" if !is_a("Mesh") => Some((
            format!("MeshLightAPI is applied to {}, not a Mesh", shown()),
            "apply MeshLightAPI to the Mesh that emits, or use a UsdLux light type",
        )),
        "VolumeLightAPI" if !is_a("Volume") => Some((
            format!("VolumeLightAPI is applied to {}, not a Volume", shown()),
            "apply VolumeLightAPI to the Volume that emits, or use a UsdLux light type",
        )),
        "ShapingAPI" | "ShadowAPI" if !ctx.has_applied(id, "LightAPI") => Some((
            format!("{entry} is applied to {}, which is not a light", shown()),
            "apply it to the light it shapes, or remove it",
        )),
        "LightAPI" if is_a("Mesh") && !ctx.has_applied(id, "MeshLightAPI") => Some((
            "LightAPI is applied directly to a Mesh".to_string(),
            "apply MeshLightAPI instead: it brings LightAPI and the mesh-light defaults (materialSyncMode materialGlowTintsLight)",
        )),
        _ => None,
    }
}

impl Rule for ApiOnWrongPrimType {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for (id, prim) in ctx.stage.prims.iter().enumerate() {
            if !ctx.in_scene(id) {
                continue;
            }
            for entry in &prim.api_schemas {
                let Some((message, help)) = misfit(ctx, id, entry) else {
                    continue;
                };
                // Only entries usd-core actually applies (a typo is another rule's).
                if !ctx.has_applied(id, entry) {
                    continue;
                }
                if let Some((layer, span)) = api_schema_entry_site(ctx, id, entry) {
                    out.push(
                        Diagnostic::new(META, message, layer, span)
                            .prim(&prim.path)
                            .help(help),
                    );
                }
            }
        }
    }
}
