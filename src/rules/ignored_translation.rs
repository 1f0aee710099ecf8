//! ignored-translation: a DistantLight, DomeLight or DomeLight_1 whose own xformOps
//! translate it. Such lights are infinitely far away: only their orientation reaches
//! the render, so the translation only moves a viewport gizmo and suggests the
//! author expected it to do more. (A parent's translation is not reported: moving a
//! whole rig is the rig's business. PortalLight is positional and not reported.)
//!
//! Judged at the default time and at every sample time of the light's own ops.

use crate::facts::light_emission::{
    Family, Source, Time, format_number, found_at, sample_times, value_in_place, xform_op_order,
};
use crate::facts::xform::{XformOpKind, XformOpName, local_transform};
use crate::lint::{
    Category, Context, DataWriter, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta,
    Severity,
};
use crate::source::Span;
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "ignored-translation",
    category: Category::Emission,
    severity: Severity::Info,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a translation on a distant or dome light, which lighting ignores",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/ignored-translation.md"),
};

pub struct IgnoredTranslation;

/// The ops whose values can translate: only these are read.
fn may_translate(kind: XformOpKind) -> bool {
    matches!(
        kind,
        XformOpKind::Translate
            | XformOpKind::TranslateX
            | XformOpKind::TranslateY
            | XformOpKind::TranslateZ
            | XformOpKind::Transform
    )
}

/// Whether an op's value moves the origin (None: not a translating op, or no value).
fn translates(kind: XformOpKind, value: &Value) -> Option<bool> {
    match kind {
        XformOpKind::Translate => Some(value.as_vector()?.iter().any(|v| *v != 0.0)),
        XformOpKind::TranslateX | XformOpKind::TranslateY | XformOpKind::TranslateZ => {
            Some(value.as_f64()? != 0.0)
        }
        // Gf's row 3 holds the translation.
        XformOpKind::Transform => Some(value.as_vector()?.get(12..15)?.iter().any(|v| *v != 0.0)),
        _ => None,
    }
}

/// The first op that translates, or else the xformOpOrder itself.
fn site(ctx: &Context, id: usize, order: &[&str], time: Time) -> Option<(Source, String)> {
    let prim = ctx.prim(id);
    for entry in order {
        let name = XformOpName::parse(entry);
        let Some(kind) = name.kind.filter(|&kind| may_translate(kind)) else {
            continue;
        };
        // Read in place: only the source is kept.
        if let Some(found) = found_at(ctx.stage, prim, name.attribute, time)
            && translates(kind, &found.value) == Some(true)
        {
            return Some((found.source, name.attribute.to_string()));
        }
    }
    found_at(ctx.stage, prim, "xformOpOrder", Time::Default)
        .map(|f| (f.source, "xformOpOrder".into()))
}

impl Rule for IgnoredTranslation {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        // The family (known already) rules out most lights without the type tests.
        if !matches!(light.family(), Family::Distant | Family::Dome) {
            return;
        }
        let is = |base: &str| ctx.is_a(id, base);
        let kind = if is("DistantLight") {
            "DistantLight"
        } else if is("DomeLight") || is("DomeLight_1") {
            "dome light"
        } else {
            return;
        };
        // The order is read at the default time for every time, as usd-core reads it.
        let order_value = xform_op_order(ctx.stage, prim);
        let order = order_value.entries();
        let mut times = Vec::new();
        for &entry in &order {
            times.extend(sample_times(
                ctx.stage,
                prim,
                XformOpName::parse(entry).attribute,
            ));
        }
        times.retain(|t| t.is_finite());
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut reported: Vec<Span> = Vec::new();
        for time in std::iter::once(Time::Default).chain(times.into_iter().map(Time::At)) {
            let local = local_transform(&order, |name: &str| {
                value_in_place(ctx.stage, prim, name, time)
            });
            let translation = local.matrix.w_axis.truncate();
            if translation == glam::DVec3::ZERO {
                continue;
            }
            let Some((source, property)) = site(ctx, id, &order, time) else {
                continue;
            };
            if reported.contains(&source.span) {
                continue;
            }
            reported.push(source.span);
            // Concatenated and written directly, not formatted into a map: a layer of many
            // translated distant lights has a finding each.
            let [x, y, z] = translation.to_array().map(format_number);
            let message = [
                "translation (",
                &x,
                ", ",
                &y,
                ", ",
                &z,
                ") on a ",
                kind,
                " is ignored for lighting",
                &time.describe(),
            ]
            .concat();
            let mut data = DataWriter::default();
            data.value("time", &time.stage_time())
                .numbers("translation", &translation.to_array());
            out.push(Diagnostic::new(META, message, source.layer, source.span)
                .prim(&prim.path)
                .property(&property)
                .help("only the orientation of an infinitely distant light matters: remove the translate op, or move the light with its parent if the gizmo's place matters").written_data(data));
        }
    }
}
