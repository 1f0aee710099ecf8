//! invalid-token: a token value outside the `allowedTokens` its prim definition gives the
//! attribute (`light:materialSyncMode`, `inputs:texture:format`, `poleAxis`, a collection's
//! `expansionRule`, `lightList:cacheBehavior`, ...), in the default value or any time
//! sample that value resolution can return. Renderers fall back to their own default, or
//! reject the light, on a token they do not know.

use crate::lint::{
    AuthoredPrim, Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::rules::schema_support::{Reported, effective_values, first_per_site, nearest};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "invalid-token",
    category: Category::Schema,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a token value outside the attribute's allowedTokens",
    needs: Needs::EachPrim,
    options: &[],
    doc: include_str!("../../rules/invalid-token.md"),
};

pub struct InvalidToken;

/// The tokens of a value: one for `token`, each element for `token[]`; other values
/// (blocks, a mistyped `string`) have none and are attribute-type-mismatch's business.
/// Walked, not collected: every token attribute of every prim is read, and most hold
/// allowed tokens only.
fn tokens(value: &Value) -> impl Iterator<Item = &str> {
    let items = match value {
        Value::Array(items) => &items[..],
        single => std::slice::from_ref(single),
    };
    items.iter().filter_map(|item| match item {
        Value::Token(token) => Some(token.as_str()),
        _ => None,
    })
}

impl Rule for InvalidToken {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_prims(&self, ctx: &Context, prims: &[AuthoredPrim], out: &mut Vec<Diagnostic>) {
        let stage = ctx.stage;
        let mut reported = Reported::default();
        for authored in prims {
            let prim = authored.prim;
            for (name, specs, def) in authored.properties() {
                let Some(allowed) = def
                    .map(|def| def.allowed_tokens())
                    .filter(|allowed| !allowed.is_empty())
                else {
                    continue;
                };
                for value in effective_values(prim, specs) {
                    let Some(type_name) = value.spec.type_name() else {
                        continue;
                    };
                    let Some(resolved) =
                        stage.borrowed_slot_value(value.layer, value.slot, type_name)
                    else {
                        continue;
                    };
                    let bad: Vec<&str> = tokens(&resolved)
                        .filter(|token| !allowed.iter().any(|a| a == token))
                        .collect();
                    let Some(first) = bad.first() else {
                        continue;
                    };
                    if !reported.first(value.layer, value.slot.span) {
                        continue;
                    }
                    let when = match value.time {
                        Some(time) => format!(" at time {time}"),
                        None => String::new(),
                    };
                    let listed = bad
                        .iter()
                        .map(|token| format!("`{token}`"))
                        .collect::<Vec<_>>()
                        .join(", ");
                    let message = if bad.len() == 1 {
                        format!("{listed} is not an allowed token of `{name}`{when}")
                    } else {
                        format!("{listed} are not allowed tokens of `{name}`{when}")
                    };
                    let choices = allowed
                        .iter()
                        .map(|a| format!("`{a}`"))
                        .collect::<Vec<_>>()
                        .join(", ");
                    let help = match nearest(first, allowed.iter().map(String::as_str)) {
                        Some(suggestion) => {
                            format!("did you mean `{suggestion}`? allowed: {choices}")
                        }
                        None => format!("use one of {choices}"),
                    };
                    out.push(
                        Diagnostic::new(META, message, value.layer, value.slot.span)
                            .prim(&prim.path)
                            .property(name)
                            .help(help),
                    );
                }
            }
        }
    }

    fn merge_chunks(&self, chunks: &mut [Vec<Diagnostic>]) {
        first_per_site(chunks);
    }
}
