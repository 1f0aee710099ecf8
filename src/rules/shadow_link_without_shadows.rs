//! shadow-link-without-shadows: a light authors `collection:shadowLink` settings while its
//! shadows are off (`inputs:shadow:enable` resolves to false), so the shadow link has no
//! effect.

use crate::facts::collection::{split_collection_property, strongest_default, strongest_spec};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "shadow-link-without-shadows",
    category: Category::Linking,
    severity: Severity::Info,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a shadow link is authored on a light whose shadows are disabled",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/shadow-link-without-shadows.md"),
};

const SHADOW_ENABLE: &str = "inputs:shadow:enable";

pub struct ShadowLinkWithoutShadows;

impl Rule for ShadowLinkWithoutShadows {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        if prim.instance_proxy {
            return;
        }
        let Some((enable_layer, enable_slot, Some(Value::Bool(false)))) =
            strongest_default(ctx.stage, prim, SHADOW_ENABLE)
        else {
            return;
        };
        if shadows_on_at_some_time(ctx, prim) {
            return;
        }
        let shadow_link = ctx.stage.property_names(prim).find(|name| {
            split_collection_property(name).is_some_and(|(instance, _)| instance == "shadowLink")
        });
        let Some(name) = shadow_link else {
            return;
        };
        let Some((layer, spec)) = strongest_spec(ctx.stage, prim, name) else {
            return;
        };
        out.push(
            Diagnostic::new(
                META,
                format!("`{name}` has no effect: the light's shadows are disabled"),
                layer,
                spec.name_span(),
            )
            .prim(&prim.path)
            .property(name)
            .label(enable_layer, enable_slot.span, "shadows are disabled here")
            .help("enable shadows (`inputs:shadow:enable = 1`) or remove the shadow link"),
        );
    }
}

/// Whether a time sample of the strongest `inputs:shadow:enable` spec turns shadows on.
fn shadows_on_at_some_time(ctx: &Context, prim: &crate::compose::Prim) -> bool {
    let Some((layer, spec)) = strongest_spec(ctx.stage, prim, SHADOW_ENABLE) else {
        return false;
    };
    let (Some(samples), Some(type_name)) = (spec.time_samples(), spec.attribute_type()) else {
        return false;
    };
    samples.value.iter().any(|sample| {
        matches!(
            ctx.stage.slot_value(layer, sample.value.slot(), type_name),
            Some(Value::Bool(true))
        )
    })
}
