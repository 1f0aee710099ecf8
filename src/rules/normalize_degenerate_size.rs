//! normalize-degenerate-size: `inputs:normalize` is on but the light's world-space
//! size is 0 (a zero radius, width, height or length, a transform that scales an axis
//! to 0, a mesh light without faces), so the luminance is divided by zero; or a mesh
//! light's topology is broken, so its area cannot be computed at all.
//!
//! Judged at the default time and every sample time. Lights that ignore normalize
//! (the dome family, unsized lights) and DistantLight (an angle of 0 gives a size
//! factor of 1) never fire.

use super::common::ReportedSpans;
use crate::facts::emission::Factor;
use crate::facts::light_emission::{Evaluation, ShapeInputs};
use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta, Severity,
};

pub const META: &RuleMeta = &RuleMeta {
    id: "normalize-degenerate-size",
    category: Category::Emission,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "normalize divides by a world-space size of 0",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/normalize-degenerate-size.md"),
};

pub struct NormalizeDegenerateSize;

/// Why the size is zero (or unknown), and the authored size input to label.
fn cause(evaluation: &Evaluation) -> Option<(String, Option<&'static str>)> {
    let inputs = &evaluation.inputs;
    if !inputs.normalize.value {
        return None;
    }
    let emission = match &evaluation.emission {
        Err(error) => return Some((format!("the mesh topology is broken: {error}"), None)),
        Ok(emission) => emission,
    };
    if emission.size_factor != 0.0 {
        return None;
    }
    if let Some((name, _)) = inputs
        .size_inputs()
        .into_iter()
        .find(|(_, input)| input.value == 0.0)
    {
        return Some((format!("`{name}` is 0"), Some(name)));
    }
    let reason = match (&inputs.shape, &emission.mesh) {
        (ShapeInputs::Mesh(Some(mesh)), _) if mesh.face_vertex_counts.value.is_empty() => {
            "the mesh has no faces".to_string()
        }
        (ShapeInputs::Mesh(_), Some(area)) if area.degenerate_faces > 0 => {
            format!("all {} faces have zero area", area.degenerate_faces)
        }
        _ => "the world transform scales it to zero".to_string(),
    };
    Some((reason, None))
}

impl Rule for NormalizeDegenerateSize {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        let prim = ctx.prim(id);
        let mut reported = ReportedSpans::default();
        for evaluation in light.emissions() {
            let Some((reason, size_name)) = cause(evaluation) else {
                continue;
            };
            let inputs = &evaluation.inputs;
            let Some((layer, span)) = reported.first_site(ctx, id, inputs.normalize.source) else {
                continue;
            };
            let message = if evaluation.emission.is_err() {
                format!("`inputs:normalize` needs the mesh area, but {reason}")
            } else {
                format!("`inputs:normalize` divides by a world-space size of 0: {reason}")
            };
            let mut d = Diagnostic::new(
                META,
                format!("{message}{}", inputs.time.describe()),
                layer,
                span,
            )
            .prim(&prim.path)
            .property("inputs:normalize")
            .help("give the light a non-zero size (and faces, for a mesh light), or turn normalize off")
            .data(evaluation.data(Some(Factor::SizeFactor)));
            let size_source = size_name.and_then(|name| {
                inputs
                    .size_inputs()
                    .into_iter()
                    .find(|(n, _)| *n == name)
                    .and_then(|(_, input)| input.source)
            });
            if let (Some(name), Some(source)) = (size_name, size_source) {
                d = d.label(source.layer, source.span, format!("`{name}` is 0 here"));
            }
            out.push(d);
        }
    }
}
