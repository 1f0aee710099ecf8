//! empty-light-link: a light's `lightLink` or `shadowLink`, or a light filter's
//! `filterLink`, whose computed membership (`ComputeIncludedPaths`) is empty: the light
//! lights nothing, casts no shadow on anything, or the filter filters nothing.

use crate::compose::{LayerId, Prim};
use crate::facts::collection::{
    CollectionFacts, MembershipMode, collection_property, strongest_default, strongest_spec,
};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::source::Span;

pub const META: &RuleMeta = &RuleMeta {
    id: "empty-light-link",
    category: Category::Linking,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a light or shadow link, or a filter link, includes nothing",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/empty-light-link.md"),
};

pub struct EmptyLightLink;

impl Rule for EmptyLightLink {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let facts = ctx.collections();
        for (id, prim) in ctx.stage.prims.iter().enumerate() {
            // Only prims a renderer sees.
            if !prim.active || !prim.defined || prim.is_abstract || prim.instance_proxy {
                continue;
            }
            // A fixed list, not a vector per prim: most prims have none of these.
            let light = ctx.has_applied(id, "LightAPI");
            let links = [
                (light, "lightLink", "the light illuminates nothing"),
                (
                    light,
                    "shadowLink",
                    "no prim receives shadows from this light",
                ),
                (
                    ctx.is_a(id, "LightFilter"),
                    "filterLink",
                    "the filter affects nothing",
                ),
            ];
            for (applies, name, effect) in links {
                if !applies || !facts.has_collection(id, name) || facts.includes_anything(id, name)
                {
                    continue;
                }
                let Some((layer, span, why)) = cause(ctx, facts, id, prim, name) else {
                    continue;
                };
                out.push(
                    Diagnostic::new(
                        META,
                        format!("`collection:{name}` includes nothing: {effect}"),
                        layer,
                        span,
                    )
                    .prim(&prim.path)
                    .property(collection_property(name, ""))
                    .help(why),
                );
            }
        }
    }
}

/// The strongest authored opinion that makes the collection empty, and what to do.
fn cause(
    ctx: &Context,
    facts: &CollectionFacts,
    id: usize,
    prim: &Prim,
    name: &str,
) -> Option<(LayerId, Span, String)> {
    let query = facts.query(id, name);
    let stage = ctx.stage;
    let value_site = |base: &str| {
        strongest_default(stage, prim, &collection_property(name, base))
            .map(|(layer, slot, _)| (layer, slot.span))
    };
    let name_site = |base: &str| {
        strongest_spec(stage, prim, &collection_property(name, base))
            .map(|(layer, spec)| (layer, spec.name_span()))
    };
    let (site, why) = match query.mode {
        MembershipMode::Expression => match value_site("membershipExpression") {
            Some(site) => (
                Some(site),
                "make the membershipExpression match the prims to link",
            ),
            None => (
                value_site("includeRoot"),
                "include prims with `includes`, or author a membershipExpression",
            ),
        },
        MembershipMode::Relationship => (
            name_site("includes")
                .or_else(|| name_site("excludes"))
                .or_else(|| value_site("mode")),
            "include prims that exist and are not excluded",
        ),
    };
    let (layer, span) = site.or_else(|| ctx.prim_site(id))?;
    Some((layer, span, why.to_owned()))
}
