//! material-sync-without-material: a geometry light whose effective
//! `light:materialSyncMode` (authored, or the MeshLightAPI / VolumeLightAPI fallback
//! materialGlowTintsLight) reads its bound material, but no material is bound.

use super::common::{
    Binding, MATERIAL_SYNC_MODE, api_schema_entry_site, bound_material, is_geometry_light,
    material_sync_modes,
};
use crate::lint::{
    Category, Context, Diagnostic, FindingProperty, FixAvailability, Light, Needs, Rule, RuleMeta,
    Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "material-sync-without-material",
    category: Category::MaterialSync,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a geometry light syncs with its material, but none is bound",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/material-sync-without-material.md"),
};

/// The modes that read the bound material.
const READS_MATERIAL: &[&str] = &["materialGlowTintsLight", "independent"];

pub struct MaterialSyncWithoutMaterial;

impl Rule for MaterialSyncWithoutMaterial {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        if !ctx.in_scene(id) || !is_geometry_light(ctx, id) {
            return;
        }
        let modes: Vec<_> = material_sync_modes(ctx, light)
            .into_iter()
            .filter(|m| READS_MATERIAL.contains(&m.mode.as_str()))
            .collect();
        if modes.is_empty() || bound_material(ctx, id) != Binding::Nothing {
            return;
        }
        for mode in modes {
            // A fallback is caused by the API schema that brings it.
            let site = mode.site.or_else(|| {
                ["MeshLightAPI", "VolumeLightAPI"]
                    .iter()
                    .find_map(|api| api_schema_entry_site(ctx, id, api))
                    .or_else(|| ctx.prim_site(id))
            });
            let Some((layer, span)) = site else {
                continue;
            };
            let origin = if mode.site.is_some() {
                ""
            } else {
                " (the fallback)"
            };
            out.push(
                Diagnostic::new(
                    META,
                    [
                        "materialSyncMode is `",
                        &mode.mode,
                        "`",
                        origin,
                        " but no material is bound",
                    ]
                    .concat(),
                    layer,
                    span,
                )
                .prim(&prim.path)
                .property(FindingProperty::Constant(&MATERIAL_SYNC_MODE))
                .help("bind the emissive material (`rel material:binding`), or author materialSyncMode = \"noMaterialResponse\""),
            );
        }
    }
}
