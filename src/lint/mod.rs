//! The lint engine: the `Rule` trait, diagnostics, and the context rules read from.
//! Rules never parse: they read the composed stage and the facts computed from it.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use serde::Serialize;

use std::collections::HashMap;
use std::hash::BuildHasherDefault;
use std::sync::{Arc, OnceLock};

use crate::compose::path::PrimPath;
use crate::compose::{LayerId, Opinion, Prim, Stage};
use crate::facts::collection::CollectionFacts;
use crate::schema::{PrimDefinition, SchemaRegistry};
use crate::source::Span;
use crate::usda::names::{Name, NameHasher};

pub mod config;
mod engine;
pub mod suppress;

pub(crate) use engine::map_in_parallel;
pub use engine::{AuthoredPrim, Light, WORKER_STACK_BYTES, run_rules};

pub use config::{Config, ConfigError, RuleSettings};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Info,
    Warning,
    Error,
}

impl Severity {
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "info",
        }
    }

    pub fn parse(s: &str) -> Option<Severity> {
        Some(match s {
            "error" => Severity::Error,
            "warning" => Severity::Warning,
            "info" => Severity::Info,
            _ => return None,
        })
    }
}

/// Whether a rule can fix what it finds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FixAvailability {
    None,
    Safe,
    Unsafe,
}

impl FixAvailability {
    pub fn as_str(self) -> &'static str {
        match self {
            FixAvailability::None => "none",
            FixAvailability::Safe => "safe",
            FixAvailability::Unsafe => "unsafe",
        }
    }
}

/// What a rule is about, for `select` / `ignore` by category.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Category {
    Composition,
    Schema,
    Fallback,
    MaterialSync,
    Linking,
    Emission,
    Shaping,
    Suppression,
}

impl Category {
    pub fn as_str(self) -> &'static str {
        match self {
            Category::Composition => "composition",
            Category::Schema => "schema",
            Category::Fallback => "fallback",
            Category::MaterialSync => "material-sync",
            Category::Linking => "linking",
            Category::Emission => "emission",
            Category::Shaping => "shaping",
            Category::Suppression => "suppression",
        }
    }

    pub const ALL: [Category; 8] = [
        Category::Composition,
        Category::Schema,
        Category::Fallback,
        Category::MaterialSync,
        Category::Linking,
        Category::Emission,
        Category::Shaping,
        Category::Suppression,
    ];
}

/// Which prims a rule needs: the engine runs a rule only when such prims exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Needs {
    /// Runs once per file (composition errors, syntax).
    File,
    /// Prims with LightAPI applied (directly, through a type's built-ins, or MeshLightAPI /
    /// VolumeLightAPI); the rule walks them itself ([`Rule::check`]), for findings that
    /// relate lights to each other or to other prims.
    Lights,
    /// Each light on its own: the engine calls [`Rule::check_light`] once per light, in
    /// stage order, in one walk shared by every such rule (the light's facts, such as its
    /// emission, are computed once for all of them).
    EachLight,
    /// Every prim (rules that look for lights where they should not be, or typos); the
    /// rule walks them itself.
    AllPrims,
    /// Each traversed prim with its authored properties and their definitions: the engine
    /// calls [`Rule::check_prims`] on chunks of them in stage order, in one walk shared by
    /// every such rule (a prim's properties are gathered and looked up once for all of
    /// them), then [`Rule::merge_chunks`] on each rule's findings chunk by chunk.
    EachPrim,
}

/// A rule's stable facts; its doc lives in `rules/<id>.md`.
#[derive(Debug)]
pub struct RuleMeta {
    pub id: &'static str,
    pub category: Category,
    pub severity: Severity,
    pub fix: FixAvailability,
    /// The usd-core validator it corresponds to, if any.
    pub usd_core: Option<&'static str>,
    pub summary: &'static str,
    pub needs: Needs,
    /// Option names the rule accepts under `[rules.<id>]` in luxlint.toml.
    pub options: &'static [&'static str],
    /// `rules/<id>.md`: what it does, why it matters, examples (run by the tests), fix.
    pub doc: &'static str,
}

