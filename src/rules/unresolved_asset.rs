//! unresolved-asset: a sublayer, reference, payload or asset-valued light input whose path
//! does not resolve relative to the layer that authored it.

use crate::compose::{CompositionErrorKind, default_opinion, layers::SublayerProblem};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::rules::schema_support::AuthoredProperties;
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
    // The lights come in stage order, as the prims do: no search per prim.
    let mut lights = ctx.lights.iter().copied().peekable();
    for (id, prim) in ctx.stage.prims.iter().enumerate() {
        let is_light = lights.next_if_eq(&id).is_some();
        if !is_light && !ctx.is_a(id, "LightFilter") {
            continue;
        }
        for (name, specs) in AuthoredProperties::of(prim).iter() {
            if !(name.starts_with("inputs:") && name.ends_with(":file")) {
                continue;
            }
            // The strongest default, read where it lies (`Stage::default_value` copies it).
            let Some((opinion, spec, slot, type_name)) = default_opinion(&specs) else {
                continue;
            };
            let layer = prim.opinions[opinion].layer;
            let value = ctx.stage.borrowed_slot_value(layer, slot, type_name);
            let Some(Value::Asset(asset)) = value.as_deref() else {
                continue;
            };
            // UDIM / tile patterns resolve per tile, not as one file.
            if asset.is_empty() || asset.contains('<') {
                continue;
            }
            if ctx.stage.layers.resolve(asset, Some(layer)).is_none() {
                let mut d = Diagnostic::new(
                    META,
                    ["`", name, "` asset `", asset.as_str(), "` does not resolve"].concat(),
                    layer,
                    slot.span,
                )
                .prim(&prim.path)
                .property(spec.interned_name())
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
