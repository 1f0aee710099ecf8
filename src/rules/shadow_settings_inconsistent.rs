//! shadow-settings-inconsistent: ShadowAPI settings that contradict each other: a
//! `inputs:shadow:falloff` longer than `inputs:shadow:distance` (the schema says the
//! falloff zone cannot exceed it), a falloff with no distance limit to fall off to,
//! or an authored `inputs:shadow:falloffGamma` without both (the schema says it
//! requires them). Only lights with ShadowAPI applied; values at the default time
//! and every sample time, with the schema's fallbacks (-1: no limit, no falloff).

use super::common::{ReportedSpans, light_input_at, light_sample_times};
use crate::facts::light_emission::{Input, Time, format_number, value_at};
use crate::lint::{
    Category, Context, DataWriter, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta,
    Severity,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "shadow-settings-inconsistent",
    category: Category::Emission,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "shadow falloff, distance and gamma that contradict each other",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/shadow-settings-inconsistent.md"),
};

pub struct ShadowSettingsInconsistent;

const DISTANCE: &str = "inputs:shadow:distance";
const FALLOFF: &str = "inputs:shadow:falloff";
const GAMMA: &str = "inputs:shadow:falloffGamma";

/// Written out rather than formatted from the names: every finding carries it.
const HELP: &str = "use 0 < `inputs:shadow:falloff` <= `inputs:shadow:distance` for a fading shadow edge; otherwise remove the falloff settings";

/// The problem at one time: message, the input to point at, its name.
fn problem(
    distance: &Input<f64>,
    falloff: &Input<f64>,
    gamma: &Input<f64>,
) -> Option<(String, Input<f64>, &'static str)> {
    let (d, f) = (distance.value, falloff.value);
    if f > 0.0 && d > 0.0 && f > d {
        return Some((
            [
                "`",
                FALLOFF,
                "` (",
                &format_number(f),
                ") exceeds `",
                DISTANCE,
                "` (",
                &format_number(d),
                "), but the falloff zone lies within the distance",
            ]
            .concat(),
            falloff.clone(),
            FALLOFF,
        ));
    }
    if f > 0.0 && d <= 0.0 && falloff.source.is_some() {
        return Some((
            [
                "`",
                FALLOFF,
                "` has no effect while `",
                DISTANCE,
                "` sets no limit",
            ]
            .concat(),
            falloff.clone(),
            FALLOFF,
        ));
    }
    if gamma.source.is_some() && (d <= 0.0 || f <= 0.0) {
        let missing = if d <= 0.0 { DISTANCE } else { FALLOFF };
        return Some((
            [
                "`",
                GAMMA,
                "` has no effect without a positive `",
                missing,
                "`",
            ]
            .concat(),
            gamma.clone(),
            GAMMA,
        ));
    }
    None
}

impl Rule for ShadowSettingsInconsistent {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        if !ctx.has_applied(id, "ShadowAPI") {
            return;
        }
        let prim = ctx.prim(id);
        // Each input's sample times read once, for the times to judge and for whether one
        // is only animated.
        let names = [DISTANCE, FALLOFF, GAMMA];
        let sampled = names.map(|name| light_sample_times(ctx, light, name));
        let mut times: Vec<f64> = sampled
            .iter()
            .flatten()
            .copied()
            .filter(|t| t.is_finite())
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut reported = ReportedSpans::default();
        // Get(Default) of an attribute that is only animated is its fallback, which no
        // render at a frame uses: then the default time is not judged.
        let animated_only = names.iter().zip(&sampled).any(|(name, times)| {
            !times.is_empty() && value_at(ctx.stage, prim, name, Time::Default).is_none()
        });
        let default = (!animated_only).then_some(Time::Default);
        for time in default.into_iter().chain(times.into_iter().map(Time::At)) {
            let read = |name| light_input_at(ctx, light, name, time, Value::as_f64);
            let (Some(distance), Some(falloff), Some(gamma)) =
                (read(DISTANCE), read(FALLOFF), read(GAMMA))
            else {
                continue;
            };
            let Some((message, culprit, name)) = problem(&distance, &falloff, &gamma) else {
                continue;
            };
            let Some((layer, span)) = reported.first_site(ctx, id, culprit.source) else {
                continue;
            };
            // Written directly, not through a map: a layer of many shadowed lights can have
            // a finding at each sample time of each.
            let mut data = DataWriter::default();
            data.number("distance", distance.value)
                .number("falloff", falloff.value)
                .number("falloffGamma", gamma.value)
                .value("time", &time.stage_time());
            out.push(
                Diagnostic::new(META, message + &time.describe(), layer, span)
                    .prim(&prim.path)
                    .property(name)
                    .help(HELP)
                    .written_data(data),
            );
        }
    }
}
