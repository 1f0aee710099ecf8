//! zero-emission: the light gives no light at all: every channel of its luminance is
//! exactly 0 (intensity 0, a black color) or underflows a renderer's f32 to 0
//! (exposure <= -150, an enormous size under normalize), or its ShapingAPI cone
//! angle is 0 or less, which leaves no direction to emit in.
//!
//! Judged at the default time and every sample time. Zero times infinity (a zero area)
//! is nan, which normalize-degenerate-size reports.

use serde_json::json;

use super::common::ReportedSpans;
use crate::facts::emission::{Factor, Range};
use crate::facts::light_emission::{
    Evaluation, contribution, describe_factor, factor_property, format_number,
};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "zero-emission",
    category: Category::Emission,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "the light emits nothing, or less than float can hold",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/zero-emission.md"),
};

pub struct ZeroEmission;

const HELP: &str = "deactivate the light (`active = false`) or set `visibility` if it is meant to be off; otherwise give it a non-zero intensity and color";

/// The message and blamed factor when every channel is zero or underflows.
fn problem(evaluation: &Evaluation) -> Option<(String, Factor)> {
    let emission = evaluation.emission.as_ref().ok()?;
    let mut blamed = None;
    for state in &emission.channels {
        match state.range {
            Range::Zero { factor } | Range::Underflow { factor } => {
                blamed.get_or_insert((state.range, factor));
            }
            _ => return None,
        }
    }
    let (range, factor) = blamed?;
    let what = describe_factor(factor, emission);
    let message = match range {
        Range::Zero { .. } if factor == Factor::SizeFactor => {
            "the light emits nothing: the size factor (`inputs:normalize`) is infinite".to_string()
        }
        Range::Zero { .. } => format!("the light emits nothing: {what} is 0"),
        _ => format!(
            "emission underflows float to 0 (2^{} nits): {what} contributes 2^{}",
            format_number(emission.log2[0]),
            format_number(contribution(emission, factor, 0))
        ),
    };
    Some((message, factor))
}

impl Rule for ZeroEmission {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        let mut reported = ReportedSpans::default();
        for evaluation in light.emissions() {
            let Some((message, factor)) = problem(evaluation) else {
                continue;
            };
            let source = evaluation.inputs.factor_source(factor);
            let Some((layer, span)) = reported.first_site(ctx, id, source) else {
                continue;
            };
            out.push(
                Diagnostic::new(
                    META,
                    format!("{message}{}", evaluation.inputs.time.describe()),
                    layer,
                    span,
                )
                .prim(&prim.path)
                .property(factor_property(factor))
                .help(HELP)
                .data(evaluation.data(Some(factor))),
            );
        }
        if ctx.has_applied(id, "ShapingAPI") {
            check_cone(ctx, light, out);
        }
    }
}

/// A cone of 0 degrees or less lets no direction through.
fn check_cone(ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
    const CONE: &str = "inputs:shaping:cone:angle";
    let prim = ctx.prim(light.id);
    let closed = |value: &Value| value.as_f64().is_some_and(|a| a <= 0.0);
    for authored in light.authored_values_if(CONE, closed) {
        let Some(angle) = authored.value.as_f64().filter(|a| *a <= 0.0) else {
            continue;
        };
        let source = authored.source;
        let at = source
            .sample_time
            .map_or(String::new(), |t| format!(" at time {t}"));
        out.push(
            Diagnostic::new(
                META,
                format!(
                    "the light emits nothing: `{CONE}` is {}{at}",
                    format_number(angle)
                ),
                source.layer,
                source.span,
            )
            .prim(&prim.path)
            .property(CONE)
            .help(HELP)
            .data(json!({"time": source.sample_time, "coneAngle": angle})),
        );
    }
}
