//! angle-scale-without-ies: `shaping:ies:angleScale` or `shaping:ies:normalize` authored on
//! a light that names no IES file: the setting shapes nothing.

use super::common::light_ies_file;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "angle-scale-without-ies",
    category: Category::Shaping,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "IES angleScale or normalize without an IES file",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/angle-scale-without-ies.md"),
};

pub struct AngleScaleWithoutIes;

/// The IES settings that mean nothing without an IES file.
const NAMES: [&str; 2] = [
    "inputs:shaping:ies:angleScale",
    "inputs:shaping:ies:normalize",
];

impl Rule for AngleScaleWithoutIes {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        // The IES file is looked for only when there is something to report.
        let authored = NAMES.map(|name| light.may_author(name));
        if !authored.contains(&true) || light_ies_file(ctx, light).is_some() {
            return;
        }
        let prim = ctx.prim(id);
        for (name, authored) in NAMES.into_iter().zip(authored) {
            if !authored {
                continue;
            }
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
