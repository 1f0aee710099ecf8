//! unresolved-collection-target: a collection's `includes` or `excludes` target that does
//! not exist on the composed stage, or that names `collection:NAME` on a prim without that
//! collection. usd-core silently drops what such a target was meant to bring in.

use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use crate::facts::collection::{
    CollectionFacts, collection_name, split_collection_property, split_property_path,
};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::usda::model::PropertyKind;
use crate::usda::names::NameHasher;

pub const META: &RuleMeta = &RuleMeta {
    id: "unresolved-collection-target",
    category: Category::Linking,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a collection includes or excludes something that does not exist",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/unresolved-collection-target.md"),
};

pub struct UnresolvedCollectionTarget;

impl Rule for UnresolvedCollectionTarget {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let facts = ctx.collections();
        // Collections target a few prims over and over: each target's problem is found
        // once, not looked up on the stage for every collection naming it.
        let mut problems: HashMap<String, Option<String>, BuildHasherDefault<NameHasher>> =
            HashMap::default();
        for id in facts.prims_authoring_collections() {
            let prim = ctx.prim(id);
            for name in facts.collection_properties(id) {
                let Some((instance, base)) = split_collection_property(name) else {
                    continue;
                };
                if base != "includes" && base != "excludes" {
                    continue;
                }
                let Some(property) = ctx.stage.property(prim, name) else {
                    continue;
                };
                // The collection's settings hold the composed targets (the linking rules
                // share them), sorted here to be found; each is reported once.
                let settings = facts.settings(id, instance);
                let composed = match base {
                    "includes" => &settings.includes,
                    _ => &settings.excludes,
                };
                let mut composed: Vec<(&str, bool)> = composed
                    .iter()
                    .map(|target| (target.as_str(), false))
                    .collect();
                composed.sort_unstable();
                // Strongest opinion first, so each target is reported where it wins.
                for &(opinion, spec) in &property.specs {
                    let PropertyKind::Relationship { targets: Some(op) } = &spec.kind else {
                        continue;
                    };
                    let site = &prim.opinions[opinion];
                    let map = &prim.maps[site.map as usize];
                    let text = &ctx.stage.layers.get(site.layer).text;
                    for item in op.edits.iter().flat_map(|edit| &edit.items) {
                        let Some(target) = map.map(item.path(text)) else {
                            continue;
                        };
                        let Ok(at) = composed.binary_search_by(|(t, _)| (*t).cmp(target.as_str()))
                        else {
                            continue;
                        };
                        if std::mem::replace(&mut composed[at].1, true) {
                            continue;
                        }
                        let known = match problems.get(&target) {
                            Some(known) => known.clone(),
                            None => {
                                let found = problem(ctx, facts, &target);
                                problems.insert(target.clone(), found.clone());
                                found
                            }
                        };
                        let Some(problem) = known else {
                            continue;
                        };
                        out.push(
                            Diagnostic::new(
                                META,
                                format!("`{name}` target <{target}> {problem}"),
                                site.layer,
                                item.span,
                            )
                            .prim(&prim.path)
                            .property(name)
                            .help("target an existing prim, property or `collection:NAME` of an applied collection"),
                        );
                    }
                }
            }
        }
    }
}

/// Why a target does not resolve, if it does not.
fn problem(ctx: &Context, facts: &CollectionFacts, target: &str) -> Option<String> {
    let (prim_path, property) = match split_property_path(target) {
        Some((prim, property)) => (prim, Some(property)),
        None => (target, None),
    };
    let Some(id) = ctx.stage.prim_id(prim_path) else {
        return Some("does not exist on the composed stage".to_owned());
    };
    let property = property?;
    if let Some(collection) = collection_name(property) {
        if !facts.has_collection(id, collection) {
            return Some(format!(
                "is not a collection: <{prim_path}> has no `CollectionAPI:{collection}`"
            ));
        }
        return None;
    }
    (!facts.property_names(id).iter().any(|n| n == property))
        .then(|| format!("does not exist: <{prim_path}> has no property `{property}`"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::Stage;
    use crate::lint::Config;
    use crate::test_scene::Scene;

    /// A target's problem is found once and told again for every collection naming it: a
    /// missing prim, and a prim without the collection, each reported on both lights.
    #[test]
    fn a_target_named_by_several_collections_is_reported_for_each() {
        let light = |name: &str| {
            format!(
                "def SphereLight \"{name}\" {{\n rel collection:lightLink:includes = [</Gone>, </A.collection:body>, </A>]\n rel collection:shadowLink:excludes = </Gone>\n}}\n"
            )
        };
        let root = format!("#usda 1.0\ndef \"A\" {{\n}}\n{}{}", light("L"), light("M"));
        let scene = Scene::new("shared-targets", &[("root.usda", &root)]);
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let mut found = Vec::new();
        UnresolvedCollectionTarget.check(&ctx, &mut found);
        let mut reported: Vec<String> = found
            .iter()
            .map(|d| format!("{} {}", d.prim.as_deref().unwrap_or(""), d.message))
            .collect();
        reported.sort_unstable();
        let expected = [
            "/L `collection:lightLink:includes` target </A.collection:body> is not a collection: </A> has no `CollectionAPI:body`",
            "/L `collection:lightLink:includes` target </Gone> does not exist on the composed stage",
            "/L `collection:shadowLink:excludes` target </Gone> does not exist on the composed stage",
            "/M `collection:lightLink:includes` target </A.collection:body> is not a collection: </A> has no `CollectionAPI:body`",
            "/M `collection:lightLink:includes` target </Gone> does not exist on the composed stage",
            "/M `collection:shadowLink:excludes` target </Gone> does not exist on the composed stage",
        ];
        assert_eq!(reported, expected);
    }
}
