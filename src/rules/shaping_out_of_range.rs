//! shaping-out-of-range: shaping values outside the range UsdLux defines: cone:angle outside
//! [0, 180], cone:softness outside [0, 1] (clamped), focus < 0 (ignored), DistantLight
//! angle outside [0, 360) (clipped).

use crate::facts::light_emission::Family;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity, at_time,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "shaping-out-of-range",
    category: Category::Shaping,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a shaping value outside its documented range",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/shaping-out-of-range.md"),
};

pub struct ShapingOutOfRange;

/// (attribute, lowest, highest, highest included, what renderers do outside).
const RANGES: &[(&str, f64, f64, bool, &str)] = &[
    (
        "inputs:shaping:cone:angle",
        0.0,
        180.0,
        true,
        "renderers clamp it to [0, 180]",
    ),
    (
        "inputs:shaping:cone:softness",
        0.0,
        1.0,
        true,
        "renderers clamp it to [0, 1]",
    ),
    (
        "inputs:shaping:focus",
        0.0,
        f64::INFINITY,
        true,
        "a negative focus is ignored",
    ),
];

/// The range of a DistantLight's `inputs:angle`, checked beside [`RANGES`].
const DISTANT_ANGLE: (&str, f64, f64, bool, &str) = (
    "inputs:angle",
    0.0,
    360.0,
    false,
    "renderers clip it to [0, 360)",
);

impl Rule for ShapingOutOfRange {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        // Chained, not collected: a vector per light was most of the rule's cost.
        // Exactly the lights whose type derives from DistantLight (see `Family`).
        let distant = (light.family() == Family::Distant).then_some(DISTANT_ANGLE);
        for &(name, low, high, high_included, consequence) in RANGES.iter().chain(&distant) {
            // The light's own reading (no lookup when it cannot author the name): a block
            // reads as no number, and the context's copy into samples cost as much again.
            let outside = |v: f64| {
                let inside = v >= low && (v < high || (high_included && v == high));
                !inside && !v.is_nan()
            };
            let reported = |value: &Value| value.as_f64().is_some_and(outside);
            for authored in light.authored_values_if(name, reported) {
                let Some(v) = authored.value.as_f64() else {
                    continue;
                };
                if !outside(v) {
                    continue;
                }
                let range = if high.is_infinite() {
                    format!("at least {low}")
                } else if high_included {
                    format!("[{low}, {high}]")
                } else {
                    format!("[{low}, {high})")
                };
                out.push(
                    Diagnostic::new(
                        META,
                        format!(
                            "`{name}` is {v}{}, outside {range}",
                            at_time(authored.source.sample_time)
                        ),
                        authored.source.layer,
                        authored.source.span,
                    )
                    .prim(&prim.path)
                    .property(name)
                    .help(format!("{consequence}; author a value in range")),
                );
            }
        }
    }
}
