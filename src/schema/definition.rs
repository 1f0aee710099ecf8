//! Composed prim definitions: a prim type plus applied API schemas.

use super::{
    PropertyKind, PropertySpec, SchemaDefinition, SchemaInfo, SchemaKind, SchemaRegistry,
    Variability, make_instance_name, split_schema_instance,
};
use crate::value::Value;
use std::borrow::Cow;
use std::collections::btree_map::Entry;
use std::collections::{BTreeMap, HashMap};
use std::sync::OnceLock;

/// One property of a prim definition: its name there and its spec.
///
/// When a weaker schema defines a property the definition already has, with
/// the same kind and type, usd-core composes the two: the weaker spec fills
/// in a missing fallback (`default`; `hidden` too, which no schema uses).
/// Such a property keeps the stronger spec and records the weaker one here.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertyDef<'r> {
    name: Cow<'r, str>,
    spec: &'r PropertySpec,
    fallback_from: Option<&'r PropertySpec>,
}

impl<'r> PropertyDef<'r> {
    /// The property's name in this definition (instance names filled in).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The shared spec facts behind this property.
    pub fn spec(&self) -> &'r PropertySpec {
        self.spec
    }

    pub fn kind(&self) -> PropertyKind {
        self.spec.kind
    }

    /// The Sdf type name; `None` for relationships.
    pub fn type_name(&self) -> Option<&'r str> {
        self.spec.type_name.as_deref()
    }

    pub fn variability(&self) -> Variability {
        self.spec.variability
    }

    /// The fallback value, if the defining schema, or a weaker one composed
    /// in, gives one.
    pub fn fallback(&self) -> Option<&'r Value> {
        self.fallback_from.unwrap_or(self.spec).fallback.as_ref()
    }

    /// The schema the fallback comes from: [`PropertyDef::schema`] unless a
    /// weaker schema filled it in.
    pub fn fallback_schema(&self) -> &'r str {
        &self.fallback_from.unwrap_or(self.spec).schema
    }

    /// Whether a weaker schema's spec was composed into this property
    /// (usd-core then answers from a spec under `/ComposedProperties`).
    pub fn is_composed(&self) -> bool {
        self.fallback_from.is_some()
    }

    /// `allowedTokens`; empty when the schema does not restrict the value.
    pub fn allowed_tokens(&self) -> &'r [String] {
        &self.spec.allowed_tokens
    }

    /// The schema whose spec supplies this property (see [`PropertySpec::schema`]).
    pub fn schema(&self) -> &'r str {
        &self.spec.schema
    }
}

/// A prim definition: its applied API schemas and its properties, sorted by
/// name (byte order, as usd-core lists them).
#[derive(Clone, Debug, PartialEq)]
pub struct PrimDefinition<'r> {
    /// The concrete typed schema of the prim (none for an untyped or unknown type, and
    /// for a schema's own definition): kept so `IsA` questions need no registry lookup.
    typed: Option<&'r SchemaInfo>,
    applied: Vec<String>,
    properties: Vec<PropertyDef<'r>>,
    slots: NameSlots,
    /// [`Self::positions_of`]'s answer for the first list asked for, with the list's
    /// address: every light of a definition reads the same inputs' fallbacks, and looking
    /// each name up for every light was a fifth of those reads.
    list_positions: Cache<(ListKey, Box<[Option<u32>]>)>,
    /// The names after `inputs:` of the definition's inputs ([`Self::may_define_input`]).
    inputs: Cache<NameFilter>,
}

/// An answer computed from the definition the first time it is asked for: a cache, not
/// part of the definition, so any two compare equal.
#[derive(Clone, Debug)]
struct Cache<T>(OnceLock<T>);

impl<T> Default for Cache<T> {
    fn default() -> Self {
        Cache(OnceLock::new())
    }
}

