//! legacy-input-name: a light attribute with a UsdLux name from before the `inputs:`
//! namespace (`float intensity`, `color3f color`, `float shaping:cone:angle`). UsdLux
//! renamed them in 21.05; current usd-core and renderers read only `inputs:intensity`, so
//! the old attribute is ignored and the light keeps its fallback. An old name is any
//! `NAME` for which the light's prim definition, or a UsdLux API schema, defines
//! `inputs:NAME` while the prim definition has no `NAME` of its own.
//!
//! The fix renames the spec (only its name changes). It is safe when nothing else on the
//! prim authors `inputs:NAME`; unsafe when another layer does (the renamed value then takes
//! part in value resolution against it); absent when the same spec authors both, or the
//! attribute is declared in more than one statement (`.timeSamples`, `.connect`).

use std::collections::HashSet;
use std::hash::BuildHasherDefault;
use std::sync::OnceLock;

use crate::lint::{
    AuthoredPrim, Category, Context, Diagnostic, Edit, Fix, FixAvailability, Needs, Rule, RuleMeta,
    Severity,
};
use crate::rules::schema_support::{Reported, first_per_site};
use crate::schema::{NameFilter, SchemaKind, SchemaRegistry};
use crate::usda::model::PropertySpec;
use crate::usda::names::NameHasher;

pub const META: &RuleMeta = &RuleMeta {
    id: "legacy-input-name",
    category: Category::Schema,
    severity: Severity::Warning,
    fix: FixAvailability::Safe,
    usd_core: None,
    summary: "a light attribute with a pre-`inputs:` UsdLux name, ignored today",
    needs: Needs::EachPrim,
    options: &[],
    doc: include_str!("../../rules/legacy-input-name.md"),
};

pub struct LegacyInputName;

const INPUTS: &str = "inputs:";

/// Whether every part of the spec was read from its one statement, so renaming the name
/// span renames the whole attribute. A spec merged from several statements (a default and
/// a `.timeSamples`, a `.connect`) keeps only the first statement's name span.
fn declared_once(spec: &PropertySpec) -> bool {
    let inside =
        |part: crate::source::Span| spec.span.start <= part.start && part.end <= spec.span.end;
    if !spec.is_attribute() {
        return false;
    }
    spec.default().is_none_or(|slot| inside(slot.span))
        && spec
            .time_samples()
            .is_none_or(|samples| inside(samples.span))
        && spec
            .connections()
            .is_none_or(|op| op.edits.iter().all(|edit| inside(edit.span)))
        && spec.fields().entries.iter().all(|field| inside(field.span))
}

/// The inputs UsdLux's single-apply API schemas define, keyed by the name after `inputs:`
/// so an authored name is looked up as it is.
struct LuxApiInputs {
    names: HashSet<String, BuildHasherDefault<NameHasher>>,
    /// The same names: most names asked about are none of them.
    filter: NameFilter,
}

/// Fixed data of the embedded registry: made once per run, not once per stage.
fn lux_api_inputs() -> &'static LuxApiInputs {
    static INPUTS_BY_NAME: OnceLock<LuxApiInputs> = OnceLock::new();
    INPUTS_BY_NAME.get_or_init(|| {
        let registry = SchemaRegistry::get();
        let names: HashSet<String, BuildHasherDefault<NameHasher>> = registry
            .schemas()
            .filter(|s| s.kind.is_applied_api() && s.kind != SchemaKind::MultipleApplyApi)
            .filter(|s| s.is_lux())
            .filter_map(|s| registry.schema_definition(&s.name))
            .flat_map(|d| {
                d.property_names()
                    .filter_map(|n| n.strip_prefix(INPUTS))
                    .map(str::to_owned)
                    .collect::<Vec<_>>()
            })
            .collect();
        let filter = NameFilter::of(names.iter().map(String::as_str));
        LuxApiInputs { names, filter }
    })
}

impl Rule for LegacyInputName {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_prims(&self, ctx: &Context, prims: &[AuthoredPrim], out: &mut Vec<Diagnostic>) {
        let stage = ctx.stage;
        let lux_api_inputs = lux_api_inputs();
        // Every property name of every light is tried with the prefix: one buffer, not a
        // format per name.
        let mut prefixed = String::from(INPUTS);
        let mut reported = Reported::default();
        for authored in prims.iter().filter(|authored| authored.is_light) {
            let (id, prim) = (authored.id, authored.prim);
            let definition = ctx.definition(id);
            for (name, specs, defined) in authored.properties() {
                if name.starts_with(INPUTS) || defined.is_some() {
                    continue;
                }
                // Most such names (transform ops) have no `inputs:` spelling anywhere: the
                // filters say so without a lookup or the prefixed name.
                if !definition.may_define_input(name) && !lux_api_inputs.filter.may_hold(name) {
                    continue;
                }
                prefixed.truncate(INPUTS.len());
                prefixed.push_str(name);
                if !lux_api_inputs.names.contains(name) && definition.property(&prefixed).is_none()
                {
                    continue;
                }
                let new_name = prefixed.clone();
                let renamed = stage.property(prim, &new_name);
                for &(opinion, spec) in specs.iter() {
                    if !spec.is_attribute() {
                        continue;
                    }
                    let layer = prim.opinions[opinion].layer;
                    if !reported.first(layer, spec.name_span()) {
                        continue;
                    }
                    let also_authored = renamed.as_ref().map(|r| {
                        (
                            r.specs.iter().any(|(o, _)| *o == opinion),
                            r.specs.iter().find(|(o, _)| *o != opinion),
                        )
                    });
                    let rename = format!("rename it to `{new_name}`");
                    let (applicability, help) = match also_authored {
                        _ if !declared_once(spec) => (
                            None,
                            format!("rename every statement of `{name}` to `{new_name}`"),
                        ),
                        Some((true, _)) => (
                            None,
                            format!(
                                "this spec authors `{new_name}` too: keep the value you mean there and delete `{name}`"
                            ),
                        ),
                        Some((false, Some(_))) => (Some(FixAvailability::Unsafe), rename),
                        _ => (Some(FixAvailability::Safe), rename),
                    };
                    let mut diagnostic = Diagnostic::new(
                        META,
                        format!(
                            "`{name}` is a UsdLux name from before `inputs:`; renderers ignore it"
                        ),
                        layer,
                        spec.name_span(),
                    )
                    .prim(&prim.path)
                    .property(name);
                    if let Some(&(other, other_spec)) = also_authored.and_then(|(_, o)| o) {
                        diagnostic = diagnostic.label(
                            prim.opinions[other].layer,
                            other_spec.name_span(),
                            format!("`{new_name}` is authored here too"),
                        );
                    }
                    diagnostic = diagnostic.help(help);
                    if let Some(applicability) = applicability {
                        diagnostic = diagnostic.fix(Fix {
                            applicability,
                            message: format!("rename `{name}` to `{new_name}`"),
                            edits: vec![Edit {
                                layer,
                                span: spec.name_span(),
                                replacement: new_name.clone(),
                            }],
                        });
                    }
                    out.push(diagnostic);
                }
            }
        }
    }

    fn merge_chunks(&self, chunks: &mut [Vec<Diagnostic>]) {
        first_per_site(chunks);
    }
}
