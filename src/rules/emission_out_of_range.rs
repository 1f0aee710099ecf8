//! emission-out-of-range: the light's luminance (Rec.709 luma of its rgb, in nits) is
//! finite and non-zero but outside a plausible range, by default 1e-6 .. 1e10 nits
//! (a moonless night sky is ~1e-4, the sun's disc ~1.6e9): usually a unit mistake,
//! such as watts or lumens typed as nits, or a DistantLight's lux typed as
//! luminance without normalize.
//!
//! Options under `[rules.emission-out-of-range]`: `min-nits`, `max-nits` (numbers).
//! Judged at the default time and every sample time; lights with an inf, nan, zero
//! or negative factor are left to the other emission rules.

use super::common::ReportedSpans;
use crate::facts::emission::{Factor, Range};
use crate::facts::light_emission::{
    Evaluation, contribution, describe_factor, factor_property, format_number,
};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "emission-out-of-range",
    category: Category::Emission,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "luminance outside a plausible range (unit mistakes)",
    needs: Needs::EachLight,
    options: &["min-nits", "max-nits"],
    doc: include_str!("../../rules/emission-out-of-range.md"),
};

pub struct EmissionOutOfRange;

const DEFAULT_MIN_NITS: f64 = 1e-6;
const DEFAULT_MAX_NITS: f64 = 1e10;

/// Rec.709 luma weights (the ones usd-core normalises its blackbody colours with).
const LUMA: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// A numeric option (integer or float), if configured.
fn nits_option(ctx: &Context, name: &str) -> Option<f64> {
    let value = ctx.option(META.id, name)?;
    value.as_float().or(value.as_integer().map(|i| i as f64))
}

/// Luminance, whether it is too high (else too low), and the factor to blame.
fn problem(evaluation: &Evaluation, min: f64, max: f64) -> Option<(f64, bool, Factor)> {
    let emission = evaluation.emission.as_ref().ok()?;
    if evaluation.inputs.has_non_finite_input() {
        return None;
    }
    let mut lit = false;
    for state in &emission.channels {
        match state.range {
            Range::Normal | Range::Denormal { .. } => lit = true,
            Range::Zero { .. } | Range::Underflow { .. } => {}
            _ => return None,
        }
        if !state.negative.is_empty() {
            return None;
        }
    }
    if !lit {
        return None;
    }
    let luminance: f64 = (0..3).map(|c| LUMA[c] * emission.rgb[c]).sum();
    let too_high = luminance > max;
    if !too_high && luminance >= min {
        return None;
    }
    // The brightest channel decides the luminance; its extreme factor is the suspect.
    let channel = (0..3)
        .max_by(|&a, &b| emission.log2[a].total_cmp(&emission.log2[b]))
        .unwrap_or(0);
    let factors = [
        Factor::Intensity,
        Factor::Exposure,
        Factor::Color,
        Factor::ColorTemperature,
        Factor::SizeFactor,
    ];
    let by_contribution = |a: &Factor, b: &Factor| {
        contribution(emission, *a, channel).total_cmp(&contribution(emission, *b, channel))
    };
    let blamed = if too_high {
        factors.iter().max_by(|a, b| by_contribution(a, b))
    } else {
        factors.iter().min_by(|a, b| by_contribution(a, b))
    };
    Some((luminance, too_high, *blamed.unwrap_or(&Factor::Intensity)))
}

impl Rule for EmissionOutOfRange {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let min = nits_option(ctx, "min-nits").unwrap_or(DEFAULT_MIN_NITS);
        let max = nits_option(ctx, "max-nits").unwrap_or(DEFAULT_MAX_NITS);
        let id = light.id;
        let prim = ctx.prim(id);
        let mut reported = ReportedSpans::default();
        for evaluation in light.emissions() {
            let Some((luminance, too_high, factor)) = problem(evaluation, min, max) else {
                continue;
            };
            let Ok(emission) = &evaluation.emission else {
                continue;
            };
            let Some((layer, span)) =
                reported.first_site(ctx, id, evaluation.inputs.factor_source(factor))
            else {
                continue;
            };
            let (side, bound, option) = if too_high {
                ("above the plausible maximum", max, "max-nits")
            } else {
                ("below the plausible minimum", min, "min-nits")
            };
            let message = format!(
                "luminance {} nits is {side} of {} nits ({} {} it most){}",
                format_number(luminance),
                format_number(bound),
                describe_factor(factor, emission),
                if too_high { "raises" } else { "lowers" },
                evaluation.inputs.time.describe()
            );
            let mut data = evaluation.data(Some(factor));
            if let Some(fields) = data.as_object_mut() {
                fields.insert("luminance".into(), crate::dump::number(luminance));
                fields.insert("minNits".into(), crate::dump::number(min));
                fields.insert("maxNits".into(), crate::dump::number(max));
            }
            out.push(
                Diagnostic::new(META, message, layer, span)
                    .prim(&prim.path)
                    .property(factor_property(factor))
                    .help(format!(
                        "check the units: intensity is luminance in nits and exposure in stops (a DistantLight with normalize takes lux); if this is intended, set `{option}` under [rules.emission-out-of-range]"
                    ))
                    .data(data),
            );
        }
    }
}