impl<T> PartialEq for Cache<T> {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A list's address and length.
type ListKey = (usize, usize);

/// A set of names that answers "not among them" for most other names in a few
/// instructions, where a lookup hashes and compares: 512 bits, each name setting the bit
/// its name-slot home picks (as `NameSlots` places names). A set bit proves nothing: ask
/// the exact question then.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct NameFilter([u64; 8]);

impl NameFilter {
    pub fn of<'n>(names: impl IntoIterator<Item = &'n str>) -> Self {
        let mut bits = [0u64; 8];
        for name in names {
            let bit = Self::bit(name);
            bits[bit / 64] |= 1 << (bit % 64);
        }
        NameFilter(bits)
    }

    fn bit(name: &str) -> usize {
        NameSlots::home(name) % 512
    }

    /// False when `name` is certainly not among the names.
    pub fn may_hold(&self, name: &str) -> bool {
        let bit = Self::bit(name);
        self.0[bit / 64] & (1 << (bit % 64)) != 0
    }
}

/// A hash index over a definition's property names: open addressing, each slot an index
/// into `properties` plus one (0 is empty), at most half full. Rules look up every
/// authored name of every prim, and a binary search over names that share `inputs:`
/// prefixes spent its time in memcmp.
#[derive(Clone, Debug, PartialEq)]
struct NameSlots(Box<[u32]>);

impl NameSlots {
    fn new(properties: &[PropertyDef<'_>]) -> Self {
        let mut slots = vec![0u32; (properties.len() * 2).next_power_of_two()];
        let mask = slots.len() - 1;
        for (index, property) in properties.iter().enumerate() {
            let mut slot = Self::home(property.name()) & mask;
            while slots[slot] != 0 {
                slot = (slot + 1) & mask;
            }
            slots[slot] = index as u32 + 1;
        }
        NameSlots(slots.into())
    }

    /// The name's home slot, from its length and its first and last eight bytes: a
    /// hash of every byte was most of a lookup, and schema names that share a prefix
    /// (`inputs:shaping:`) still differ in their ends or lengths (a collision only
    /// costs a probe).
    fn home(name: &str) -> usize {
        let bytes = name.as_bytes();
        let len = bytes.len();
        let word = |at: usize| {
            let mut word = [0u8; 8];
            word.copy_from_slice(&bytes[at..at + 8]);
            u64::from_le_bytes(word)
        };
        let (first, last) = if len >= 8 {
            (word(0), word(len - 8))
        } else {
            let short = bytes.iter().fold(0u64, |w, &b| (w << 8) | u64::from(b));
            (short, 0)
        };
        let mixed = (first.rotate_left(29) ^ last ^ len as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        // The multiply leaves its best-mixed bits at the top.
        (mixed >> 32) as usize
    }

    fn position(&self, properties: &[PropertyDef<'_>], name: &str) -> Option<usize> {
        let mask = self.0.len() - 1;
        let mut slot = Self::home(name) & mask;
        loop {
            let position = (self.0[slot] as usize).checked_sub(1)?;
            if properties.get(position)?.name() == name {
                return Some(position);
            }
            slot = (slot + 1) & mask;
        }
    }
}

impl<'r> PrimDefinition<'r> {
    /// `UsdPrim::GetAppliedSchemas()` for a prim with this definition.
    pub fn applied_schemas(&self) -> &[String] {
        &self.applied
    }

    /// Whether `name` (`ShadowAPI`, `CollectionAPI:lightLink`) is applied.
    pub fn has_applied(&self, name: &str) -> bool {
        self.applied.iter().any(|applied| applied == name)
    }

    /// The property named `name`, if the definition has it.
    pub fn property(&self, name: &str) -> Option<&PropertyDef<'r>> {
        self.properties.get(self.property_position(name)?)
    }

    /// The position of the property named `name` in [`Self::properties`].
    pub fn property_position(&self, name: &str) -> Option<usize> {
        self.slots.position(&self.properties, name)
    }

    /// The position in [`Self::properties`] of each of `names` (None: not defined),
    /// found once per definition for the first list asked for (by its address; keep it
    /// a `static`), name by name for any other.
    pub fn positions_of(&self, names: &'static [&'static str]) -> Cow<'_, [Option<u32>]> {
        let positions = || {
            names
                .iter()
                .map(|name| self.property_position(name).map(|at| at as u32))
                .collect::<Box<[_]>>()
        };
        let key = (names.as_ptr() as usize, names.len());
        let (cached_key, cached) = self.list_positions.0.get_or_init(|| (key, positions()));
        if *cached_key == key {
            Cow::Borrowed(cached)
        } else {
            Cow::Owned(positions().into())
        }
    }

