//! ambiguous-collection: a collection whose rootmost rules mix excludes and includes: it
//! excludes paths that no include contains (which the schema reads as "everything but
//! these") while also including paths outside those excludes. `UsdCollectionAPI::Validate`
//! rejects such a collection as ambiguous.

use crate::facts::collection::{PathRule, ValidationProblem, collection_property, rootmost_rules};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::usda::model::PropertyKind;

pub const META: &RuleMeta = &RuleMeta {
    id: "ambiguous-collection",
    category: Category::Linking,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("UsdCollectionAPI::Validate"),
    summary: "a collection excludes outside every include and includes outside the excludes",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/ambiguous-collection.md"),
};

pub struct AmbiguousCollection;

impl Rule for AmbiguousCollection {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let facts = ctx.collections();
        // A collection nothing authors is valid.
        for id in facts.prims_authoring_collections() {
            let prim = ctx.prim(id);
            for name in facts.collection_names(id) {
                if !facts
                    .validate(id, name)
                    .contains(&ValidationProblem::AmbiguousRules)
                {
                    continue;
                }
                let query = facts.query(id, name);
                let rootmost = rootmost_rules(&query.rules);
                let Some(&(excluded, _)) = rootmost.iter().find(|(_, r)| **r == PathRule::Exclude)
                else {
                    continue;
                };
                let included: Vec<String> = rootmost
                    .iter()
                    .filter(|(_, r)| **r != PathRule::Exclude)
                    .map(|(path, _)| format!("<{path}>"))
                    .collect();
                let excludes = collection_property(name, "excludes");
                // Point at the exclude target as the strongest opinion authors it.
                let site = ctx.stage.property(prim, &excludes).and_then(|property| {
                    property.specs.iter().find_map(|&(opinion, spec)| {
                        let PropertyKind::Relationship { targets: Some(op) } = &spec.kind else {
                            return None;
                        };
                        let site = &prim.opinions[opinion];
                        let map = &prim.maps[site.map as usize];
                        let text = &ctx.stage.layers.get(site.layer).text;
                        op.edits
                            .iter()
                            .flat_map(|edit| &edit.items)
                            .find(|item| map.map(item.path(text)).as_deref() == Some(excluded))
                            .map(|item| (site.layer, item.span))
                    })
                });
                let Some((layer, span)) = site.or_else(|| ctx.prim_site(id)) else {
                    continue;
                };
                out.push(
                    Diagnostic::new(
                        META,
                        format!(
                            "`collection:{name}` excludes <{excluded}>, which no include contains, and also includes {}: usd-core rejects the collection as ambiguous",
                            included.join(", ")
                        ),
                        layer,
                        span,
                    )
                    .prim(&prim.path)
                    .property(&excludes)
                    .help("exclude only paths below the includes, or include `</>` (includeRoot = 1) and list the exceptions"),
                );
            }
        }
    }
}
