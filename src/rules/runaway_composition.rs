//! runaway-composition: composition stopped because the scene it builds keeps growing (a
//! chain of arcs that re-enters itself deeper each time, or an index or stage past
//! luxlint's limits). What lies past the limit is left out of the checked scene.

use crate::compose::CompositionErrorKind;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "runaway-composition",
    category: Category::Composition,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("usdValidation:CompositionErrorTest"),
    summary: "composition stopped: a chain of arcs makes the scene grow without end",
    needs: Needs::File,
    options: &[],
    doc: include_str!("../../rules/runaway-composition.md"),
};

pub struct RunawayComposition;

impl Rule for RunawayComposition {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for error in &ctx.stage.errors {
            if error.kind != CompositionErrorKind::CapacityExceeded {
                continue;
            }
            out.push(
                Diagnostic::new(
                    META,
                    format!(
                        "composition of <{}> stopped at this arc: the sites it brings in keep growing, so the rest was left out",
                        error.prim
                    ),
                    error.origin.layer,
                    error.origin.span,
                )
                .prim(&error.prim)
                .help("break the chain: an arc should not lead back into a class or reference below the prim that introduced it"),
            );
        }
    }
}
