//! ies-file-invalid: the IES file a shaped light names cannot be read or is malformed.

use super::common::light_ies_file;
use crate::facts::ies_profiles::profile;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "ies-file-invalid",
    category: Category::Shaping,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "the IES file cannot be read or is malformed",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/ies-file-invalid.md"),
};

pub struct IesFileInvalid;

impl Rule for IesFileInvalid {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        if !ctx.has_applied(id, "ShapingAPI") {
            return;
        }
        // An unresolved path is unresolved-asset's finding, not this rule's.
        let Some(file) = light_ies_file(ctx, light) else {
            return;
        };
        let Some(loaded) = profile(&file) else {
            return;
        };
        let Err(error) = loaded.as_ref() else {
            return;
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