/// One text replacement in one file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Edit {
    #[serde(skip)]
    pub layer: LayerId,
    pub span: Span,
    pub replacement: String,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Fix {
    pub applicability: FixAvailability,
    pub message: String,
    pub edits: Vec<Edit>,
}

/// A secondary location (the weaker layer where an API was expected, the arc origin).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Label {
    pub layer: LayerId,
    pub span: Span,
    pub message: String,
}

/// What a rule reports, pointing at the strongest authored opinion that causes it.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub rule: &'static str,
    pub severity: Severity,
    pub message: String,
    /// None for a file-level diagnostic in a file that has no layer (unreadable).
    pub layer: Option<LayerId>,
    pub span: Span,
    pub prim: Option<FindingPrim>,
    pub property: Option<FindingProperty>,
    pub labels: Vec<Label>,
    /// Most rules' help is a fixed text: borrowed, not copied into each of 10^5 findings.
    pub help: Option<Cow<'static, str>>,
    /// Boxed: most findings have none, and 10^5 findings are copied a few times.
    pub fix: Option<Box<Fix>>,
    /// Numbers the diagnostic rests on (emission rules), for the JSON report.
    pub data: Option<Data>,
}

/// The prim a finding is about: most often the stage's own path, shared (a count, where a
/// copy of its text was a heap block per finding, 10^5 of them), else a text (a
/// composition error's prim, an unused suppression's scope). Read as its text. The rare text is boxed twice, so that
/// either is one pointer and a finding's prim two words.
#[derive(Clone)]
pub enum FindingPrim {
    Path(PrimPath),
    Text(Box<Box<str>>),
}

impl std::ops::Deref for FindingPrim {
    type Target = str;

    fn deref(&self) -> &str {
        match self {
            FindingPrim::Path(path) => path.as_str(),
            FindingPrim::Text(text) => text,
        }
    }
}

impl From<&PrimPath> for FindingPrim {
    fn from(path: &PrimPath) -> Self {
        FindingPrim::Path(path.clone())
    }
}

impl std::fmt::Display for FindingPrim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            // The path's own Display does not keep its text for a single print.
            FindingPrim::Path(path) => path.fmt(f),
            FindingPrim::Text(text) => f.write_str(text),
        }
    }
}

/// The parts a finding's shared-or-text field has in common: made from a text (boxed
/// twice), printed for debugging and serialized as that text.
macro_rules! finding_text {
    ($field:ident) => {
        impl From<&str> for $field {
            fn from(text: &str) -> Self {
                $field::Text(Box::new(text.into()))
            }
        }

        impl From<&String> for $field {
            fn from(text: &String) -> Self {
                $field::from(text.as_str())
            }
        }

        impl From<String> for $field {
            fn from(text: String) -> Self {
                $field::Text(Box::new(text.into_boxed_str()))
            }
        }

        impl std::fmt::Debug for $field {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{:?}", &**self)
            }
        }

        impl Serialize for $field {
            fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.serialize_str(self)
            }
        }
    };
}

finding_text!(FindingPrim);

/// The property a finding is about: most often the name as its layer interned it, shared
/// (a count, where a copy of its text was a heap block per finding, 10^5 of them), or a
/// rule's constant name (`FindingProperty::Constant(&NAME)`), else a text. Read as its
/// text. The text is boxed twice, so that each is one pointer and a finding's property
/// two words (a `String` was three).
#[derive(Clone)]
pub enum FindingProperty {
    Name(Name),
    Constant(&'static &'static str),
    Text(Box<Box<str>>),
}

impl std::ops::Deref for FindingProperty {
    type Target = str;

    fn deref(&self) -> &str {
        match self {
            FindingProperty::Name(name) => name,
            FindingProperty::Constant(name) => name,
            FindingProperty::Text(text) => text,
        }
    }
}

impl From<&Name> for FindingProperty {
    fn from(name: &Name) -> Self {
        FindingProperty::Name(name.clone())
    }
}

