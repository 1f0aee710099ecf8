//! color-temperature-out-of-range: `inputs:enableColorTemperature` is on and
//! `inputs:colorTemperature` lies outside the schema's 1000..10000 K, which usd-core's
//! `UsdLuxBlackbodyTemperatureAsRgb` clamps to: 500 K renders as 1000 K, 20000 K as
//! 10000 K. Each authored value (default and every sample) is judged with the enable
//! flag at its own time; inf and nan are non-finite-value's.

use crate::facts::emission::blackbody::{BlackbodyMethod, KELVIN_RANGE, blackbody_rgb};
use crate::facts::light_emission::{Time, format_number, input_at};
use crate::lint::{
    Category, Context, DataWriter, Diagnostic, FindingProperty, FixAvailability, Light, Needs,
    Rule, RuleMeta, Severity,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "color-temperature-out-of-range",
    category: Category::Emission,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a color temperature outside 1000..10000 K, which usd-core clamps",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/color-temperature-out-of-range.md"),
};

pub struct ColorTemperatureOutOfRange;

impl Rule for ColorTemperatureOutOfRange {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        const NAME: &str = "inputs:colorTemperature";
        let (low, high) = (f64::from(KELVIN_RANGE.0), f64::from(KELVIN_RANGE.1));
        let id = light.id;
        let prim = ctx.prim(id);
        let outside = |kelvin: f64| kelvin.is_finite() && !(low..=high).contains(&kelvin);
        let reported = |value: &Value| value.as_f64().is_some_and(outside);
        for authored in light.authored_values_if(NAME, reported) {
            let Some(kelvin) = authored.value.as_f64() else {
                continue;
            };
            if !outside(kelvin) {
                continue;
            }
            let source = authored.source;
            let time = source.sample_time.map_or(Time::Default, Time::At);
            let enabled = input_at(
                ctx.stage,
                ctx.definition(id),
                id,
                "inputs:enableColorTemperature",
                time,
                Value::as_bool,
            )
            .is_some_and(|input| input.value);
            if !enabled {
                continue;
            }
            let clamped = kelvin.clamp(low, high);
            let rgb = blackbody_rgb(kelvin as f32, BlackbodyMethod::UsdCoreSpline);
            // The range written once for message and help, and the data written directly,
            // not through a map: a layer of many warm or cold lights has a finding each.
            let (low_text, high_text) = (format_number(low), format_number(high));
            let message = [
                "`",
                NAME,
                "` ",
                &format_number(kelvin),
                " K is outside ",
                &low_text,
                "..",
                &high_text,
                " K; usd-core clamps it to ",
                &format_number(clamped),
                " K",
                &time.describe(),
            ]
            .concat();
            let help = [
                "author a temperature in ",
                &low_text,
                "..",
                &high_text,
                " K (candle flame ~1900 K, tungsten ~3200 K, daylight ~6500 K); tint further with `inputs:color`",
            ]
            .concat();
            let mut data = DataWriter::default();
            data.value("clamped", &clamped)
                .value("kelvin", &kelvin)
                .value("rgb", &rgb)
                .value("time", &source.sample_time);
            out.push(
                Diagnostic::new(META, message, source.layer, source.span)
                    .prim(&prim.path)
                    .property(FindingProperty::Constant(&NAME))
                    .help(help)
                    .written_data(data),
            );
        }
    }
}
