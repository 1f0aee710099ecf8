//! light-filter-target: a light's `light:filters` relationship targets a prim that does
//! not exist or is not a LightFilter. Renderers drop such a filter silently.

use super::common::{is_light_filter, targets_with_sites_where};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "light-filter-target",
    category: Category::Schema,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "`light:filters` targets something that is not a light filter",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/light-filter-target.md"),
};

pub struct LightFilterTarget;

impl Rule for LightFilterTarget {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        if !ctx.in_scene(id) || !light.may_author("light:filters") {
            return;
        }
        let is_filter = |target: &str| {
            let target = ctx.stage.prim_id(target);
            target.is_some_and(|t| is_light_filter(ctx, t))
        };
        let reported = targets_with_sites_where(ctx, id, "light:filters", |t| !is_filter(t));
        for (target, layer, span) in reported {
            let problem = match ctx.stage.prim_id(&target) {
                None => "does not exist".to_string(),
                Some(t) => {
                    let type_name = &ctx.prim(t).type_name;
                    if type_name.is_empty() {
                        "is an untyped prim, not a LightFilter".to_string()
                    } else {
                        format!("is a `{type_name}`, not a LightFilter")
                    }
                }
            };
            out.push(
                Diagnostic::new(
                    META,
                    format!("`light:filters` targets <{target}>, which {problem}"),
                    layer,
                    span,
                )
                .prim(&ctx.prim(id).path)
                .property("light:filters")
                .help("target LightFilter prims (or remove the target)"),
            );
        }
    }
}
