//! ies-file-invalid: the IES file a shaped light names cannot be read or is malformed.

use crate::facts::ies_profiles::{ies_file, profile};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "ies-file-invalid",
    category: Category::Shaping,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "the IES file cannot be read or is malformed",
    needs: Needs::Lights,
    options: &[],
    doc: include_str!("../../rules/ies-file-invalid.md"),
};

pub struct IesFileInvalid;

impl Rule for IesFileInvalid {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for &id in &ctx.lights {
            if !ctx.has_applied(id, "ShapingAPI") {
                continue;
            }
            // An unresolved path is unresolved-asset's finding, not this rule's.
            let Some(file) = ies_file(ctx.stage, id) else {
                continue;
            };
            let Some(loaded) = profile(&file) else {
                continue;
            };
            let Err(error) = loaded.as_ref() else {
                continue;
            };
            let place = if error.line == 0 {
                String::new()
            } else {
                format!(" at line {}, column {}", error.line, error.column)
            };
            out.push(
                Diagnostic::new(
                    META,
                    format!("IES file `{}` is invalid{place}: {}", file.asset_path, error.message),
                    file.layer,
                    file.span,
                )
                .prim(&ctx.prim(id).path)
                .property("inputs:shaping:ies:file")
                .help("fix or re-export the profile (ANSI/IES LM-63); renderers drop a profile they cannot read"),
            );
        }
    }
}
