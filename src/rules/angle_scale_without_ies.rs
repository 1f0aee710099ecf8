//! angle-scale-without-ies: `shaping:ies:angleScale` or `shaping:ies:normalize` authored on
//! a light that names no IES file: the setting shapes nothing.

use crate::facts::ies_profiles::ies_file;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "angle-scale-without-ies",
    category: Category::Shaping,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "IES angleScale or normalize without an IES file",
    needs: Needs::Lights,
    options: &[],
    doc: include_str!("../../rules/angle-scale-without-ies.md"),
};

pub struct AngleScaleWithoutIes;

impl Rule for AngleScaleWithoutIes {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for &id in &ctx.lights {
            if ies_file(ctx.stage, id).is_some() {
                continue;
            }
            let prim = ctx.prim(id);
            for name in [
                "inputs:shaping:ies:angleScale",
                "inputs:shaping:ies:normalize",
            ] {
                let Some(property) = ctx.stage.property(prim, name) else {
                    continue;
                };
                let (opinion, spec) = property.specs[0];
                out.push(
                    Diagnostic::new(
                        META,
                        format!("`{name}` is authored but the light names no IES file"),
                        prim.opinions[opinion].layer,
                        spec.name_span(),
                    )
                    .prim(&prim.path)
                    .property(name)
                    .help("author `asset inputs:shaping:ies:file`, or remove the setting"),
                );
            }
        }
    }
}
