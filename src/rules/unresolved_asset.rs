//! unresolved-asset: a sublayer, reference, payload or asset-valued light input whose path
//! does not resolve relative to the layer that authored it.

use crate::compose::{CompositionErrorKind, layers::SublayerProblem};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "unresolved-asset",
    category: Category::Composition,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("usdValidation:CompositionErrorTest"),
    summary: "an asset path that does not resolve",
    needs: Needs::File,
    options: &[],
    doc: include_str!("../../rules/unresolved-asset.md"),
};

pub struct UnresolvedAsset;

impl Rule for UnresolvedAsset {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for error in &ctx.stage.errors {
            let (what, asset) = match &error.kind {
                CompositionErrorKind::UnresolvedAsset { asset_path, arc } => {
                    (format!("{arc:?}").to_lowercase(), asset_path)
                }
                CompositionErrorKind::UnreadableAsset { asset_path, reason }
                    if !reason.starts_with("syntax error") =>
                {
                    out.push(
                        Diagnostic::new(
                            META,
                            format!("`{asset_path}` cannot be read: {reason}"),
                            error.origin.layer,
                            error.origin.span,
                        )
                        .prim(&error.prim),
                    );
                    continue;
                }
                CompositionErrorKind::Sublayer {
                    asset_path,
                    problem: SublayerProblem::Unresolved,
                } => ("sublayer".to_string(), asset_path),
                CompositionErrorKind::Sublayer {
                    asset_path,
                    problem: SublayerProblem::Unreadable(reason),
                } => {
                    out.push(Diagnostic::new(
                        META,
                        format!("sublayer `{asset_path}` cannot be read: {reason}"),
                        error.origin.layer,
                        error.origin.span,
                    ));
                    continue;
                }
                _ => continue,
            };
            let anchor = ctx
                .layer_path(error.origin.layer)
                .parent()
                .map(|p| p.display().to_string());
            let mut d = Diagnostic::new(
                META,
                format!("{what} `{asset}` does not resolve"),
                error.origin.layer,
                error.origin.span,
            )
            .help(format!(
                "relative paths resolve from the authoring layer's folder ({}); add --asset-path or `asset-paths` for search paths",
                anchor.unwrap_or_default()
            ));
            if what != "sublayer" {
                d = d.prim(&error.prim);
            }
            out.push(d);
        }
        check_input_assets(ctx, out);
    }
}

/// Asset-valued inputs of lights and light filters (IES profiles, textures): a warning,
/// since the light still renders, only without its profile or texture.
fn check_input_assets(ctx: &Context, out: &mut Vec<Diagnostic>) {
    for (id, prim) in ctx.stage.prims.iter().enumerate() {
        // The light test first: a binary search, where the type test compares names.
        if !ctx.is_light(id) && !ctx.is_a(id, "LightFilter") {
            continue;
        }
        for name in ctx.stage.property_names(prim) {
            if !(name.starts_with("inputs:") && name.ends_with(":file")) {
                continue;
            }
            let Some(property) = ctx.stage.property(prim, name) else {
                continue;
            };
            let Some(resolved) = ctx.stage.default_value(prim, &property) else {
                continue;
            };
            let Some(Value::Asset(asset)) = &resolved.value else {
                continue;
            };
            // UDIM / tile patterns resolve per tile, not as one file.
            if asset.is_empty() || asset.contains('<') {
                continue;
            }
            let layer = prim.opinions[resolved.opinion].layer;
            if ctx.stage.layers.resolve(asset, Some(layer)).is_none() {
                let mut d = Diagnostic::new(
                    META,
                    format!("`{name}` asset `{asset}` does not resolve"),
                    layer,
                    resolved.slot.span,
                )
                .prim(&prim.path)
                .property(name)
                .help("check the path relative to the layer that authors it");
                d.severity = Severity::Warning;
                out.push(d);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::Stage;
    use crate::lint::Config;
    use crate::test_scene::Scene;

    /// One asset path authored in two layers resolves from each layer's own folder: the
    /// answer for one layer is never the other's.
    #[test]
    fn an_asset_path_resolves_per_authoring_layer() {
        let light = |name: &str| {
            format!(
                "def SphereLight \"{name}\" {{\n asset inputs:shaping:ies:file = @profile.ies@\n}}\n"
            )
        };
        let root = format!(
            "#usda 1.0\n(\n subLayers = [@lib/lib.usda@]\n)\n{}{}",
            light("A"),
            light("C")
        );
        let lib = format!("#usda 1.0\n{}", light("B"));
        let scene = Scene::new(
            "asset-per-layer",
            &[
                ("root.usda", &root),
                ("lib/lib.usda", &lib),
                ("lib/profile.ies", "IESNA:LM-63-2002\n"),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let mut found = Vec::new();
        UnresolvedAsset.check(&ctx, &mut found);
        let mut prims: Vec<_> = found.iter().filter_map(|d| d.prim.as_deref()).collect();
        prims.sort_unstable();
        assert_eq!(prims, ["/A", "/C"]);
    }
}
