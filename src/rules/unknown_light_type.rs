//! unknown-light-type: a prim type name no schema defines that looks like a UsdLux light
//! type: a case or typo variant (`Rectlight`, `DomeLight2`), the C++ class name
//! (`UsdLuxRectLight`), or another package's name for a UsdLux light (`SpotLight`).
//! usd-core gives such a prim no schema at all: no LightAPI, so renderers see no light.
//! Unknown types that are not that close (`PxrAovLight`, `ArnoldSkydomeLight`, `MyProp`)
//! are plugin or pipeline types, not this rule's business.

use std::sync::OnceLock;

use crate::lint::{
    Category, Context, Diagnostic, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::rules::schema_support::{Reported, nearest};
use crate::schema::{SchemaKind, SchemaRegistry};
use crate::usda::names::same_short_text;
use crate::value::Value;

pub const META: &RuleMeta = &RuleMeta {
    id: "unknown-light-type",
    category: Category::Schema,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a prim type that is not a schema but looks like a UsdLux light type",
    needs: Needs::AllPrims,
    options: &[],
    doc: include_str!("../../rules/unknown-light-type.md"),
};

pub struct UnknownLightType;

/// Names other packages (Maya, Houdini, Blender, glTF, FBX) give lights, compared
/// case-insensitively, with the UsdLux type to use and how.
const FOREIGN_LIGHT_NAMES: &[(&str, &str, &str)] = &[
    (
        "SpotLight",
        "SphereLight",
        "with ShapingAPI (inputs:shaping:cone:angle)",
    ),
    (
        "PointLight",
        "SphereLight",
        "(inputs:treatAsPoint = 1 for a point)",
    ),
    ("AreaLight", "RectLight", ""),
    ("QuadLight", "RectLight", ""),
    ("DirectionalLight", "DistantLight", ""),
    ("SunLight", "DistantLight", ""),
    ("EnvironmentLight", "DomeLight", ""),
    ("SkyDomeLight", "DomeLight", ""),
    ("TubeLight", "CylinderLight", ""),
    ("MeshLight", "Mesh", "with MeshLightAPI applied"),
];

/// The plugin whose concrete types this rule suggests.
/// UsdLux's concrete types with their C++ class names (`SphereLight`, `UsdLuxSphereLight`):
/// fixed data of the embedded registry, made once per run, not once per stage.
fn lux_types() -> &'static [(&'static str, &'static str)] {
    static LUX_TYPES: OnceLock<Vec<(&'static str, &'static str)>> = OnceLock::new();
    LUX_TYPES.get_or_init(|| {
        SchemaRegistry::get()
            .schemas()
            .filter(|s| s.kind == SchemaKind::ConcreteTyped && s.is_lux())
            .map(|s| (s.name.as_str(), s.tf_type.as_str()))
            .collect()
    })
}

/// Whether type names are schemas, for the few distinct names a stage's prims use: a
/// compare of the text asked before, where the registry hashes the name for every prim.
#[derive(Default)]
struct KnownTypes<'n>(Vec<(&'n str, bool)>);

impl<'n> KnownTypes<'n> {
    /// Names beyond this many are looked up every time (a stage of unique type names).
    const KEPT: usize = 32;

    fn is_schema(&mut self, registry: &SchemaRegistry, type_name: &'n str) -> bool {
        if let Some(&(_, known)) = self
            .0
            .iter()
            .find(|(name, _)| same_short_text(name.as_bytes(), type_name.as_bytes()))
        {
            return known;
        }
        let known = registry.schema(type_name).is_some();
        if self.0.len() < Self::KEPT {
            self.0.push((type_name, known));
        }
        known
    }
}

impl Rule for UnknownLightType {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        let stage = ctx.stage;
        let lux_types = lux_types();
        // Types the root layer maps to fallbacks are declared on purpose.
        let fallback_types: Vec<&str> = match stage
            .layers
            .get(stage.root_layer)
            .layer
            .fields
            .value("fallbackPrimTypes")
        {
            Some(Value::Dictionary(entries)) => entries.iter().map(|(k, _)| k.as_str()).collect(),
            _ => Vec::new(),
        };
        let mut reported = Reported::default();
        let mut known = KnownTypes::default();
        for (id, prim) in stage.prims.iter().enumerate() {
            let type_name = prim.type_name;
            if !ctx.in_scene(id)
                || type_name.is_empty()
                || known.is_schema(ctx.registry, type_name)
                || fallback_types.contains(&type_name)
            {
                continue;
            }
            let suggestion = lux_types
                .iter()
                .find(|(_, tf_type)| *tf_type == type_name)
                .map(|(name, _)| (*name, ""))
                .or_else(|| {
                    FOREIGN_LIGHT_NAMES
                        .iter()
                        .find(|(foreign, _, _)| foreign.eq_ignore_ascii_case(type_name))
                        .map(|(_, lux, how)| (*lux, *how))
                })
                .or_else(|| {
                    nearest(type_name, lux_types.iter().map(|(name, _)| *name))
                        .map(|name| (name, ""))
                });
            let Some((lux, how)) = suggestion else {
                continue;
            };
            let Some((layer, span)) = ctx.type_site(id) else {
                continue;
            };
            if !reported.first(layer, span) {
                continue;
            }
            let help = if how.is_empty() {
                format!(
                    "did you mean `{lux}`? a prim of an unknown type has no schema, so it is no light"
                )
            } else {
                format!(
                    "use `{lux}` {how}; a prim of an unknown type has no schema, so it is no light"
                )
            };
            out.push(
                Diagnostic::new(
                    META,
                    format!("`{type_name}` is not a schema type"),
                    layer,
                    span,
                )
                .prim(&prim.path)
                .help(help),
            );
        }
    }
}
