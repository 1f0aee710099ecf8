//! The schema registry: every USD schema usd-core knows, as data extracted
//! from it, with the prim definitions lights and their neighbours compose.
//!
//! `rules/schema/registry.json` is written by `tools/extract_schema.py` from
//! usd-core's `Usd.SchemaRegistry` and embedded here; it is parsed once, on
//! first use. It holds, for every schema type of every plugin: its kind,
//! version family, plugin, Tf base chain and apply metadata; and for every
//! schema with a prim definition (concrete and abstract typed schemas, applied
//! API schemas) that definition's applied API schema list and its property
//! map, name -> property spec. Specs are shared, as in usd-core, where
//! definitions map names to paths in the schematics layers.
//!
//! [`SchemaRegistry::prim_definition`] composes a prim's definition the way
//! `UsdSchemaRegistry::BuildComposedPrimDefinition` does; see
//! [`SchemaRegistry::applied_schemas`] for the rules it follows.

mod apply;
mod definition;
mod fallback;

pub use apply::CannotApply;
pub(crate) use definition::NameFilter;
pub use definition::{PrimDefinition, PropertyDef};

use crate::usda::names::NameHasher;
use crate::value::Value;
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::hash::BuildHasherDefault;
use std::sync::{Arc, Mutex, OnceLock};

/// The embedded registry data.
const REGISTRY_JSON: &str = include_str!("../../rules/schema/registry.json");

/// The data layout `tools/extract_schema.py` writes; bumped when it changes.
const FORMAT_VERSION: u32 = 1;

/// The placeholder a multiple-apply template uses for its instance name.
pub const INSTANCE_NAME_PLACEHOLDER: &str = "__INSTANCE_NAME__";

/// What kind of schema a type is (`UsdSchemaKind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SchemaKind {
    /// `SchemaBase`, `Typed`, `APISchemaBase`.
    AbstractBase,
    /// A typed schema a prim cannot be (`Boundable`, `BoundableLightBase`).
    AbstractTyped,
    /// A typed schema a prim can be (`RectLight`, `Mesh`).
    ConcreteTyped,
    /// An API schema that is never applied (`ClipsAPI`, `PrimvarsAPI`).
    NonAppliedApi,
    /// An API schema applied once (`ShadowAPI`).
    SingleApplyApi,
    /// An API schema applied per instance name (`CollectionAPI:lightLink`).
    MultipleApplyApi,
}

impl SchemaKind {
    /// Typed schemas: the ones a prim's type name can name (if concrete).
    pub fn is_typed(self) -> bool {
        matches!(self, SchemaKind::AbstractTyped | SchemaKind::ConcreteTyped)
    }

    /// API schemas that can appear in a prim's `apiSchemas` list.
    pub fn is_applied_api(self) -> bool {
        matches!(
            self,
            SchemaKind::SingleApplyApi | SchemaKind::MultipleApplyApi
        )
    }
}

/// Attribute or relationship.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PropertyKind {
    Attribute,
    Relationship,
}

/// `SdfVariability` as schemas use it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variability {
    Varying,
    Uniform,
}

/// The facts of one schema property spec, as a prim definition answers them
/// (API-schema overrides already composed in by usd-core).
#[derive(Clone, Debug, PartialEq)]
pub struct PropertySpec {
    /// The schema whose definition holds this spec: the schema that declares
    /// the property, or that overrides it (`DistantLight` for its
    /// `inputs:intensity`). Inherited typed properties are held by the
    /// inheriting schema, as in usd-core's generated schemas.
    pub schema: String,
    pub kind: PropertyKind,
    /// The Sdf type name (`float`, `color3f`, `token[]`); `None` for relationships.
    pub type_name: Option<String>,
    pub variability: Variability,
    /// The fallback value, in the precision of `type_name`.
    pub fallback: Option<Value>,
    /// `allowedTokens`, in schema order; empty when unrestricted.
    pub allowed_tokens: Vec<String>,
}

