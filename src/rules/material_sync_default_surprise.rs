//! material-sync-default-surprise: LightAPI (not MeshLightAPI) applied to a Mesh that
//! has a bound material, with no materialSyncMode authored. LightAPI's fallback is
//! noMaterialResponse, so the material is ignored; MeshLightAPI's would be
//! materialGlowTintsLight. Usually the author wanted the mesh-light behavior.

use super::common::{
    Binding, MATERIAL_SYNC_MODE, api_schema_entry_site, bound_material, has_authored_value,
};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "material-sync-default-surprise",
    category: Category::MaterialSync,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "LightAPI on a Mesh with a material: the fallback ignores the material",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/material-sync-default-surprise.md"),
};

pub struct MaterialSyncDefaultSurprise;

impl Rule for MaterialSyncDefaultSurprise {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        if !ctx.in_scene(id)
            || !ctx.is_a(id, "Mesh")
            || ctx.has_applied(id, "MeshLightAPI")
            || has_authored_value(ctx, id, MATERIAL_SYNC_MODE)
        {
            return;
        }
        let Binding::Material(material) = bound_material(ctx, id) else {
            return;
        };
        let Some((layer, span)) = api_schema_entry_site(ctx, id, "LightAPI") else {
            return;
        };
        out.push(
            Diagnostic::new(
                META,
                format!(
                    "mesh light ignores its bound material <{material}>: LightAPI's materialSyncMode fallback is noMaterialResponse"
                ),
                layer,
                span,
            )
            .prim(&prim.path)
            .property(MATERIAL_SYNC_MODE)
            .help("apply MeshLightAPI instead of LightAPI, or author light:materialSyncMode explicitly"),
        );
    }
}
