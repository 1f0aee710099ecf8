//! negative-emission: a negative `inputs:intensity` or a negative `inputs:color`
//! component. Non-physical: renderers clamp it, ignore the light, or subtract light,
//! each differently. Judged on the default value and every time sample; inf and nan
//! are non-finite-value's.

use serde_json::json;

use crate::facts::light_emission::format_number;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "negative-emission",
    category: Category::Emission,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a negative intensity or color component",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/negative-emission.md"),
};

pub struct NegativeEmission;

const CHANNELS: [&str; 3] = ["red", "green", "blue"];

impl Rule for NegativeEmission {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        for name in ["inputs:intensity", "inputs:color"] {
            for authored in light.authored_values(name) {
                // Read in place: nearly every value is non-negative, and copying each into
                // a vector was most of the rule's cost.
                let single: [f64; 1];
                let components;
                let values: &[f64] = match (&authored.value, authored.value.as_f64()) {
                    (_, Some(v)) => {
                        single = [v];
                        &single
                    }
                    (value, None) => match value.as_vector() {
                        Some(vector) => {
                            components = vector;
                            &components
                        }
                        None => &[],
                    },
                };
                let is_negative = |v: &f64| v.is_finite() && *v < 0.0;
                if !values.iter().any(is_negative) {
                    continue;
                }
                let negative: Vec<usize> = (0..values.len())
                    .filter(|&i| is_negative(&values[i]))
                    .collect();
                let source = authored.source;
                let at = source
                    .sample_time
                    .map_or(String::new(), |t| format!(" at time {t}"));
                let message = if values.len() == 1 {
                    format!("`{name}` is negative ({}){at}", format_number(values[0]))
                } else {
                    let channels: Vec<String> = negative
                        .iter()
                        .map(|&i| {
                            let channel = CHANNELS.get(i).copied().unwrap_or("component");
                            format!("{channel} {}", format_number(values[i]))
                        })
                        .collect();
                    format!("`{name}` is negative in {}{at}", channels.join(", "))
                };
                out.push(
                    Diagnostic::new(META, message, source.layer, source.span)
                        .prim(&prim.path)
                        .property(name)
                        .help("use non-negative values; to darken, lower intensity or exposure, and use a light filter to subtract light")
                        .data(json!({
                            "time": source.sample_time,
                            "value": values.iter().copied().map(crate::dump::number).collect::<Vec<_>>(),
                            "negative": negative,
                        })),
                );
            }
        }
    }
}
