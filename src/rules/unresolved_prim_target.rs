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