/// One schema type and what the registry knows about it.
#[derive(Clone, Debug, PartialEq)]
pub struct SchemaInfo {
    /// The schema identifier (`RectLight`, `CollectionAPI`, `DomeLight_1`).
    pub name: String,
    pub kind: SchemaKind,
    /// The version family (`DomeLight` for `DomeLight_1`).
    pub family: String,
    /// The version within the family (`1` for `DomeLight_1`).
    pub version: u32,
    /// The plugin that declares it (`usdLux`); `None` if usd-core had none.
    pub plugin: Option<String>,
    /// The Tf (C++) type name (`UsdLuxRectLight`).
    pub tf_type: String,
    /// Schema names of the Tf base types, nearest first, ending at `SchemaBase`.
    pub bases: Vec<String>,
    /// Types this applied API schema can only be applied to (`VisibilityAPI`:
    /// `Imageable`). Metadata only: composition ignores it, as usd-core does.
    pub can_only_apply_to: Vec<String>,
    /// The only instance names a multiple-apply schema allows (empty: any).
    pub allowed_instance_names: Vec<String>,
    /// Per-instance `can_only_apply_to` of a multiple-apply schema.
    pub instance_can_only_apply_to: BTreeMap<String, Vec<String>>,
    /// Types this single-apply schema is applied to automatically (already
    /// part of their prim definitions).
    pub auto_apply_to: Vec<String>,
    definition: Option<SchemaDefinition>,
}

impl SchemaInfo {
    /// Whether UsdLux's plugin declares the schema.
    pub fn is_lux(&self) -> bool {
        self.plugin.as_deref() == Some("usdLux")
    }
}

/// A schema's own prim definition, as usd-core builds it at registry load.
#[derive(Clone, Debug, PartialEq)]
struct SchemaDefinition {
    /// `UsdPrimDefinition::GetAppliedAPISchemas()`: built-in API schemas of a
    /// typed schema; for an API schema itself first, then its built-ins.
    api_schemas: Vec<String>,
    /// Property name -> index into `SchemaRegistry::specs`, sorted by name.
    properties: Vec<(String, usize)>,
}

impl SchemaInfo {
    /// The applied API schemas of this schema's prim definition: a typed
    /// schema's built-ins (nested built-ins expanded); for an applied API
    /// schema, itself followed by its built-ins (templates keep
    /// `__INSTANCE_NAME__`). `None` for schemas without a prim definition.
    pub fn api_schemas(&self) -> Option<&[String]> {
        self.definition.as_ref().map(|d| d.api_schemas.as_slice())
    }

    /// The API schemas built into this schema (`api_schemas` without the
    /// schema itself); empty for schemas without a prim definition.
    pub fn builtin_api_schemas(&self) -> &[String] {
        match &self.definition {
            Some(d) if self.kind.is_applied_api() => d.api_schemas.get(1..).unwrap_or(&[]),
            Some(d) => &d.api_schemas,
            None => &[],
        }
    }

    /// Whether usd-core builds a prim definition for this schema.
    pub fn has_definition(&self) -> bool {
        self.definition.is_some()
    }

    /// Whether this schema is `base` or inherits from it (Tf `IsA`).
    pub(super) fn inherits(&self, base: &str) -> bool {
        self.name == base || self.bases.iter().any(|b| b == base)
    }
}

/// Every schema usd-core 26.11 knows; see the module doc.
#[derive(Debug)]
pub struct SchemaRegistry {
    usd_version: String,
    /// Keyed with the reader's fast name hash: every rule asks the registry about every
    /// prim (SipHash was 4% of a check), and the keys are fixed data, so there is no
    /// flooding to defend against.
    schemas: HashMap<String, SchemaInfo, BuildHasherDefault<NameHasher>>,
    /// All schema names, sorted.
    names: Vec<String>,
    specs: Vec<PropertySpec>,
    /// Prim definitions already composed, keyed by type and authored API
    /// schemas: a stage has a handful of distinct combinations but asks for
    /// one per prim, many times over (see [`SchemaRegistry::definition`]).
    definitions:
        Mutex<HashMap<String, Arc<PrimDefinition<'static>>, BuildHasherDefault<NameHasher>>>,
}

/// Why the embedded registry data could not be loaded.
#[derive(Debug)]
pub struct LoadError(String);

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "schema registry data: {}", self.0)
    }
}

