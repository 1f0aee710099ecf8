//! composition-cycle: a cycle through sublayers, references, payloads, inherits or
//! specializes. usd-core drops the arc that closes the cycle; so does luxlint.

use crate::compose::{CompositionErrorKind, layers::SublayerProblem};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "composition-cycle",
    category: Category::Composition,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("usdValidation:CompositionErrorTest"),
    summary: "a composition arc that closes a cycle",
    needs: Needs::File,
    options: &[],
    doc: include_str!("../../rules/composition-cycle.md"),
};

pub struct CompositionCycle;

impl Rule for CompositionCycle {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for error in &ctx.stage.errors {
            let (message, prim) = match &error.kind {
                CompositionErrorKind::Cycle { target, arc } => (
                    format!(
                        "{} to <{target}> closes a composition cycle",
                        format!("{arc:?}").to_lowercase()
                    ),
                    Some(&error.prim),
                ),
                CompositionErrorKind::Sublayer {
                    asset_path,
                    problem: SublayerProblem::Cycle,
                } => (
                    format!("sublayer `{asset_path}` closes a sublayer cycle"),
                    None,
                ),
                _ => continue,
            };
            let mut d = Diagnostic::new(META, message, error.origin.layer, error.origin.span)
                .help("remove the arc: usd-core ignores it, so its opinions never apply");
            if let Some(p) = prim {
                d = d.prim(p);
            }
            out.push(d);
        }
    }
}
