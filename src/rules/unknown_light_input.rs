//! unknown-light-input: an `inputs:NAME` on a light or light filter that none of its
//! schemas defines and that is not in a renderer's namespace (`inputs:intensty`). No
//! renderer reads it, so the setting silently does nothing. The nearest defined input is
//! suggested.
//!
//! Left alone: inputs some API schema defines (ShapingAPI's, ShadowAPI's: a missing
//! `apiSchemas` entry is api-not-applied's business), PluginLight / PluginLightFilter and
//! prims with an authored `light:shaderId` / `lightFilter:shaderId` (any render context),
//! whose inputs come from a shader definition luxlint does not have.

use std::collections::HashSet;
use std::hash::BuildHasherDefault;
use std::sync::OnceLock;

use crate::lint::{
    AuthoredPrim, Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::rules::schema_support::{Reported, first_per_site, nearest};
use crate::schema::{INSTANCE_NAME_PLACEHOLDER, SchemaRegistry};
use crate::usda::names::NameHasher;

pub const META: &RuleMeta = &RuleMeta {
    id: "unknown-light-input",
    category: Category::Schema,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "an inputs: attribute on a light that no schema defines",
    needs: Needs::EachPrim,
    options: &["namespaces"],
    doc: include_str!("../../rules/unknown-light-input.md"),
};

pub struct UnknownLightInput;

/// Renderer namespaces under `inputs:` (`inputs:ri:intensityNearDist`): RenderMan, Karma,
/// Arnold, Cycles, Omniverse RTX, V-Ray, Redshift, Octane, MoonRay, 3Delight. The option
/// `namespaces` adds more.
pub const RENDERER_NAMESPACES: &[&str] = &[
    "ri", "karma", "arnold", "ai", "cycles", "omni", "rtx", "vray", "redshift", "octane",
    "moonray", "nsi",
];

/// Every property an applied API schema defines (instance templates left out), and its
/// `inputs:` ones sorted, which suggestions may also name (`inputs:shaping:*`). Fixed data
/// of the embedded registry: made once per run, not once per stage (a directory of small
/// layers paid a sixth of its instructions for it).
struct ApiProperties {
    /// Keyed with the reader's fast name hash: fixed data, asked for every unknown input.
    names: HashSet<String, BuildHasherDefault<NameHasher>>,
    inputs: Vec<String>,
}

impl ApiProperties {
    fn get() -> &'static ApiProperties {
        static API: OnceLock<ApiProperties> = OnceLock::new();
        API.get_or_init(|| {
            let registry = SchemaRegistry::get();
            let names: HashSet<String, BuildHasherDefault<NameHasher>> = registry
                .api_schema_names()
                .filter_map(|name| registry.schema_definition(name))
                .flat_map(|definition| {
                    definition
                        .property_names()
                        .filter(|name| !name.contains(INSTANCE_NAME_PLACEHOLDER))
                        .map(str::to_owned)
                        .collect::<Vec<_>>()
                })
                .collect();
            let mut inputs: Vec<String> = names
                .iter()
                .filter(|name| name.starts_with("inputs:"))
                .cloned()
                .collect();
            inputs.sort_unstable();
            ApiProperties { names, inputs }
        })
    }
}

/// The shader-id attributes whose authoring hands a light's inputs to a shader definition.
fn names_a_shader(property: &str) -> bool {
    property == "light:shaderId"
        || property == "lightFilter:shaderId"
        || property.ends_with(":light:shaderId")
        || property.ends_with(":lightFilter:shaderId")
}

impl Rule for UnknownLightInput {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_prims(&self, ctx: &Context, prims: &[AuthoredPrim], out: &mut Vec<Diagnostic>) {
        let mut namespaces: Vec<&str> = RENDERER_NAMESPACES.to_vec();
        if let Some(extra) = ctx.option(META.id, "namespaces").and_then(|v| v.as_array()) {
            namespaces.extend(extra.iter().filter_map(|v| v.as_str()));
        }
        let api = ApiProperties::get();
        let mut reported = Reported::default();
        for authored in prims {
            let (id, prim) = (authored.id, authored.prim);
            // Asked of lights only when an input is reported.
            let is_filter = || ctx.is_a(id, "LightFilter");
            if !(authored.is_light || is_filter())
                || ctx.is_a(id, "PluginLight")
                || ctx.is_a(id, "PluginLightFilter")
            {
                continue;
            }
            // Asked at the first unknown input: most lights have none.
            let mut hands_inputs_to_a_shader = None;
            let definition = ctx.definition(id);
            for (name, specs, defined) in authored.properties() {
                let Some(input) = name.strip_prefix("inputs:") else {
                    continue;
                };
                if defined.is_some() || api.names.contains(name) {
                    continue;
                }
                // Only inputs no schema defines are looked for in a renderer's namespace.
                if let Some((namespace, _)) = input.split_once(':')
                    && namespaces.contains(&namespace)
                {
                    continue;
                }
                if *hands_inputs_to_a_shader.get_or_insert_with(|| {
                    authored.properties().any(|(name, ..)| names_a_shader(name))
                }) {
                    break;
                }
                let Some(&(opinion, spec)) = specs.first() else {
                    continue;
                };
                let layer = prim.opinions[opinion].layer;
                if !reported.first(layer, spec.name_span()) {
                    continue;
                }
                let defined_inputs = definition
                    .property_names()
                    .filter(|n| n.starts_with("inputs:"));
                let suggestion = nearest(
                    name,
                    defined_inputs.chain(api.inputs.iter().map(String::as_str)),
                );
                let kind = if is_filter() { "light filter" } else { "light" };
                let help = match suggestion {
                    Some(suggestion) => format!("did you mean `{suggestion}`?"),
                    None => format!(
                        "no renderer reads it; put renderer-specific inputs in the renderer's namespace (`inputs:ri:{input}`)"
                    ),
                };
                out.push(
                    Diagnostic::new(
                        META,
                        format!("no schema of this {kind} defines `{name}`"),
                        layer,
                        spec.name_span(),
                    )
                    .prim(&prim.path)
                    .property(name)
                    .help(help),
                );
            }
        }
    }

    fn merge_chunks(&self, chunks: &mut [Vec<Diagnostic>]) {
        first_per_site(chunks);
    }
}