impl std::error::Error for LoadError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRegistry {
    format: u32,
    usd_version: String,
    schemas: BTreeMap<String, RawSchema>,
    specs: BTreeMap<String, RawSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSchema {
    kind: SchemaKind,
    family: String,
    version: u32,
    tf_type: String,
    bases: Vec<String>,
    #[serde(default)]
    plugin: Option<String>,
    #[serde(default)]
    api_schemas: Option<Vec<String>>,
    #[serde(default)]
    properties: Option<BTreeMap<String, String>>,
    #[serde(default)]
    can_only_apply_to: Vec<String>,
    #[serde(default)]
    allowed_instance_names: Vec<String>,
    #[serde(default)]
    instance_can_only_apply_to: BTreeMap<String, Vec<String>>,
    #[serde(default)]
    auto_apply_to: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    kind: PropertyKind,
    #[serde(rename = "type", default)]
    type_name: Option<String>,
    variability: Variability,
    #[serde(default)]
    fallback: Option<serde_json::Value>,
    #[serde(default)]
    allowed_tokens: Vec<String>,
}

fn convert_spec(key: &str, raw: RawSpec) -> Result<PropertySpec, LoadError> {
    let (schema, _) = key
        .split_once('.')
        .ok_or_else(|| LoadError(format!("spec key '{key}' is not Schema.property")))?;
    let fallback = match (&raw.type_name, &raw.fallback) {
        (_, None) => None,
        (Some(type_name), Some(json)) => Some(
            fallback::decode(type_name, json)
                .map_err(|e| LoadError(format!("fallback of '{key}': {e}")))?,
        ),
        (None, Some(_)) => {
            return Err(LoadError(format!("'{key}' has a fallback but no type")));
        }
    };
    if raw.kind == PropertyKind::Attribute && raw.type_name.is_none() {
        return Err(LoadError(format!("attribute '{key}' has no type")));
    }
    Ok(PropertySpec {
        schema: schema.to_owned(),
        kind: raw.kind,
        type_name: raw.type_name,
        variability: raw.variability,
        fallback,
        allowed_tokens: raw.allowed_tokens,
    })
}

impl SchemaRegistry {
    /// The registry built from the embedded data, parsed on first call.
    ///
    /// # Panics
    /// If the embedded `rules/schema/registry.json` is malformed. It is
    /// compiled in and checked by this crate's tests, so that is a build
    /// defect, not an input error.
    pub fn get() -> &'static SchemaRegistry {
        static REGISTRY: OnceLock<SchemaRegistry> = OnceLock::new();
        REGISTRY.get_or_init(|| match Self::from_json(REGISTRY_JSON) {
            Ok(registry) => registry,
            Err(error) => panic!("embedded {error}"),
        })
    }

    /// Parses registry data in the layout `tools/extract_schema.py` writes.
    pub fn from_json(text: &str) -> Result<SchemaRegistry, LoadError> {
        let raw: RawRegistry = serde_json::from_str(text).map_err(|e| LoadError(e.to_string()))?;
        if raw.format != FORMAT_VERSION {
            return Err(LoadError(format!(
                "format {} but this build reads format {FORMAT_VERSION}",
                raw.format
            )));
        }
        let mut spec_index = HashMap::with_capacity(raw.specs.len());
        let mut specs = Vec::with_capacity(raw.specs.len());
        for (key, raw_spec) in raw.specs {
            specs.push(convert_spec(&key, raw_spec)?);
            spec_index.insert(key, specs.len() - 1);
        }
        let mut schemas = HashMap::with_capacity_and_hasher(raw.schemas.len(), Default::default());
        for (name, raw_schema) in raw.schemas {
            let definition = match (raw_schema.api_schemas, raw_schema.properties) {
                (Some(api_schemas), Some(properties)) => {
                    // BTreeMap iteration keeps the properties sorted by name.
                    let properties = properties
                        .into_iter()
                        .map(|(prop, key)| match spec_index.get(&key) {
                            Some(&index) => Ok((prop, index)),
                            None => Err(LoadError(format!(
                                "'{name}.{prop}' maps to missing spec '{key}'"
                            ))),
                        })
                        .collect::<Result<Vec<_>, _>>()?;
                    Some(SchemaDefinition {
                        api_schemas,
                        properties,
                    })
                }
                (None, None) => None,
                _ => {
                    return Err(LoadError(format!(
                        "'{name}' has only half a prim definition"
                    )));
                }
            };
            let info = SchemaInfo {
                name: name.clone(),
                kind: raw_schema.kind,
                family: raw_schema.family,
                version: raw_schema.version,
                plugin: raw_schema.plugin,
                tf_type: raw_schema.tf_type,
                bases: raw_schema.bases,
                can_only_apply_to: raw_schema.can_only_apply_to,
                allowed_instance_names: raw_schema.allowed_instance_names,
                instance_can_only_apply_to: raw_schema.instance_can_only_apply_to,
                auto_apply_to: raw_schema.auto_apply_to,
                definition,
            };
            schemas.insert(name, info);
        }
        let registry = SchemaRegistry {
            usd_version: raw.usd_version,
            names: {
                let mut names: Vec<String> = schemas.keys().cloned().collect();
                names.sort();
                names
            },
            schemas,
            specs,
            definitions: Mutex::default(),
        };
        registry.check_references()?;
        Ok(registry)
    }

