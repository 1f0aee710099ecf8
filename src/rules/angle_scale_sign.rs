//! angle-scale-sign: the sign of `shaping:ies:angleScale` does not suit the way the IES
//! profile is aimed. Positive values scale about theta = 0 (a profile aimed down),
//! negative ones about theta = 180 degrees (aimed up); the wrong sign "translates" the
//! profile through the vertical angles instead of narrowing or broadening it.

use super::common::light_ies_file;
use crate::facts::ies_profiles::profile;
use crate::ies::Aim;
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity, at_time,
};
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "angle-scale-sign",
    category: Category::Shaping,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "IES angleScale sign does not match the profile's aim",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/angle-scale-sign.md"),
};

pub struct AngleScaleSign;

/// What a correctly signed scale of this magnitude does.
fn effect(magnitude: f64) -> &'static str {
    if magnitude < 1.0 {
        "narrow"
    } else if magnitude > 1.0 {
        "broaden"
    } else {
        "keep"
    }
}

impl Rule for AngleScaleSign {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        if !ctx.has_applied(id, "ShapingAPI") {
            return;
        }
        const ANGLE_SCALE: &str = "inputs:shaping:ies:angleScale";
        // Nothing authored is a scale of 0: nothing to check.
        if !light.may_author(ANGLE_SCALE) {
            return;
        }
        let scales = |value: &Value| value.as_f64().is_some_and(|s| s != 0.0);
        let values = light.authored_values_if(ANGLE_SCALE, scales);
        if !values.iter().any(|v| scales(&v.value)) {
            return;
        }
        let Some(file) = light_ies_file(ctx, light) else {
            return;
        };
        let Some(loaded) = profile(&file) else {
            return;
        };
        let Ok(profile) = loaded.as_ref() else {
            return;
        };
        let facts = profile.aim();
        let (wrong, aimed, peak) = match facts.aim {
            Aim::Down => (
                f64::is_sign_negative as fn(f64) -> bool,
                "down",
                facts.peak.angle_from_nadir,
            ),
            Aim::Up => (
                f64::is_sign_positive as fn(f64) -> bool,
                "up",
                facts.peak.angle_from_nadir,
            ),
            _ => return,
        };
        let prim = ctx.prim(id);
        for sample in values {
            let Some(scale) = sample.value.as_f64().filter(|s| *s != 0.0 && s.is_finite()) else {
                continue;
            };
            if !wrong(scale) {
                continue;
            }
            let corrected = -scale;
            out.push(
                Diagnostic::new(
                    META,
                    format!(
                        "the IES profile `{}` is aimed {aimed} (peak {peak:.1} deg from nadir) but angleScale is {scale}{}: it translates the profile through the vertical angles instead of scaling it",
                        file.asset_path,
                        at_time(sample.source.sample_time)
                    ),
                    sample.source.layer,
                    sample.source.span,
                )
                .prim(&prim.path)
                .property("inputs:shaping:ies:angleScale")
                .help(format!(
                    "use {corrected}: it will {} the beam about the profile's {} axis",
                    effect(corrected.abs()),
                    if aimed == "down" { "downward" } else { "upward" }
                ))
                .data(serde_json::json!({
                    "aim": aimed,
                    "peakAngleFromNadir": peak,
                    "downwardFraction": facts.downward_fraction,
                    "angleScale": scale,
                    "corrected": corrected,
                })),
            );
        }
    }
}
