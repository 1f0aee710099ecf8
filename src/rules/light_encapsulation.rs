//! light-encapsulation: a light or light filter nested where UsdShade's encapsulation
//! rules forbid it: under a Material, NodeGraph or Shader (a connectable prim that is not
//! itself a light), under a non-container connectable, or below a plain group that sits
//! inside a connectable container. Follows usd-core 26.11's
//! `usdLuxValidators:EncapsulationRulesValidator` prim for prim.

use super::common::{Connectable, connectable, is_light_filter};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "light-encapsulation",
    category: Category::Schema,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("usdLuxValidators:EncapsulationRulesValidator"),
    summary: "a light or light filter nested inside a shading network",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/light-encapsulation.md"),
};

pub struct LightEncapsulation;

/// Which of usd-core's encapsulation errors a prim has (the first that applies, in
/// the validator's order; usd-core may report a second one for the same prim).
/// `connectable_above(p)`: whether some ancestor of prim `p` is connectable.
fn violation(
    ctx: &Context,
    id: usize,
    connectable_above: &mut dyn FnMut(usize) -> bool,
) -> Option<String> {
    let prim = ctx.prim(id);
    let is_light = ctx.has_applied(id, "LightAPI");
    if !(is_light || is_light_filter(ctx, id)) || connectable(ctx, id) == Connectable::No {
        return None;
    }
    let parent_id = prim.parent?;
    let parent = ctx.prim(parent_id);
    let parent_connectable = connectable(ctx, parent_id);
    let what = if is_light { "light" } else { "light filter" };
    let describe = |p: &crate::compose::Prim| {
        if p.type_name.is_empty() {
            format!("<{}>", p.path)
        } else {
            format!("{} <{}>", p.type_name, p.path)
        }
    };
    if is_light && parent_connectable != Connectable::No && !ctx.has_applied(parent_id, "LightAPI")
    {
        return Some(format!(
            "{what} is nested under the connectable {}",
            describe(parent)
        ));
    }
    if !is_light && ctx.is_a(parent_id, "Material") {
        return Some(format!(
            "{what} is nested directly under {}",
            describe(parent)
        ));
    }
    match parent_connectable {
        Connectable::NonContainer => Some(format!(
            "{what} is nested under {}, which is not a container",
            describe(parent)
        )),
        Connectable::Container => None,
        Connectable::No if !connectable_above(parent_id) => None,
        Connectable::No => {
            let mut ancestor = parent.parent;
            while let Some(a) = ancestor {
                if connectable(ctx, a) != Connectable::No {
                    return Some(format!(
                        "{what} is inside the connectable {}, but its parent {} is not connectable",
                        describe(ctx.prim(a)),
                        describe(parent)
                    ));
                }
                ancestor = ctx.prim(a).parent;
            }
            None
        }
    }
}

/// Whether some ancestor of prim `id` is connectable, remembered in `above` for every
/// prim on the way up.
fn ancestor_is_connectable(ctx: &Context, above: &mut [Option<bool>], id: usize) -> bool {
    let mut unknown = Vec::new();
    let mut at = id;
    let answer = loop {
        if let Some(known) = above[at] {
            break known;
        }
        unknown.push(at);
        match ctx.prim(at).parent {
            Some(parent) if connectable(ctx, parent) != Connectable::No => break true,
            Some(parent) => at = parent,
            None => break false,
        }
    };
    // Every prim passed on the way has a parent that is not connectable, so its answer
    // is its parent's: the one found.
    for prim in unknown {
        above[prim] = Some(answer);
    }
    answer
}

impl Rule for LightEncapsulation {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        // Lights share their ancestors: each prim's answer is worked out once.
        let mut above: Vec<Option<bool>> = vec![None; ctx.stage.prims.len()];
        let mut connectable_above = |id: usize| ancestor_is_connectable(ctx, &mut above, id);
        for id in 0..ctx.stage.prims.len() {
            if !ctx.in_scene(id) {
                continue;
            }
            let Some(message) = violation(ctx, id, &mut connectable_above) else {
                continue;
            };
            let Some((layer, span)) = ctx.prim_site(id) else {
                continue;
            };
            out.push(
                Diagnostic::new(META, message, layer, span)
                    .prim(&ctx.prim(id).path)
                    .help("move the light out of the shading network (a light may sit under another light, or under plain Xforms and Scopes outside any Material)"),
            );
        }
    }
}