    /// Every schema named as a base or in an applied list must be known:
    /// composition looks them up.
    fn check_references(&self) -> Result<(), LoadError> {
        for info in self.schemas.values() {
            let bases = info.bases.iter().map(String::as_str);
            let applied = info
                .api_schemas()
                .unwrap_or(&[])
                .iter()
                .map(|name| split_schema_instance(name).0);
            for referenced in bases.chain(applied) {
                if !self.schemas.contains_key(referenced) {
                    return Err(LoadError(format!(
                        "'{}' refers to unknown schema '{referenced}'",
                        info.name
                    )));
                }
            }
        }
        Ok(())
    }

    /// The usd-core version the data was extracted from (`0.26.11`).
    pub fn usd_version(&self) -> &str {
        &self.usd_version
    }

    /// The schema with this identifier (`RectLight`, `CollectionAPI`).
    pub fn schema(&self, name: &str) -> Option<&SchemaInfo> {
        self.schemas.get(name)
    }

    /// Every schema, sorted by name.
    pub fn schemas(&self) -> impl Iterator<Item = &SchemaInfo> {
        self.names.iter().filter_map(|name| self.schemas.get(name))
    }

    /// Tf-style inheritance between schema names: `type_name` is `base` or
    /// derives from it. Works for abstract schemas too (`Boundable` is a
    /// `Xformable`); false when either name is unknown. Built-in API schemas
    /// are not bases: `RectLight` is not a `LightAPI`.
    pub fn is_a(&self, type_name: &str, base: &str) -> bool {
        // Bases are known schemas (checked at load), so `base` needs no lookup of its own.
        self.schema(type_name)
            .is_some_and(|info| info.inherits(base))
    }

    /// `UsdPrim::IsA` for a prim whose type name is `prim_type_name`: only a
    /// concrete typed schema name gives a prim a schema type, so a prim typed
    /// `Boundable`, `LightAPI`, `UsdGeomXform` or `Bogus` is nothing.
    pub fn prim_is_a(&self, prim_type_name: &str, base: &str) -> bool {
        self.type_is_a(prim_type_name)(base)
    }