impl std::fmt::Display for FindingProperty {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self)
    }
}

finding_text!(FindingProperty);

/// The numbers a diagnostic rests on, kept as compact JSON text: as a
/// `serde_json::Value` map each was about a kilobyte of heap, and 10^4 to 10^5
/// findings of a large layer carry one. Serialized, it is the value again.
#[derive(Clone, Debug, PartialEq)]
pub struct Data(Box<str>);

impl Data {
    pub fn new(value: &serde_json::Value) -> Data {
        // The same text as `to_string`, written into a byte buffer rather than through
        // Display's formatter adapter.
        let text = serde_json::to_string(value).unwrap_or_default();
        Data(text.into())
    }

    /// The numbers as compact JSON text (serde_json's, keys sorted).
    pub fn compact(&self) -> &str {
        &self.0
    }

    /// The numbers as a JSON value (exactly the ones given: serde_json reads floats
    /// back bit for bit with `float_roundtrip`).
    pub fn value(&self) -> serde_json::Value {
        serde_json::from_str(&self.0).unwrap_or(serde_json::Value::Null)
    }
}

/// Writes a [`Data`] object straight into its compact text: the text [`Data::new`] makes
/// of the same `serde_json` map, without building the map (a map of a few numbers, built
/// only to be written, was most of the cost of a per-light finding). Keys must come in
/// the order such a map sorts them.
pub struct DataWriter {
    text: Vec<u8>,
    /// The last key of the object being written ("" before its first).
    last_key: &'static str,
}

impl Default for DataWriter {
    fn default() -> Self {
        DataWriter::open(Vec::with_capacity(128))
    }
}

impl DataWriter {
    /// Starts an object at the end of `text`.
    fn open(mut text: Vec<u8>) -> Self {
        text.push(b'{');
        DataWriter { text, last_key: "" }
    }

    fn key(&mut self, key: &'static str) {
        debug_assert!(self.last_key < key, "keys out of order: {key}");
        debug_assert!(key.bytes().all(|b| b.is_ascii_alphanumeric()));
        if !self.last_key.is_empty() {
            self.text.push(b',');
        }
        self.last_key = key;
        self.text.push(b'"');
        self.text.extend_from_slice(key.as_bytes());
        self.text.extend_from_slice(b"\":");
    }

    fn write_number(&mut self, value: f64) {
        match crate::dump::number_word(value) {
            Some(word) => self.write(word),
            None => self.write(&value),
        }
    }

    fn write<T: Serialize + ?Sized>(&mut self, value: &T) {
        // Writing into a Vec cannot fail, and every value here serializes.
        let _ = serde_json::to_writer(&mut self.text, value);
    }

    /// A number as [`crate::dump::number`] gives it (inf and nan as words).
    pub fn number(&mut self, key: &'static str, value: f64) -> &mut Self {
        self.key(key);
        self.write_number(value);
        self
    }

    /// An array of numbers, each as [`Self::number`] writes it.
    pub fn numbers(&mut self, key: &'static str, values: &[f64]) -> &mut Self {
        self.key(key);
        self.text.push(b'[');
        for (at, &value) in values.iter().enumerate() {
            if at > 0 {
                self.text.push(b',');
            }
            self.write_number(value);
        }
        self.text.push(b']');
        self
    }

    /// Any other value, as serde_json writes it.
    pub fn value<T: Serialize + ?Sized>(&mut self, key: &'static str, value: &T) -> &mut Self {
        self.key(key);
        self.write(value);
        self
    }

    /// A nested object, its keys written by `fill`.
    pub fn object(&mut self, key: &'static str, fill: impl FnOnce(&mut DataWriter)) -> &mut Self {
        self.key(key);
        let mut inner = DataWriter::open(std::mem::take(&mut self.text));
        fill(&mut inner);
        inner.text.push(b'}');
        self.text = inner.text;
        self
    }

    /// The object's text as a diagnostic's data.
    pub fn finish(mut self) -> Data {
        self.text.push(b'}');
        // serde_json writes UTF-8, and keys are ASCII.
        Data(String::from_utf8(self.text).unwrap_or_default().into())
    }
}

