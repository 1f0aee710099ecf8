//! unresolved-prim-target: a reference, payload, inherits or specializes target prim that
//! does not exist in the target layer (or a reference to a layer with no defaultPrim).

use crate::compose::CompositionErrorKind;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "unresolved-prim-target",
    category: Category::Composition,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("usdValidation:CompositionErrorTest"),
    summary: "an arc targets a prim that does not exist",
    needs: Needs::File,
    options: &[],
    doc: include_str!("../../rules/unresolved-prim-target.md"),
};

pub struct UnresolvedPrimTarget;

impl Rule for UnresolvedPrimTarget {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for error in &ctx.stage.errors {
            let message = match &error.kind {
                CompositionErrorKind::UnresolvedPrim {
                    target,
                    arc,
                    asset_path,
                } => {
                    let arc = format!("{arc:?}").to_lowercase();
                    let asset_path = shown_relative(ctx, error.origin.layer, asset_path);
                    if asset_path.is_empty() {
                        format!("{arc} target <{target}> does not exist in this layer stack")
                    } else {
                        format!("{arc} target <{target}> does not exist in `{asset_path}`")
                    }
                }
                CompositionErrorKind::NoDefaultPrim { asset_path } => {
                    format!("`{asset_path}` has no defaultPrim, and the arc names no prim")
                }
                _ => continue,
            };
            out.push(
                Diagnostic::new(META, message, error.origin.layer, error.origin.span)
                    .prim(&error.prim)
                    .help("name an existing prim (`@asset.usda@</Prim>`), or set defaultPrim in the target layer"),
            );
        }
    }
}

/// A resolved path shown relative to the folder of the layer that authored the arc, as
/// users write asset paths (`./rig.usda`), when it lies below that folder.
fn shown_relative(ctx: &Context, layer: crate::compose::LayerId, asset_path: &str) -> String {
    let path = std::path::Path::new(asset_path);
    let anchor = ctx.layer_path(layer).parent();
    match anchor.and_then(|dir| path.strip_prefix(dir).ok()) {
        Some(rel) if path.is_absolute() => format!("./{}", rel.display()),
        _ => asset_path.to_string(),
    }
}
