//! negative-emission: a negative `inputs:intensity` or a negative `inputs:color`
//! component. Non-physical: renderers clamp it, ignore the light, or subtract light,
//! each differently. Judged on the default value and every time sample; inf and nan
//! are non-finite-value's.

use crate::facts::light_emission::{Time, format_number};
use crate::lint::{
    Category, Context, DataWriter, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta,
    Severity,
};
use crate::value::Value;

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

/// Negative and finite: inf and nan are non-finite-value's.
fn is_negative(v: &f64) -> bool {
    v.is_finite() && *v < 0.0
}

/// Whether the value is a number or vector the rule reports.
fn has_negative_component(value: &Value) -> bool {
    match value.as_f64() {
        Some(v) => is_negative(&v),
        None => value.as_vector().is_some_and(|c| c.iter().any(is_negative)),
    }
}

impl Rule for NegativeEmission {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        for name in ["inputs:intensity", "inputs:color"] {
            for authored in light.authored_values_if(name, has_negative_component) {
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
                if !values.iter().any(is_negative) {
                    continue;
                }
                let negative: Vec<usize> = (0..values.len())
                    .filter(|&i| is_negative(&values[i]))
                    .collect();
                let source = authored.source;
                let at = source
                    .sample_time
                    .map_or(Time::Default, Time::At)
                    .describe();
                // Concatenated and written directly, not formatted into a map.
                let message = if values.len() == 1 {
                    [
                        "`",
                        name,
                        "` is negative (",
                        &format_number(values[0]),
                        ")",
                        &at,
                    ]
                    .concat()
                } else {
                    let mut message = ["`", name, "` is negative in "].concat();
                    for (n, &i) in negative.iter().enumerate() {
                        let channel = CHANNELS.get(i).copied().unwrap_or("component");
                        let separator = if n == 0 { "" } else { ", " };
                        message.extend([separator, channel, " ", &format_number(values[i])]);
                    }
                    message.push_str(&at);
                    message
                };
                let mut data = DataWriter::default();
                data.value("negative", &negative)
                    .value("time", &source.sample_time)
                    .numbers("value", values);
                out.push(Diagnostic::new(META, message, source.layer, source.span)
                    .prim(&prim.path)
                    .property(name)
                    .help("use non-negative values; to darken, lower intensity or exposure, and use a light filter to subtract light").written_data(data));
            }
        }
    }
}
