//! shaping-ineffective: shaping controls on a dome light, which has no primary axis for a
//! cone, focus or IES profile to shape.

use crate::facts::light_emission::Family;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "shaping-ineffective",
    category: Category::Shaping,
    severity: Severity::Info,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "shaping controls on a dome light",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/shaping-ineffective.md"),
};

pub struct ShapingIneffective;

impl Rule for ShapingIneffective {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        // The family (known already) rules out most lights without the type tests.
        let dome = light.family() == Family::Dome
            && ["DomeLight", "DomeLight_1"].iter().any(|t| ctx.is_a(id, t));
        if !dome {
            return;
        }
        for name in ctx.stage.property_names(prim) {
            if !name.starts_with("inputs:shaping:") {
                continue;
            }
            let Some(property) = ctx.stage.property(prim, name) else {
                continue;
            };
            let (opinion, spec) = property.specs[0];
            out.push(
                Diagnostic::new(
                    META,
                    format!(
                        "`{name}` has no effect on a {}: it has no primary axis to shape",
                        prim.type_name
                    ),
                    prim.opinions[opinion].layer,
                    spec.name_span(),
                )
                .prim(&prim.path)
                .property(name)
                .help("remove it, or use a light with an axis (RectLight, SphereLight, DiskLight)"),
            );
        }
    }
}
