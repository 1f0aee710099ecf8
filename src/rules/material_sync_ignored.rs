//! material-sync-ignored: `light:materialSyncMode` authored on a UsdLux light type
//! (RectLight, SphereLight, DomeLight...). The mode only says how a geometry light's
//! bound material and its emission combine; an intrinsic light has no such material.

use super::common::{MATERIAL_SYNC_MODE, is_intrinsic_light, material_sync_modes};
use crate::lint::{
    Category, Context, Diagnostic, FindingProperty, FixAvailability, Light, Needs, Rule, RuleMeta,
    Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "material-sync-ignored",
    category: Category::MaterialSync,
    severity: Severity::Info,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "materialSyncMode authored on a light type where it has no effect",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/material-sync-ignored.md"),
};

pub struct MaterialSyncIgnored;

impl Rule for MaterialSyncIgnored {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        // Only an authored mode is reported: none authored, nothing to look at.
        if !light.may_author(MATERIAL_SYNC_MODE)
            || !ctx.in_scene(id)
            || !is_intrinsic_light(ctx, id)
        {
            return;
        }
        for mode in material_sync_modes(ctx, light) {
            let Some((layer, span)) = mode.site else {
                continue;
            };
            out.push(
                Diagnostic::new(
                    META,
                    [
                        "materialSyncMode `",
                        &mode.mode,
                        "` has no effect on a `",
                        prim.type_name,
                        "`",
                    ]
                    .concat(),
                    layer,
                    span,
                )
                .prim(&prim.path)
                .property(FindingProperty::Constant(&MATERIAL_SYNC_MODE))
                .help("remove it: only geometry lights (MeshLightAPI, VolumeLightAPI) read it"),
            );
        }
    }
}
