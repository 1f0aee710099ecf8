//! non-finite-value: a light input whose value is inf or nan, including a literal that
//! is finite as text but overflows its type on reading (`3.5e38` in a `float`).
//!
//! Every `inputs:*` attribute of a light is judged on its default value and on every
//! time sample that can answer (see [`authored_values`]). An overflow is told apart
//! from an authored `inf` by quoting the authored text, which the reader keeps: a
//! component whose text does not spell `inf` / `nan` but whose value is non-finite
//! was rounded there.

use serde_json::json;

use super::common::authored_slots;
use crate::compose::Prim;
use crate::facts::light_emission::{authored_values, format_number};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};
use crate::usda::model::AuthoredValue;
use crate::value::{Precision, Value};

pub const META: &RuleMeta = &RuleMeta {
    id: "non-finite-value",
    category: Category::Emission,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a light input is inf or nan",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/non-finite-value.md"),
};

pub struct NonFiniteValue;

/// The components of a value, with its width (None for non-real values).
fn components(value: &Value) -> Option<(Vec<f64>, Precision)> {
    match value {
        Value::Real(v, precision) => Some((vec![*v], *precision)),
        _ => value
            .vector_components()
            .map(|(items, precision)| (items.to_vec(), precision)),
    }
}

fn has_non_finite_component(value: &Value) -> bool {
    match value {
        Value::Real(v, _) => !v.is_finite(),
        _ => value
            .vector_components()
            .is_some_and(|(items, _)| items.iter().any(|c| !c.is_finite())),
    }
}

/// Whether any opinion of the prim authors an `inputs:*` real or vector that is not
/// finite: nearly every light authors none, and then no value of it is resolved (each
/// resolution clones the value) to find nothing. Large arrays are left unparsed: they
/// are neither reals nor vectors.
fn authors_non_finite_input(prim: &Prim) -> bool {
    prim.opinions
        .iter()
        .flat_map(|opinion| &opinion.spec.properties)
        .filter(|spec| spec.name().starts_with("inputs:"))
        .flat_map(authored_slots)
        .any(|value| matches!(value, AuthoredValue::Value(v) if has_non_finite_component(v)))
}

/// The text of component `index` of a literal such as `(1, 3.5e38, 1)`.
fn component_text(text: &str, index: usize) -> &str {
    let inner = text.trim().trim_start_matches('(').trim_end_matches(')');
    inner.split(',').nth(index).unwrap_or(inner).trim()
}

fn precision_name(precision: Precision) -> &'static str {
    match precision {
        Precision::Half => "half",
        Precision::Float => "float",
        Precision::Double => "double",
    }
}

impl Rule for NonFiniteValue {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        if !authors_non_finite_input(prim) {
            return;
        }
        for name in ctx.stage.property_names(prim) {
            if !name.starts_with("inputs:") {
                continue;
            }
            for authored in authored_values(ctx.stage, prim, name) {
                let Some((values, precision)) = components(&authored.value) else {
                    continue;
                };
                let bad: Vec<usize> = (0..values.len())
                    .filter(|&i| !values[i].is_finite())
                    .collect();
                let Some(&index) = bad.first() else {
                    continue;
                };
                let source = authored.source;
                let layer_text = &ctx.stage.layers.get(source.layer).text;
                let text = layer_text.get(source.span.range()).unwrap_or_default();
                let literal = component_text(text, index);
                let value = values[index];
                let at = source
                    .sample_time
                    .map_or(String::new(), |t| format!(" at time {t}"));
                let spelled = literal.contains("inf") || literal.contains("nan");
                let (message, help) = if spelled {
                    let parts: Vec<String> = bad
                        .iter()
                        .map(|&i| {
                            let shown = format_number(values[i]);
                            if values.len() > 1 {
                                format!("component {i} is {shown}")
                            } else {
                                format!("is {shown}")
                            }
                        })
                        .collect();
                    (
                        format!("`{name}` {}{at}", parts.join(", ")),
                        "author a finite value: inf and nan spread through every pixel the light reaches".to_string(),
                    )
                } else {
                    let width = precision_name(precision);
                    (
                        format!(
                            "`{name}` = {literal} overflows {width} and reads as {}{at}",
                            format_number(value)
                        ),
                        format!(
                            "a {width} holds at most {}: author a smaller value (for brightness, raise `inputs:exposure` instead)",
                            max_of(precision)
                        ),
                    )
                };
                out.push(
                    Diagnostic::new(META, message, source.layer, source.span)
                        .prim(&prim.path)
                        .property(name)
                        .help(help)
                        .data(json!({
                            "time": source.sample_time,
                            "components": bad,
                            "text": literal,
                            "value": values.iter().copied().map(crate::dump::number).collect::<Vec<_>>(),
                            "precision": precision_name(precision),
                        })),
                );
            }
        }
    }
}

fn max_of(precision: Precision) -> &'static str {
    match precision {
        Precision::Half => "65504",
        Precision::Float => "3.4028235e38",
        Precision::Double => "1.7976931348623157e308",
    }
}