    /// [`Self::prim_is_a`] for one type and several bases: the type is looked up once.
    pub fn type_is_a(&self, prim_type_name: &str) -> impl Fn(&str) -> bool + '_ {
        let info = self.concrete_type(prim_type_name);
        move |base| info.is_some_and(|info| info.inherits(base))
    }

    /// The concrete typed schemas: the type names a prim can have, sorted
    /// (for nearest-name suggestions).
    pub fn type_names(&self) -> impl Iterator<Item = &str> {
        self.schemas()
            .filter(|info| info.kind == SchemaKind::ConcreteTyped)
            .map(|info| info.name.as_str())
    }

    /// The applied API schemas (single and multiple apply), sorted: the names
    /// that may appear in `apiSchemas` (multiple-apply ones with `:instance`).
    pub fn api_schema_names(&self) -> impl Iterator<Item = &str> {
        self.schemas()
            .filter(|info| info.kind.is_applied_api())
            .map(|info| info.name.as_str())
    }

    /// The schema's own prim definition, as usd-core's `Find*PrimDefinition`
    /// returns it; multiple-apply templates keep `__INSTANCE_NAME__` in their
    /// property names. `None` for schemas without one.
    pub fn schema_definition(&self, name: &str) -> Option<PrimDefinition<'_>> {
        let info = self.schema(name)?;
        let definition = info.definition.as_ref()?;
        Some(PrimDefinition::from_schema(self, definition))
    }

    /// Exactly what `UsdPrim::GetAppliedSchemas()` returns for a prim of type
    /// `type_name` whose composed `apiSchemas` list is `authored` (entries
    /// like `ShadowAPI` or `CollectionAPI:foo`), following usd-core 26.11:
    ///
    /// - The type's built-in API schemas come first, in their definition
    ///   order; only a concrete type has any (an abstract, API, unknown or
    ///   empty type name contributes nothing, and its prim gets no typed
    ///   properties either).
    /// - Then each authored entry in authored order, each followed by its
    ///   own built-ins (`MeshLightAPI` brings `LightAPI`,
    ///   `CollectionAPI:lightLink`, `CollectionAPI:shadowLink`).
    /// - An entry is split at its first `:` into schema and instance name.
    ///   Unknown schemas, non-applied or typed schema names, a multiple-apply
    ///   schema without an instance name (`CollectionAPI`, `CollectionAPI:`)
    ///   and a single-apply schema with one (`ShadowAPI:foo`) are dropped.
    ///   Names are case-sensitive. Instance names are not validated
    ///   (`CollectionAPI:includes` is kept).
    /// - A schema already present (same version family and instance name) is
    ///   not repeated. If an entry would bring a different version of a family
    ///   already present, the entry and all its built-ins are dropped.
    /// - `canOnlyApplyTo` is not enforced: `VisibilityAPI` on a `Material` is
    ///   applied.
    ///
    /// `type_name` must be the prim's type after any `fallbackPrimTypes`
    /// substitution, which is the composer's business.
    pub fn applied_schemas<S: AsRef<str>>(&self, type_name: &str, authored: &[S]) -> Vec<String> {
        self.prim_definition(type_name, authored)
            .applied_schemas()
            .to_vec()
    }

    /// [`SchemaRegistry::prim_definition`], composed once per distinct type
    /// and `apiSchemas` list and shared: composing a definition costs hundreds
    /// of allocations, and rules ask for one per prim.
    pub fn definition<S: AsRef<str>>(
        &'static self,
        type_name: &str,
        authored: &[S],
    ) -> Arc<PrimDefinition<'static>> {
        let mut key = String::with_capacity(64);
        key.push_str(type_name);
        for schema in authored {
            // NUL never occurs in a token, so keys cannot collide.
            key.push('\0');
            key.push_str(schema.as_ref());
        }
        let cached = self
            .definitions
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .get(&key)
            .cloned();
        if let Some(definition) = cached {
            return definition;
        }
        // Composed outside the lock; two threads may both compose it, and
        // whichever inserts first wins (the results are equal).
        let definition = Arc::new(PrimDefinition::compose(self, type_name, authored));
        self.definitions
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .entry(key)
            .or_insert(definition)
            .clone()
    }

    /// The prim definition (`UsdPrimDefinition`) for a prim of type
    /// `type_name` with the composed `apiSchemas` list `authored`: its applied
    /// schemas (see [`SchemaRegistry::applied_schemas`]) and every property
    /// with its definition. When several schemas define the same property the
    /// strongest wins: the type (with its built-ins, overrides included) over
    /// authored API schemas, and an earlier authored entry (with its
    /// built-ins) over a later one. A weaker definition of the same kind and
    /// type still fills in a fallback the stronger one lacks
    /// ([`PropertyDef::is_composed`]).
    pub fn prim_definition<S: AsRef<str>>(
        &self,
        type_name: &str,
        authored: &[S],
    ) -> PrimDefinition<'_> {
        PrimDefinition::compose(self, type_name, authored)
    }

    /// The concrete typed schema named `name`, if it is one.
    pub(super) fn concrete_type(&self, name: &str) -> Option<&SchemaInfo> {
        self.schema(name)
            .filter(|info| info.kind == SchemaKind::ConcreteTyped)
    }

    fn spec(&self, index: usize) -> &PropertySpec {
        &self.specs[index]
    }
}

/// Splits an applied schema name at its first `:` into schema identifier and
/// instance name (empty when there is none), as
/// `UsdSchemaRegistry::GetTypeNameAndInstance` does.
pub fn split_schema_instance(name: &str) -> (&str, &str) {
    name.split_once(':').unwrap_or((name, ""))
}

