//! expression-ignored: collection settings that the collection's mode makes irrelevant: a
//! `membershipExpression` on a collection in relationship mode (it has include or exclude
//! rules, `includeRoot` is true, or `mode = "relationship"`), `includes` / `excludes` on a
//! collection with `mode = "expression"`, and `expansionRule = "explicitOnly"` together
//! with a `membershipExpression`.

use crate::facts::collection::{
    ExpansionRule, MembershipMode, Mode, collection_property, strongest_default, strongest_spec,
};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "expression-ignored",
    category: Category::Linking,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a collection setting is ignored in the collection's mode",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/expression-ignored.md"),
};

pub struct ExpressionIgnored;

impl Rule for ExpressionIgnored {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let facts = ctx.collections();
        for id in facts.prims_authoring_collections() {
            let prim = ctx.prim(id);
            for name in facts.collection_names(id) {
                // Every finding points at an authored collection property.
                if !facts.authors_collection(id, name) {
                    continue;
                }
                let settings = facts.settings(id, name);
                let property = |base: &str| collection_property(name, base);
                let expression_site = settings.expression.as_ref().and_then(|_| {
                    strongest_default(ctx.stage, prim, &property("membershipExpression"))
                });
                if let Some((layer, slot, _)) = expression_site {
                    if facts.query(id, name).mode == MembershipMode::Relationship {
                        let reason = if settings.mode == Mode::Relationship {
                            "`mode` is `relationship`".to_owned()
                        } else if settings.include_root
                            && settings.expansion_rule != ExpansionRule::ExplicitOnly
                        {
                            if settings.include_root_is_fallback {
                                "`includeRoot` is true (its fallback for this collection)"
                                    .to_owned()
                            } else {
                                "`includeRoot` is true".to_owned()
                            }
                        } else {
                            "`includes` / `excludes` have targets".to_owned()
                        };
                        out.push(
                            Diagnostic::new(
                                META,
                                format!(
                                    "`{}` is ignored: the collection is in relationship mode because {reason}",
                                    property("membershipExpression")
                                ),
                                layer,
                                slot.span,
                            )
                            .prim(&prim.path)
                            .property(property("membershipExpression"))
                            .help(format!(
                                "author `uniform token {} = \"expression\"` (or remove the includes and set includeRoot to 0)",
                                property("mode")
                            )),
                        );
                    } else if settings.expansion_rule == ExpansionRule::ExplicitOnly
                        && let Some((rule_layer, rule_slot, _)) =
                            strongest_default(ctx.stage, prim, &property("expansionRule"))
                    {
                        out.push(
                            Diagnostic::new(
                                META,
                                format!(
                                    "`explicitOnly` does not apply to `{}`",
                                    property("membershipExpression")
                                ),
                                rule_layer,
                                rule_slot.span,
                            )
                            .prim(&prim.path)
                            .property(property("expansionRule"))
                            .label(layer, slot.span, "this expression")
                            .help("use `expandPrims` (what usd-core 26.11 does anyway) or `expandPrimsAndProperties`"),
                        );
                    }
                }
                if settings.mode == Mode::Expression {
                    for (base, targets) in [
                        ("includes", &settings.includes),
                        ("excludes", &settings.excludes),
                    ] {
                        if targets.is_empty() {
                            continue;
                        }
                        let Some((layer, spec)) = strongest_spec(ctx.stage, prim, &property(base))
                        else {
                            continue;
                        };
                        out.push(
                            Diagnostic::new(
                                META,
                                format!("`{}` is ignored: `mode` is `expression`", property(base)),
                                layer,
                                spec.name_span(),
                            )
                            .prim(&prim.path)
                            .property(property(base))
                            .help("express the membership in the membershipExpression, or set mode to `relationship`"),
                        );
                    }
                }
            }
        }
    }
}
