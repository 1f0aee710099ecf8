//! non-finite-emission: the luminance `intensity · 2^exposure · color · temperature /
//! sizeFactor`, held in a renderer's f32, is inf or nan although every input is finite
//! (inputs that are themselves inf or nan are non-finite-value's, a zero area is
//! normalize-degenerate-size's).
//!
//! Judged at the default time and at every sample time of every input that feeds the
//! product; the diagnostic names the factor that contributes most and points at it.

use crate::facts::emission::{Emission, Factor, Range};
use crate::facts::light_emission::{
    Evaluation, contribution, describe_factor, factor_property, format_number,
};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "non-finite-emission",
    category: Category::Emission,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "the computed emission overflows float or is nan",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/non-finite-emission.md"),
};

pub struct NonFiniteEmission;

/// The message for the first non-finite channel, and the factor to point at.
fn problem(emission: &Emission) -> Option<(String, Factor)> {
    for (channel, state) in emission.channels.iter().enumerate() {
        let log2 = emission.log2[channel];
        match state.range {
            Range::Overflow { factor } => {
                let part = contribution(emission, factor, channel);
                return Some((
                    format!(
                        "emission overflows float (2^{} nits): {} contributes 2^{}",
                        format_number(log2),
                        describe_factor(factor, emission),
                        format_number(part)
                    ),
                    factor,
                ));
            }
            Range::Nan { factor } => {
                return Some((
                    format!(
                        "emission is nan: {} is nan",
                        describe_factor(factor, emission)
                    ),
                    factor,
                ));
            }
            Range::Indeterminate {
                infinite,
                vanishing,
            } => {
                return Some((
                    format!(
                        "emission is nan: {} is infinite and {} vanishes",
                        describe_factor(infinite, emission),
                        describe_factor(vanishing, emission)
                    ),
                    infinite,
                ));
            }
            _ => {}
        }
    }
    None
}

fn check_evaluation(ctx: &Context, id: usize, evaluation: &Evaluation) -> Option<Diagnostic> {
    let Ok(emission) = &evaluation.emission else {
        return None;
    };
    let inputs = &evaluation.inputs;
    if inputs.has_non_finite_input() || emission.size_factor == 0.0 {
        return None;
    }
    let (message, factor) = problem(emission)?;
    let source = inputs.factor_source(factor);
    let (layer, span) = source
        .map(|s| (s.layer, s.span))
        .or_else(|| ctx.prim_site(id))?;
    let prim = ctx.prim(id);
    Some(
        Diagnostic::new(
            META,
            format!("{message}{}", inputs.time.describe()),
            layer,
            span,
        )
        .prim(&prim.path)
        .property(factor_property(factor))
        .help("keep intensity · 2^exposure · color / sizeFactor below 3.4e38: lower the intensity or exposure, or give the light a larger size")
        .data(evaluation.data(Some(factor))),
    )
}

impl Rule for NonFiniteEmission {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let mut reported = Vec::new();
        for evaluation in light.emissions() {
            if let Some(d) = check_evaluation(ctx, light.id, evaluation)
                && !reported.contains(&d.span)
            {
                reported.push(d.span);
                out.push(d);
            }
        }
    }
}