    /// False when the definition certainly has no property `inputs:{suffix}` (true: it
    /// may). Rules that try an authored name with the prefix (legacy-input-name, for every
    /// undefined name of every light) skip most names without building the prefixed one.
    pub fn may_define_input(&self, suffix: &str) -> bool {
        let inputs = self.inputs.0.get_or_init(|| {
            NameFilter::of(
                self.property_names()
                    .filter_map(|name| name.strip_prefix("inputs:")),
            )
        });
        inputs.may_hold(suffix)
    }

    /// Every property, sorted by name.
    pub fn properties(&self) -> &[PropertyDef<'r>] {
        &self.properties
    }

    /// Every property name, sorted.
    pub fn property_names(&self) -> impl Iterator<Item = &str> {
        self.properties.iter().map(PropertyDef::name)
    }

    /// The number of properties.
    pub fn len(&self) -> usize {
        self.properties.len()
    }

    /// True when the definition has no properties.
    pub fn is_empty(&self) -> bool {
        self.properties.is_empty()
    }

    /// `UsdPrim::IsA(base)` for the prim of this definition: its type is the concrete
    /// typed schema `base` or derives from it ([`SchemaRegistry::prim_is_a`]).
    pub fn is_a(&self, base: &str) -> bool {
        self.typed.is_some_and(|info| info.inherits(base))
    }

    fn new(
        typed: Option<&'r SchemaInfo>,
        applied: Vec<String>,
        properties: Vec<PropertyDef<'r>>,
    ) -> Self {
        let slots = NameSlots::new(&properties);
        PrimDefinition {
            typed,
            applied,
            properties,
            slots,
            list_positions: Cache::default(),
            inputs: Cache::default(),
        }
    }

    /// A schema's own definition, names as stored.
    pub(super) fn from_schema(
        registry: &'r SchemaRegistry,
        definition: &'r SchemaDefinition,
    ) -> Self {
        Self::new(
            None,
            definition.api_schemas.clone(),
            definition
                .properties
                .iter()
                .map(|(name, index)| PropertyDef {
                    name: Cow::Borrowed(name),
                    spec: registry.spec(*index),
                    fallback_from: None,
                })
                .collect(),
        )
    }

    /// `UsdSchemaRegistry::BuildComposedPrimDefinition`; see
    /// [`SchemaRegistry::applied_schemas`] for the rules.
    pub(super) fn compose<S: AsRef<str>>(
        registry: &'r SchemaRegistry,
        type_name: &str,
        authored: &[S],
    ) -> Self {
        let typed_info = registry.concrete_type(type_name);
        let typed = typed_info.and_then(|info| info.definition.as_ref());
        let mut composer = Composer {
            registry,
            applied: Vec::new(),
            seen_families: HashMap::new(),
            properties: BTreeMap::new(),
        };
        if let Some(definition) = typed {
            // The type's list is taken as is; it only seeds the families
            // authored entries are checked against.
            for name in &definition.api_schemas {
                composer.seed_family(name);
                composer.applied.push(name.clone());
            }
            for (name, index) in &definition.properties {
                composer.add_property(Cow::Borrowed(name), *index);
            }
        }
        for entry in authored {
            composer.add_authored(entry.as_ref());
        }
        Self::new(
            typed_info,
            composer.applied,
            composer
                .properties
                .into_iter()
                .map(|(name, (index, fallback_from))| PropertyDef {
                    name,
                    spec: registry.spec(index),
                    fallback_from: fallback_from.map(|weaker| registry.spec(weaker)),
                })
                .collect(),
        )
    }
}

