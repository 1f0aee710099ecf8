//! unused-suppression: a `# luxlint: ignore[...]` comment or customData suppression that
//! silences nothing (the rule id is misspelled, or the problem is gone).

use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "unused-suppression",
    category: Category::Suppression,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a suppression that silences nothing",
    needs: Needs::File,
    options: &[],
    doc: include_str!("../../rules/unused-suppression.md"),
};

pub struct UnusedSuppression;

impl Rule for UnusedSuppression {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    /// Reported by the engine after suppressions are applied (it knows which were used).
    fn check(&self, _ctx: &Context, _out: &mut Vec<Diagnostic>) {}
}