impl Serialize for Data {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.value().serialize(serializer)
    }
}

impl Diagnostic {
    pub fn new(meta: &RuleMeta, message: impl Into<String>, layer: LayerId, span: Span) -> Self {
        Diagnostic {
            rule: meta.id,
            severity: meta.severity,
            message: message.into(),
            layer: Some(layer),
            span,
            prim: None,
            property: None,
            labels: Vec::new(),
            help: None,
            fix: None,
            data: None,
        }
    }

    /// The prim: the stage's path (shared) or a prim's text.
    pub fn prim(mut self, prim: impl Into<FindingPrim>) -> Self {
        self.prim = Some(prim.into());
        self
    }

    /// The property: its layer's interned name (shared) or a text.
    pub fn property(mut self, name: impl Into<FindingProperty>) -> Self {
        self.property = Some(name.into());
        self
    }

    pub fn help(mut self, help: impl Into<Cow<'static, str>>) -> Self {
        self.help = Some(help.into());
        self
    }

    pub fn label(mut self, layer: LayerId, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            layer,
            span,
            message: message.into(),
        });
        self
    }

    pub fn fix(mut self, fix: Fix) -> Self {
        self.fix = Some(Box::new(fix));
        self
    }

    pub fn data(mut self, data: serde_json::Value) -> Self {
        self.data = Some(Data::new(&data));
        self
    }

    /// [`Self::data`] written straight into its text by a [`DataWriter`].
    pub fn written_data(mut self, data: DataWriter) -> Self {
        self.data = Some(data.finish());
        self
    }
}

/// A lint rule. One rule per file in `src/rules/`, listed once in `src/rules/mod.rs`.
/// A rule whose `needs` is [`Needs::EachLight`] implements `check_light`; one whose
/// `needs` is [`Needs::EachPrim`], `check_prims` (and `merge_chunks` when a finding
/// depends on earlier prims); any other, `check`.
pub trait Rule: Sync {
    fn meta(&self) -> &'static RuleMeta;

    /// Checks the whole stage.
    fn check(&self, _ctx: &Context, _out: &mut Vec<Diagnostic>) {}

    /// Checks one light.
    fn check_light(&self, _ctx: &Context, _light: &Light, _out: &mut Vec<Diagnostic>) {}

    /// Checks a chunk of consecutive traversed prims, in stage order.
    fn check_prims(&self, _ctx: &Context, _prims: &[AuthoredPrim], _out: &mut Vec<Diagnostic>) {}

    /// Makes the findings of the chunks, in stage order, what one walk over every prim
    /// would have found: a rule that reports a spec shared by several prims once keeps the
    /// first chunk's finding. Each chunk's findings stay as they are by default.
    fn merge_chunks(&self, _chunks: &mut [Vec<Diagnostic>]) {}
}

/// What rules read: the composed stage, the schema registry and the rule's options.
pub struct Context<'s, 'a> {
    pub stage: &'s Stage<'a>,
    pub registry: &'static SchemaRegistry,
    pub config: &'s Config,
    /// Prim ids with LightAPI applied, in stage order (computed once per file).
    pub lights: Vec<usize>,
    /// Each prim's definition (type + apiSchemas, applied schemas, properties),
    /// shared between prims with the same schemas.
    definitions: Vec<Arc<PrimDefinition<'static>>>,
    /// Collection settings, membership queries and expansions, shared by the
    /// linking rules so each collection is resolved once per file.
    collections: OnceLock<CollectionFacts<'s, 'a>>,
    /// Which prims are in the scene, see [`Context::in_scene`].
    in_scene: Vec<bool>,
}

