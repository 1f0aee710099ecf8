//! color-temperature-disabled: `inputs:colorTemperature` is authored with a value other
//! than its fallback while `inputs:enableColorTemperature` is off at that time, so
//! the temperature has no effect. Reported once per light, at the first such value
//! (default first, then samples in time order).

use serde_json::json;

use crate::facts::light_emission::{Time, format_number, input_at};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "color-temperature-disabled",
    category: Category::Emission,
    severity: Severity::Info,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a color temperature is authored but not enabled",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/color-temperature-disabled.md"),
};

pub struct ColorTemperatureDisabled;

const NAME: &str = "inputs:colorTemperature";
const ENABLE: &str = "inputs:enableColorTemperature";

impl Rule for ColorTemperatureDisabled {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        let definition = ctx.definition(id);
        let fallback = definition
            .property(NAME)
            .and_then(|d| d.fallback())
            .and_then(Value::as_f64);
        let first = light
            .authored_values(NAME)
            .into_iter()
            .find_map(|authored| {
                let kelvin = authored.value.as_f64()?;
                if Some(kelvin) == fallback {
                    return None;
                }
                let time = authored.source.sample_time.map_or(Time::Default, Time::At);
                let enable = input_at(
                    ctx.stage,
                    ctx.definition(id),
                    id,
                    ENABLE,
                    time,
                    Value::as_bool,
                )?;
                (!enable.value).then_some((authored.source, kelvin, time))
            });
        let Some((source, kelvin, time)) = first else {
            return;
        };
        out.push(
            Diagnostic::new(
                META,
                format!(
                    "`{NAME}` is {} K but `{ENABLE}` is off{}, so it has no effect",
                    format_number(kelvin),
                    time.describe()
                ),
                source.layer,
                source.span,
            )
            .prim(&prim.path)
            .property(NAME)
            .help(format!(
                "author `bool {ENABLE} = true` to use the temperature, or remove it"
            ))
            .data(json!({"time": source.sample_time, "kelvin": kelvin})),
        );
    }
}