/// Puts `instance` in place of the first `__INSTANCE_NAME__` namespace element
/// of a multiple-apply template (`collection:__INSTANCE_NAME__:includeRoot`),
/// as `UsdSchemaRegistry::MakeMultipleApplyNameInstance` does. Names without
/// the placeholder element come back unchanged.
pub fn make_instance_name(template: &str, instance: &str) -> String {
    let mut replaced = false;
    let elements: Vec<&str> = template
        .split(':')
        .map(|element| {
            if !replaced && element == INSTANCE_NAME_PLACEHOLDER {
                replaced = true;
                instance
            } else {
                element
            }
        })
        .collect();
    elements.join(":")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One lookup of the type answers every base as `prim_is_a` does, for every schema
    /// (API schemas and abstract types are no prim type) and for unknown names.
    #[test]
    fn a_type_looked_up_once_answers_as_prim_is_a() {
        let registry = SchemaRegistry::get();
        let names: Vec<&str> = registry.names.iter().map(String::as_str).collect();
        let bases = [
            "Xformable",
            "BoundableLightBase",
            "LightFilter",
            "Mesh",
            "Typed",
        ];
        for type_name in names.iter().copied().chain(["", "NoSuchType"]) {
            let is_a = registry.type_is_a(type_name);
            for base in bases.iter().copied().chain([type_name]) {
                assert_eq!(
                    is_a(base),
                    registry.prim_is_a(type_name, base),
                    "{type_name} is a {base}"
                );
            }
        }
        assert!(registry.type_is_a("SphereLight")("Xformable"));
        assert!(!registry.type_is_a("LightAPI")("LightAPI"));
    }

    #[test]
    fn embedded_data_loads() {
        let registry = SchemaRegistry::get();
        assert!(registry.schema("RectLight").is_some());
        assert!(registry.usd_version().starts_with("0."));
    }

    #[test]
    fn instance_names_replace_the_first_placeholder_element_only() {
        assert_eq!(
            make_instance_name("collection:__INSTANCE_NAME__:includeRoot", "lightLink"),
            "collection:lightLink:includeRoot"
        );
        assert_eq!(
            make_instance_name("a:__INSTANCE_NAME__:b:__INSTANCE_NAME__", "x"),
            "a:x:b:__INSTANCE_NAME__"
        );
        assert_eq!(
            make_instance_name("CollectionAPI:__INSTANCE_NAME__", "a:b"),
            "CollectionAPI:a:b"
        );
        assert_eq!(
            make_instance_name("x__INSTANCE_NAME__y", "x"),
            "x__INSTANCE_NAME__y"
        );
        assert_eq!(make_instance_name("ShadowAPI", "x"), "ShadowAPI");
        assert_eq!(make_instance_name("", "x"), "");
    }

    #[test]
    fn schema_and_instance_split_at_the_first_colon() {
        assert_eq!(
            split_schema_instance("CollectionAPI:a:b"),
            ("CollectionAPI", "a:b")
        );
        assert_eq!(split_schema_instance("ShadowAPI"), ("ShadowAPI", ""));
        assert_eq!(
            split_schema_instance("CollectionAPI:"),
            ("CollectionAPI", "")
        );
        assert_eq!(split_schema_instance(":x"), ("", "x"));
    }

    #[test]
    fn malformed_data_is_an_error() {
        assert!(SchemaRegistry::from_json("").is_err());
        assert!(SchemaRegistry::from_json("{}").is_err());
        let wrong_format = r#"{"format":99,"usd_version":"0","schemas":{},"specs":{}}"#;
        assert!(SchemaRegistry::from_json(wrong_format).is_err());
        let dangling = r#"{"format":1,"usd_version":"0","schemas":{
            "A":{"kind":"concrete_typed","family":"A","version":0,"tf_type":"A","bases":[],
                 "api_schemas":[],"properties":{"x":"A.x"}}},"specs":{}}"#;
        assert!(SchemaRegistry::from_json(dangling).is_err());
        let bad_fallback = r#"{"format":1,"usd_version":"0","schemas":{},"specs":{
            "A.x":{"kind":"attribute","type":"float","variability":"varying","fallback":[1]}}}"#;
        assert!(SchemaRegistry::from_json(bad_fallback).is_err());
        let unknown_base = r#"{"format":1,"usd_version":"0","schemas":{
            "A":{"kind":"concrete_typed","family":"A","version":0,"tf_type":"A","bases":["B"]}},
            "specs":{}}"#;
        assert!(SchemaRegistry::from_json(unknown_base).is_err());
    }
}