/// Each prim's definition. Prims share a few types and `apiSchemas` lists: each distinct
/// pair is asked of the registry once (a key built, a lock taken), not once per prim.
fn definitions_of<'a>(
    registry: &'static SchemaRegistry,
    prims: &[Prim<'a>],
) -> Vec<Arc<PrimDefinition<'static>>> {
    let mut asked: HashMap<
        (&str, &[&'a str]),
        Arc<PrimDefinition<'static>>,
        BuildHasherDefault<NameHasher>,
    > = HashMap::default();
    prims
        .iter()
        .map(|p| {
            let key = (p.schema_type, &*p.api_schemas);
            let definition = asked
                .entry(key)
                .or_insert_with(|| registry.definition(p.schema_type, &p.api_schemas));
            Arc::clone(definition)
        })
        .collect()
}

impl<'s, 'a> Context<'s, 'a> {
    pub fn new(stage: &'s Stage<'a>, config: &'s Config) -> Self {
        let registry = SchemaRegistry::get();
        // A range of the prims on each of the stage's threads: on one, 10^5 prims kept
        // the other core waiting before the rules.
        let threads = stage.threads();
        let ranges = crate::compose::even_ranges(stage.prims.len(), threads);
        let parts = map_in_parallel(&ranges, threads, |range| {
            let definitions = definitions_of(registry, &stage.prims[range.clone()]);
            let lights: Vec<usize> = (range.clone())
                .zip(&definitions)
                .filter(|(_, definition)| definition.has_applied("LightAPI"))
                .map(|(id, _)| id)
                .collect();
            (definitions, lights)
        });
        // The first range's vectors kept, the others appended (one range: no copy).
        let mut parts = parts.into_iter();
        let (mut definitions, mut lights) = parts.next().unwrap_or_default();
        for (part_definitions, part_lights) in parts {
            definitions.extend(part_definitions);
            lights.extend(part_lights);
        }
        // Prims are in pre-order: a parent's answer is known before its children's.
        let mut in_scene: Vec<bool> = Vec::with_capacity(stage.prims.len());
        for prim in &stage.prims {
            let parent_in_scene = prim.parent.is_none_or(|parent| in_scene[parent]);
            in_scene.push(parent_in_scene && prim.active && prim.defined && !prim.is_abstract);
        }
        Context {
            stage,
            registry,
            config,
            lights,
            definitions,
            collections: OnceLock::new(),
            in_scene,
        }
    }

    /// Whether the prim is on the walk usd-core's validators make,
    /// `Usd.PrimRange(stage, TraverseInstanceProxies(PrimDefaultPredicate))`: it and every
    /// ancestor active, loaded (every payload is), defined and not abstract. The walk prunes
    /// at the first prim that fails, which matters for instance proxies: a proxy takes
    /// `IsDefined` from its prototype, so below an instance that is not defined itself (an
    /// `over` ancestor) it passes on its own, yet is never visited.
    pub fn in_scene(&self, id: usize) -> bool {
        self.in_scene.get(id).copied().unwrap_or(false)
    }

    /// Called by the engine once every whole-stage rule has run, while the per-light walk
    /// may still be going: frees the caches only whole-stage rules (the linking rules) fill,
    /// 40 MB on the light-heavy bench, which need not last until the findings merge. A
    /// later ask computes the same answer again.
    pub(crate) fn whole_stage_rules_done(&self) {
        if let Some(facts) = self.collections.get() {
            facts.forget_cached();
        }
    }

    /// The stage's collection facts, built on first use.
    pub fn collections(&self) -> &CollectionFacts<'s, 'a> {
        self.collections
            .get_or_init(|| CollectionFacts::with_definitions(self.stage, &self.definitions))
    }

    pub fn prim(&self, id: usize) -> &Prim<'a> {
        &self.stage.prims[id]
    }

    /// Prim `id`'s definition: `GetAppliedSchemas()` and every schema property.
    pub fn definition(&self, id: usize) -> &PrimDefinition<'static> {
        &self.definitions[id]
    }

    /// Whether prim `id` has LightAPI applied (a binary search: `lights` is sorted).
    pub fn is_light(&self, id: usize) -> bool {
        self.lights.binary_search(&id).is_ok()
    }

    /// `UsdPrim::IsA(base)` for prim `id` (its type after `fallbackPrimTypes`).
    pub fn is_a(&self, id: usize, base: &str) -> bool {
        self.definitions[id].is_a(base)
    }

    pub fn has_applied(&self, id: usize, schema: &str) -> bool {
        self.definitions[id].has_applied(schema)
    }

    pub fn layer_path(&self, layer: LayerId) -> &Path {
        &self.stage.layers.get(layer).path
    }

    /// The strongest opinion of the prim that authors its header (`def Type "name"`).
    pub fn prim_site(&self, id: usize) -> Option<(LayerId, Span)> {
        let prim = self.prim(id);
        prim.opinions
            .iter()
            .find(|o| o.layer == self.stage.root_layer)
            .or(prim.opinions.first())
            .map(|o: &Opinion| (o.layer, o.spec.name_span))
    }

    /// The rule's option `name`, if configured.
    pub fn option(&self, rule: &str, name: &str) -> Option<&toml::Value> {
        self.config
            .rules
            .get(rule)
            .and_then(|r| r.options.get(name))
    }

    /// The layer whose opinion is strongest for prim `id` about `name`: its type name.
    pub fn type_site(&self, id: usize) -> Option<(LayerId, Span)> {
        let prim = self.prim(id);
        prim.opinions
            .iter()
            .find(|o| !o.spec.type_name.value.is_empty())
            .map(|o| (o.layer, o.spec.type_name.span))
    }
}

