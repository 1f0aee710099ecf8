//! portal-outside-dome: a PortalLight that no dome light owns (neither its child nor
//! a target of a dome's `portals` relationship), and a `portals` target that is not a
//! PortalLight. A portal only guides a dome's sampling; on its own it emits nothing.

use std::collections::HashSet;

use super::common::targets_with_sites;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "portal-outside-dome",
    category: Category::Schema,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a portal light that belongs to no dome light",
    needs: Needs::Lights,
    options: &[],
    doc: include_str!("../../rules/portal-outside-dome.md"),
};

pub struct PortalOutsideDome;

fn is_dome(ctx: &Context, id: usize) -> bool {
    // DomeLight_1 is a separate schema version, not a DomeLight subtype.
    ctx.is_a(id, "DomeLight") || ctx.is_a(id, "DomeLight_1")
}

fn is_portal(ctx: &Context, id: usize) -> bool {
    ctx.is_a(id, "PortalLight")
}

impl Rule for PortalOutsideDome {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let domes: Vec<usize> = ctx
            .lights
            .iter()
            .copied()
            .filter(|&id| ctx.in_scene(id) && is_dome(ctx, id))
            .collect();
        let mut targeted: HashSet<String> = HashSet::new();
        for &dome in &domes {
            for (target, layer, span) in targets_with_sites(ctx, dome, "portals") {
                let problem = match ctx.stage.prim_id(&target) {
                    None => Some("does not exist"),
                    Some(t) if !is_portal(ctx, t) => Some("is not a PortalLight"),
                    Some(_) => None,
                };
                if let Some(problem) = problem {
                    out.push(
                        Diagnostic::new(
                            META,
                            format!("`portals` targets <{target}>, which {problem}"),
                            layer,
                            span,
                        )
                        .prim(&ctx.prim(dome).path)
                        .property("portals")
                        .help("target the PortalLight prims that open onto this dome"),
                    );
                }
                targeted.insert(target);
            }
        }
        for &id in &ctx.lights {
            let prim = ctx.prim(id);
            if !ctx.in_scene(id) || !is_portal(ctx, id) {
                continue;
            }
            let under_dome = prim.parent.is_some_and(|p| is_dome(ctx, p));
            if under_dome || targeted.contains(prim.path.as_str()) {
                continue;
            }
            if let Some((layer, span)) = ctx.prim_site(id) {
                out.push(
                    Diagnostic::new(META, "portal light belongs to no dome light", layer, span)
                        .prim(&prim.path)
                        .help("make it a child of the DomeLight, or add it to the dome's `portals` relationship"),
                );
            }
        }
    }
}