/// The state of one composition: applied list, (family, instance) -> version
/// of what is applied, and property name -> (spec index of the strongest
/// definition, spec index of a weaker one that supplies the fallback).
struct Composer<'r> {
    registry: &'r SchemaRegistry,
    applied: Vec<String>,
    seen_families: HashMap<(&'r str, String), u32>,
    properties: BTreeMap<Cow<'r, str>, (usize, Option<usize>)>,
}

impl<'r> Composer<'r> {
    /// Adds a weaker schema's property: new names are added; for existing
    /// ones of the same kind and type, a missing fallback is filled in
    /// (`UsdPrimDefinition::_AddOrComposeProperty`).
    fn add_property(&mut self, name: Cow<'r, str>, index: usize) {
        let (stronger, fallback_from) = match self.properties.entry(name) {
            Entry::Vacant(vacant) => {
                vacant.insert((index, None));
                return;
            }
            Entry::Occupied(occupied) => occupied.into_mut(),
        };
        let strong = self.registry.spec(*stronger);
        let weak = self.registry.spec(index);
        let types_match = strong.kind == weak.kind && strong.type_name == weak.type_name;
        if types_match
            && fallback_from.is_none()
            && strong.fallback.is_none()
            && weak.fallback.is_some()
        {
            *fallback_from = Some(index);
        }
    }

    fn seed_family(&mut self, name: &str) {
        let (schema_name, instance) = split_schema_instance(name);
        if let Some(info) = self.registry.schema(schema_name) {
            self.seen_families
                .entry((info.family.as_str(), instance.to_owned()))
                .or_insert(info.version);
        }
    }

    /// Composes one authored `apiSchemas` entry in as a weaker schema.
    fn add_authored(&mut self, entry: &str) {
        let (schema_name, instance) = split_schema_instance(entry);
        let Some(info) = self
            .registry
            .schema(schema_name)
            .filter(|info| info.kind.is_applied_api())
        else {
            return;
        };
        let Some(definition) = info.definition.as_ref() else {
            return;
        };
        let expects_instance = info.kind == SchemaKind::MultipleApplyApi;
        if expects_instance == instance.is_empty() {
            return;
        }
        let names: Vec<String> = if instance.is_empty() {
            definition.api_schemas.clone()
        } else {
            definition
                .api_schemas
                .iter()
                .map(|name| make_instance_name(name, instance))
                .collect()
        };
        if !self.try_append(&names) {
            return;
        }
        for (name, index) in &definition.properties {
            let name = if instance.is_empty() {
                Cow::Borrowed(name.as_str())
            } else {
                Cow::Owned(make_instance_name(name, instance))
            };
            self.add_property(name, *index);
        }
    }

