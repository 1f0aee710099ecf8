//! syntax-error: the layer is not valid USDA.
//!
//! The reader stops at the first error, as usd-core does; the diagnostic points at it and
//! says what was expected. (The check itself runs in the reader: a layer that does not
//! parse has no stage for other rules to read.)

use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "syntax-error",
    category: Category::Composition,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("Sdf.Layer.FindOrOpen parse errors"),
    summary: "the layer is not valid USDA",
    needs: Needs::File,
    options: &[],
    doc: include_str!("../../rules/syntax-error.md"),
};

pub struct SyntaxError;

impl Rule for SyntaxError {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    /// The root layer's own syntax errors are reported by `check`; here: layers the stage
    /// reaches through arcs that fail to parse.
    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for error in &ctx.stage.errors {
            if let crate::compose::CompositionErrorKind::UnreadableAsset { asset_path, reason } =
                &error.kind
                && reason.starts_with("syntax error")
            {
                out.push(
                    Diagnostic::new(
                        META,
                        format!("`{asset_path}` is not valid USDA ({reason})"),
                        error.origin.layer,
                        error.origin.span,
                    )
                    .prim(&error.prim)
                    .help("fix the referenced layer; luxlint checks it on its own as well"),
                );
            }
        }
    }
}