/// The path of a file relative to the working directory when possible, for reports.
pub fn display_path(path: &Path) -> PathBuf {
    // Asked once per diagnostic: the working directory is read once per process
    // (luxlint never changes it).
    static WORKING_DIRECTORY: OnceLock<Option<PathBuf>> = OnceLock::new();
    WORKING_DIRECTORY
        .get_or_init(|| std::env::current_dir().ok())
        .as_deref()
        .and_then(|cwd| path.strip_prefix(cwd).ok().map(Path::to_path_buf))
        .unwrap_or_else(|| path.to_path_buf())
}

impl Context<'_, '_> {
    /// The value a renderer sees at the default time: authored, else the prim definition's
    /// fallback.
    pub fn resolved_default(&self, id: usize, name: &str) -> Option<crate::value::Value> {
        let prim = self.prim(id);
        if let Some(property) = self.stage.property(prim, name)
            && let Some(resolved) = self.stage.default_value(prim, &property)
        {
            return resolved.value;
        }
        self.registry
            .definition(prim.schema_type, &prim.api_schemas)
            .property(name)
            .and_then(|d| d.fallback().cloned())
    }
}

/// "at time 12" for a sample, "" for the default, to finish a message.
pub fn at_time(time: Option<f64>) -> String {
    time.map_or_else(String::new, |t| format!(" at time {t}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A context built over a stage composed on threads (its prims in ranges, one a
    /// thread) holds what one built on one thread holds: every prim's definition, the
    /// lights in stage order, and the prims in the scene.
    #[test]
    fn a_context_on_threads_is_the_one_thread_context() {
        use crate::compose::{Indexer, Split};
        let mut text =
            String::from("#usda 1.0\nclass \"Hidden\" {\n def SphereLight \"Inside\" {\n }\n}\n");
        for k in 0..40 {
            let light = ["def RectLight", "def Xform", "over DiskLight", "def Scope"][k % 4];
            text.push_str(&format!(
                "{light} \"P{k}\" {{\n def SphereLight \"L\" {{\n }}\n}}\n"
            ));
        }
        let scene = crate::test_scene::Scene::new("threaded-context", &[("root.usda", &text)]);
        let (layers, root) = scene.load();
        let config = Config::default();
        let serial = Stage::compose(&layers, root);
        let one = Context::new(&serial, &config);
        assert_eq!(serial.threads(), 1);
        for threads in [2, 3] {
            let split = Split {
                threads,
                min_children: 2,
            };
            let stage = Stage::compose_split(Indexer::new(&layers, root), split);
            let many = Context::new(&stage, &config);
            assert_eq!(stage.threads(), threads);
            assert_eq!(many.lights, one.lights);
            assert_eq!(many.in_scene, one.in_scene);
            assert_eq!(many.definitions.len(), one.definitions.len());
            for (a, b) in many.definitions.iter().zip(&one.definitions) {
                assert!(Arc::ptr_eq(a, b));
            }
        }
        assert!(one.lights.len() > 40);
    }

    /// A finding's prim given as the stage's path is that path, its text not copied;
    /// given as a text it reads, prints and serializes as the path spelled the same does.
    #[test]
    fn a_finding_s_prim_is_the_stage_s_path_or_its_text() {
        let spelled = "/World/Lights/Key";
        let path = PrimPath::from_text(spelled);
        let shared = FindingPrim::from(&path);
        assert!(std::ptr::eq(shared.as_ptr(), path.as_str().as_ptr()));
        assert_eq!(&*shared, spelled);
        let texts = [
            FindingPrim::from(spelled),
            FindingPrim::from(&spelled.to_string()),
            FindingPrim::from(spelled.to_string()),
        ];
        for text in texts {
            assert_eq!(&*text, spelled);
            assert_eq!(format!("{text} {text:?}"), format!("{shared} {shared:?}"));
            assert_eq!(
                serde_json::to_string(&text).unwrap(),
                serde_json::to_string(&shared).unwrap()
            );
        }
        assert_eq!(format!("{shared:?}"), format!("{spelled:?}"));
        assert_eq!(
            serde_json::to_string(&shared).unwrap(),
            format!("\"{spelled}\"")
        );
    }

    /// A finding's property given as an interned name or a constant is that text, not a
    /// copy; given as a text it reads, prints and serializes as the name spelled the same
    /// does. Each is two words, and a finding no larger than it was with a `String`.
    #[test]
    fn a_finding_s_property_is_a_shared_name_or_its_text() {
        const SPELLED: &str = "inputs:shaping:cone:angle";
        let name = Name::new(SPELLED);
        let shared = FindingProperty::from(&name);
        assert!(std::ptr::eq(shared.as_ptr(), name.as_ptr()));
        let constant = FindingProperty::Constant(&SPELLED);
        assert!(std::ptr::eq(constant.as_ptr(), SPELLED.as_ptr()));
        let texts = [
            FindingProperty::from(SPELLED),
            FindingProperty::from(&SPELLED.to_string()),
            FindingProperty::from(SPELLED.to_string()),
            constant,
        ];
        for text in texts {
            assert_eq!(&*text, SPELLED);
            assert_eq!(format!("{text} {text:?}"), format!("{shared} {shared:?}"));
            assert_eq!(
                serde_json::to_string(&text).unwrap(),
                serde_json::to_string(&shared).unwrap()
            );
        }
        assert_eq!(format!("{shared:?}"), format!("{SPELLED:?}"));
        assert_eq!(
            std::mem::size_of::<Option<FindingProperty>>(),
            2 * std::mem::size_of::<usize>()
        );
        assert!(std::mem::size_of::<Diagnostic>() <= 168);
    }

    /// The written text is the text of the same map through serde_json, for the numbers
    /// JSON has no literal for, signed zeros, nulls, strings that need escapes and a
    /// nested object.
    #[test]
    fn written_data_is_the_serialized_map() {
        let number = crate::dump::number;
        let values = [
            0.1,
            -0.0,
            1e300,
            5e-324,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
        ];
        for (at, &value) in values.iter().enumerate() {
            let time = (at % 2 == 0).then_some(value);
            let name = format!("xformOp:\"{at}\"\\");
            let mut writer = DataWriter::default();
            writer
                .numbers("all", &values)
                .object("inner", |inner| {
                    inner.number("a", value).value("b", &None::<f64>);
                })
                .value("op", &Some(&name))
                .value("time", &time)
                .number("value", value);
            let map = serde_json::json!({
                "value": number(value),
                "time": time,
                "op": Some(&name),
                "inner": {"b": None::<f64>, "a": number(value)},
                "all": values.map(number),
            });
            assert_eq!(writer.finish(), Data::new(&map), "{value}");
        }
    }
}