    /// Appends `names` to the applied list, skipping ones whose family and
    /// instance are already applied at the same version. If any would apply a
    /// second version of a family, appends none of them and returns false.
    fn try_append(&mut self, names: &[String]) -> bool {
        let applied_before = self.applied.len();
        let mut added_keys = Vec::new();
        for name in names {
            let (schema_name, instance) = split_schema_instance(name);
            // The loader checked that every applied name refers to a schema.
            let Some(info) = self.registry.schema(schema_name) else {
                continue;
            };
            let key = (info.family.as_str(), instance.to_owned());
            match self.seen_families.get(&key) {
                None => {
                    self.seen_families.insert(key.clone(), info.version);
                    self.applied.push(name.clone());
                    added_keys.push(key);
                }
                Some(&version) if version == info.version => {}
                Some(_) => {
                    self.applied.truncate(applied_before);
                    for key in added_keys {
                        self.seen_families.remove(&key);
                    }
                    return false;
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A registry with two versions of one API family, built by hand: usd-core
    /// 26.11 ships no versioned API schemas to check this against.
    fn versioned_registry() -> SchemaRegistry {
        let api =
            |family: &str, version: u32, kind: &str, applied: &[&str], props: &[(&str, &str)]| {
                serde_json::json!({
                    "kind": kind, "family": family, "version": version, "tf_type": family,
                    "bases": ["APISchemaBase", "SchemaBase"], "api_schemas": applied,
                    "properties": props.iter().map(|(n, k)| (n.to_string(), serde_json::json!(k)))
                        .collect::<serde_json::Map<_, _>>(),
                })
            };
        let spec =
            serde_json::json!({"kind": "attribute", "type": "int", "variability": "varying"});
        let document = serde_json::json!({
            "format": 1, "usd_version": "test",
            "schemas": {
                "SchemaBase": {"kind": "abstract_base", "family": "SchemaBase", "version": 0,
                               "tf_type": "UsdSchemaBase", "bases": []},
                "APISchemaBase": {"kind": "abstract_base", "family": "APISchemaBase", "version": 0,
                                  "tf_type": "UsdAPISchemaBase", "bases": ["SchemaBase"]},
                "T": {"kind": "concrete_typed", "family": "T", "version": 0, "tf_type": "T",
                      "bases": ["SchemaBase"], "api_schemas": ["FooAPI"],
                      "properties": {"foo": "FooAPI.foo"}},
                "FooAPI": api("FooAPI", 0, "single_apply_api", &["FooAPI"], &[("foo", "FooAPI.foo")]),
                "FooAPI_1": api("FooAPI", 1, "single_apply_api", &["FooAPI_1"], &[("foo1", "FooAPI_1.foo1")]),
                "BarAPI": api("BarAPI", 0, "single_apply_api", &["BarAPI", "FooAPI_1"],
                              &[("bar", "BarAPI.bar"), ("foo1", "FooAPI_1.foo1")]),
                "BazAPI": api("BazAPI", 0, "single_apply_api", &["BazAPI"], &[]),
                "MultiAPI": api("MultiAPI", 0, "multiple_apply_api", &["MultiAPI:__INSTANCE_NAME__"],
                                &[("m:__INSTANCE_NAME__:x", "MultiAPI.m:__INSTANCE_NAME__:x")]),
                "MultiAPI_1": api("MultiAPI", 1, "multiple_apply_api", &["MultiAPI_1:__INSTANCE_NAME__"], &[]),
            },
            "specs": {"FooAPI.foo": spec, "FooAPI_1.foo1": spec, "BarAPI.bar": spec,
                      "MultiAPI.m:__INSTANCE_NAME__:x": spec},
        });
        match SchemaRegistry::from_json(&document.to_string()) {
            Ok(registry) => registry,
            Err(error) => panic!("test registry: {error}"),
        }
    }

    /// The hash index finds exactly what a scan of the sorted names finds: every property
    /// of every real schema and typed prim with a few API schemas, and near misses
    /// (one that hashes alike too).
    #[test]
    fn property_lookup_agrees_with_a_scan() {
        let registry = SchemaRegistry::get();
        let apis = [
            "ShapingAPI",
            "ShadowAPI",
            "CollectionAPI:lightLink",
            "MeshLightAPI",
        ];
        let mut checked = 0;
        for type_name in registry.type_names().chain([""]) {
            for authored in [&apis[..0], &apis[..]] {
                let definition = registry.prim_definition(type_name, authored);
                let scan = |name: &str| definition.properties().iter().find(|p| p.name() == name);
                for property in definition.properties() {
                    let name = property.name();
                    assert_eq!(
                        definition.property(name),
                        Some(property),
                        "{type_name}.{name}"
                    );
                    // A middle byte changed keeps the length and both ends: the same slot.
                    let mut middle = name.as_bytes().to_vec();
                    let at = middle.len() / 2;
                    middle[at] = if middle[at] == b'#' { b'%' } else { b'#' };
                    for near in [
                        format!("{name}x"),
                        name[1..].to_string(),
                        name.to_uppercase(),
                        String::from_utf8(middle).unwrap_or_default(),
                    ] {
                        assert_eq!(definition.property(&near), scan(&near), "{near}");
                    }
                    checked += 1;
                }
                assert_eq!(definition.property(""), None);
            }
        }
        assert!(checked > 1000, "only {checked} properties");
    }

    #[test]
    fn positions_of_a_list_are_those_looked_up() {
        static FIRST: [&str; 3] = ["inputs:radius", "inputs:nope", "inputs:intensity"];
        static SECOND: [&str; 2] = ["inputs:intensity", "inputs:radius"];
        let sphere = || SchemaRegistry::get().prim_definition("SphereLight", &[] as &[&str]);
        let definition = sphere();
        let looked_up = |names: &[&str]| -> Vec<Option<u32>> {
            let at = |name| definition.property_position(name).map(|at| at as u32);
            names.iter().map(|name| at(name)).collect()
        };
        assert!(looked_up(&FIRST)[0].is_some() && looked_up(&FIRST)[1].is_none());
        // Asked twice (the second from the cache), then other lists at other addresses,
        // one of them at the first list's address with another length.
        for names in [&FIRST[..], &FIRST, &SECOND, &FIRST[..2], &FIRST[1..]] {
            assert_eq!(
                *definition.positions_of(names),
                *looked_up(names),
                "{names:?}"
            );
        }
        assert_eq!(definition, sphere(), "the cache is not compared");
    }

    /// Every input of every typed schema's definition (with a few API schemas applied too)
    /// may be defined; names it does not define are mostly answered no.
    #[test]
    fn may_define_input_holds_every_input() {
        let registry = SchemaRegistry::get();
        let apis = ["ShapingAPI", "ShadowAPI", "CollectionAPI:lightLink"];
        for type_name in registry.type_names().chain([""]) {
            for authored in [&apis[..0], &apis[..]] {
                let definition = registry.prim_definition(type_name, authored);
                for name in definition.property_names() {
                    if let Some(suffix) = name.strip_prefix("inputs:") {
                        assert!(definition.may_define_input(suffix), "{type_name}.{name}");
                    }
                }
            }
        }
        let sphere = registry.prim_definition("SphereLight", &[] as &[&str]);
        let undefined = [
            "xformOp:translate",
            "xformOp:rotateXYZ",
            "xformOp:scale",
            "xformOp:orient",
            "xformOp:transform",
            "xformOp:translate:pivot",
            "xformOpOrder",
            "inputs:radius",
        ];
        let answered = undefined
            .iter()
            .filter(|name| !sphere.may_define_input(name));
        assert!(answered.count() >= 6);
    }

    fn names(definition: &PrimDefinition) -> Vec<String> {
        definition.property_names().map(str::to_owned).collect()
    }

    #[test]
    fn an_authored_second_version_of_a_built_in_family_is_dropped() {
        let registry = versioned_registry();
        let definition = registry.prim_definition("T", &["FooAPI_1"]);
        assert_eq!(definition.applied_schemas(), ["FooAPI"]);
        assert_eq!(names(&definition), ["foo"]);
    }

    #[test]
    fn a_conflicting_built_in_drops_the_whole_entry() {
        let registry = versioned_registry();
        let definition = registry.prim_definition("T", &["BarAPI", "BazAPI"]);
        assert_eq!(definition.applied_schemas(), ["FooAPI", "BazAPI"]);
        assert_eq!(names(&definition), ["foo"]);
        // BarAPI itself was appended before its built-in conflicted: rolled back.
        let definition = registry.prim_definition("", &["FooAPI", "BarAPI", "BarAPI"]);
        assert_eq!(definition.applied_schemas(), ["FooAPI"]);
    }

    #[test]
    fn the_first_version_applied_wins() {
        let registry = versioned_registry();
        let definition = registry.prim_definition("", &["BarAPI", "FooAPI"]);
        assert_eq!(definition.applied_schemas(), ["BarAPI", "FooAPI_1"]);
        assert_eq!(names(&definition), ["bar", "foo1"]);
    }

    #[test]
    fn versions_conflict_per_instance_name() {
        let registry = versioned_registry();
        let definition =
            registry.prim_definition("", &["MultiAPI:a", "MultiAPI_1:b", "MultiAPI_1:a"]);
        assert_eq!(definition.applied_schemas(), ["MultiAPI:a", "MultiAPI_1:b"]);
        assert_eq!(names(&definition), ["m:a:x"]);
    }
}
