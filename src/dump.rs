//! `luxlint dump`: what the reader (and, later, the composer) makes of one layer, as JSON
//! whose fields mean what `shared/conformance/README.md` defines, so it can be compared
//! with usd-core's answers field by field.

use std::path::Path;

use serde_json::{Map, Value as Json, json};

use crate::compose::{LayerSet, Stage};
use crate::facts::collection::CollectionFacts;
use crate::facts::light_emission::{self, Time};
use crate::schema::{PropertyKind as SchemaPropertyKind, SchemaRegistry};
use crate::usda::model::{
    Fields, Layer, ListOp, ListOpKind, PrimSpec, PropertyKind, PropertySpec, Spanned,
};
use crate::usda::{HeaderMode, read_layer_bytes};
use crate::value::Value;

/// How a layer file is read, from its extension: `.sdf` text is imported like
/// `Sdf.Layer.ImportFromString` does, everything else opened like `FindOrOpen`.
pub fn header_mode(path: &Path) -> HeaderMode {
    match path.extension().and_then(|e| e.to_str()) {
        Some("sdf") => HeaderMode::Import,
        _ => HeaderMode::Usda,
    }
}

/// The layer facts of a [`layer_record`], as `../shared/conformance/README.md` names them.
pub const LAYER_FIELDS: &[&str] = &[
    "parses",
    "layerMetadata",
    "defaultPrim",
    "subLayers",
    "rootPrimNames",
    "prims",
    "properties",
];

/// The layer record for one file.
pub fn layer_record(path: &Path) -> Json {
    let mut record = Map::new();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"));
    let result = bytes.as_deref().map_err(Clone::clone).and_then(|bytes| {
        let layer = read_layer_bytes(bytes, header_mode(path)).map_err(|e| {
            let text = String::from_utf8_lossy(bytes);
            let index = crate::source::LineIndex::new(&text);
            let at = index.line_col(&text, e.offset as u32);
            format!("{}:{}: {}", at.line, at.column, e.message)
        })?;
        // A layer reads only from UTF-8.
        Ok((layer, std::str::from_utf8(bytes).unwrap_or_default()))
    });
    match result {
        Ok((layer, text)) => {
            record.insert("parses".into(), json!(true));
            record.insert("error".into(), Json::Null);
            add_layer_facts(&mut record, &layer, text);
            record.insert("stage".into(), stage_record(path));
        }
        Err(message) => {
            record.insert("parses".into(), json!(false));
            record.insert("error".into(), json!(message));
            for &key in LAYER_FIELDS[1..].iter().chain(&["stage"]) {
                record.insert(key.into(), Json::Null);
            }
        }
    }
    Json::Object(record)
}

fn metadata_keys(fields: &Fields) -> Json {
    let mut keys: Vec<&str> = fields
        .entries
        .iter()
        .filter(|f| f.registered)
        .map(|f| f.name.as_str())
        .collect();
    keys.sort_unstable();
    json!(keys)
}

/// `text` is the layer's.
fn add_layer_facts(record: &mut Map<String, Json>, layer: &Layer, text: &str) {
    record.insert("layerMetadata".into(), metadata_keys(&layer.fields));
    record.insert(
        "defaultPrim".into(),
        json!(layer.default_prim().filter(|p| !p.is_empty())),
    );
    record.insert(
        "subLayers".into(),
        json!(
            layer
                .sublayers
                .iter()
                .map(|s| s.asset_path.value.as_str())
                .collect::<Vec<_>>()
        ),
    );
    record.insert(
        "rootPrimNames".into(),
        json!(
            layer
                .root_prims
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
        ),
    );
    let mut prims = Vec::new();
    let mut properties = Vec::new();
    for prim in &layer.root_prims {
        walk(
            prim,
            &format!("/{}", prim.name),
            text,
            &mut prims,
            &mut properties,
        );
    }
    record.insert("prims".into(), Json::Array(prims));
    record.insert("properties".into(), Json::Array(properties));
}

/// Depth-first pre-order: the prim, its properties, its children, then its variants.
fn walk(
    prim: &PrimSpec,
    path: &str,
    text: &str,
    prims: &mut Vec<Json>,
    properties: &mut Vec<Json>,
) {
    prims.push(json!({
        "path": path,
        "specifier": prim.specifier.as_str(),
        "typeName": prim.type_name.value,
        "metadata": metadata_keys(&prim.fields),
        "variantSets": prim.variant_sets.iter().map(|s| json!({
            "name": s.name,
            "variants": s.variants.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    }));
    properties.extend(
        prim.properties
            .iter()
            .map(|p| property_record(p, path, text)),
    );
    for child in &prim.children {
        let child_path = if path.ends_with('}') {
            format!("{path}{}", child.name)
        } else {
            format!("{path}/{}", child.name)
        };
        walk(child, &child_path, text, prims, properties);
    }
    for set in &prim.variant_sets {
        for variant in &set.variants {
            let variant_path = format!("{path}{{{}={}}}", set.name, variant.name);
            walk(&variant.prim, &variant_path, text, prims, properties);
        }
    }
}

/// `path` gives an item's path.
fn list_op_record<'a, T: Clone + PartialEq>(
    op: &'a ListOp<T>,
    path: impl Fn(&'a Spanned<T>) -> &'a str,
) -> Json {
    let items = |kind| -> Vec<&str> {
        op.items(kind)
            .map(|e| e.items.iter().map(&path).collect())
            .unwrap_or_default()
    };
    if op.is_explicit() {
        return json!({ "explicit": items(ListOpKind::Explicit) });
    }
    let mut out = Map::new();
    for (name, kind) in [
        ("added", ListOpKind::Add),
        ("prepended", ListOpKind::Prepend),
        ("appended", ListOpKind::Append),
        ("deleted", ListOpKind::Delete),
        ("ordered", ListOpKind::Reorder),
    ] {
        let list = items(kind);
        if !list.is_empty() {
            out.insert(name.into(), json!(list));
        }
    }
    Json::Object(out)
}

fn property_record(property: &PropertySpec, prim_path: &str, text: &str) -> Json {
    let (kind, type_name, has_default, samples, connections, targets) = match &property.kind {
        PropertyKind::Attribute { default, .. } => (
            "attribute",
            json!(property.type_name()),
            default.is_some(),
            property.time_samples().map_or(0, |s| s.value.len()),
            property.connections().map_or(Json::Null, |op| {
                list_op_record(op, |item| item.value.as_str())
            }),
            Json::Null,
        ),
        PropertyKind::Relationship { targets } => (
            "relationship",
            Json::Null,
            false,
            0,
            Json::Null,
            targets
                .as_deref()
                .map_or(Json::Null, |op| list_op_record(op, |item| item.path(text))),
        ),
    };
    json!({
        "path": format!("{prim_path}.{}", property.name()),
        "kind": kind,
        "typeName": type_name,
        "variability": property.variability().as_str(),
        "custom": property.custom(),
        "hasDefault": has_default,
        "timeSamples": samples,
        "connections": connections,
        "targets": targets,
        "metadata": metadata_keys(property.fields()),
    })
}

/// The composed-stage record: `Usd.Stage.Open` on the layer, every payload loaded.
pub fn stage_record(path: &Path) -> Json {
    let mut layers = LayerSet::default();
    let root = match layers.load_closure(path) {
        Ok(root) => root,
        Err(e) => {
            return json!({
                "opens": false,
                "error": e.to_string(),
                "prims": null,
                "lights": null,
                "lightFilters": null,
            });
        }
    };
    let stage = Stage::compose(&layers, root);
    let registry = SchemaRegistry::get();
    let applied: Vec<Vec<String>> = stage
        .prims
        .iter()
        .map(|prim| registry.applied_schemas(prim.schema_type, &prim.api_schemas))
        .collect();
    let collections = CollectionFacts::for_stage(&stage);
    let mut prims = Vec::new();
    let mut lights = Vec::new();
    let mut light_filters = Vec::new();
    for (id, prim) in stage.prims.iter().enumerate() {
        let applied = &applied[id];
        if applied.iter().any(|s| s == "LightAPI") {
            lights.push(light_record(&stage, &collections, id));
        }
        if registry.prim_is_a(prim.schema_type, "LightFilter") {
            light_filters.push(light_record(&stage, &collections, id));
        }
        prims.push(json!({
            "path": prim.path.to_string(),
            "typeName": prim.type_name,
            "appliedSchemas": applied,
            "active": prim.active,
            "defined": prim.defined,
            "abstract": prim.is_abstract,
            "instanceProxy": prim.instance_proxy,
        }));
    }
    json!({
        "opens": true,
        "error": null,
        "prims": prims,
        "lights": lights,
        "lightFilters": light_filters,
    })
}

/// A number as the conformance records write it: non-finite values as strings.
pub fn number(v: f64) -> Json {
    match number_word(v) {
        Some(word) => json!(word),
        None => json!(v),
    }
}

/// The word JSON writes for a number it has no literal for ("nan", "inf", "-inf").
pub fn number_word(v: f64) -> Option<&'static str> {
    if v.is_nan() {
        Some("nan")
    } else if v.is_infinite() {
        Some(if v > 0.0 { "inf" } else { "-inf" })
    } else {
        None
    }
}

fn value_json(stage: &Stage, layer: Option<crate::compose::LayerId>, value: &Value) -> Json {
    match value {
        Value::Blocked | Value::Opaque => Json::Null,
        Value::Bool(b) => json!(b),
        Value::Int(i) => json!(i),
        Value::UInt(u) => json!(u),
        Value::Real(v, _) | Value::TimeCode(v) => number(*v),
        Value::Vector2(..)
        | Value::Vector3(..)
        | Value::Vector4(..)
        | Value::Vector2f(..)
        | Value::Vector3f(..)
        | Value::Matrix2(_)
        | Value::Matrix3(_)
        | Value::Matrix4(_) => Json::Array(value.as_vector().map_or_else(Vec::new, |entries| {
            entries.iter().copied().map(number).collect()
        })),
        Value::String(s) | Value::Path(s) | Value::PathExpression(s) => json!(s),
        Value::Token(s) => json!(s),
        Value::Asset(a) => {
            let resolved = stage
                .layers
                .resolve(a, layer)
                .map(|p| std::fs::canonicalize(&p).unwrap_or(p).display().to_string());
            json!({"assetPath": a, "resolved": resolved})
        }
        Value::Array(items) => {
            Json::Array(items.iter().map(|v| value_json(stage, layer, v)).collect())
        }
        Value::Dictionary(entries) => Json::Object(
            entries
                .iter()
                .map(|(k, v)| (k.clone(), value_json(stage, layer, v)))
                .collect(),
        ),
    }
}

/// The light's emission at the default time (`Get(Default)` values, time samples not
/// consulted): luxlint's own answer, which usd-core has no counterpart for.
fn emission_record(stage: &Stage, id: usize) -> Json {
    let inputs = light_emission::light_inputs(stage, SchemaRegistry::get(), id, Time::Default);
    match inputs.emission() {
        Ok(emission) => json!({
            "rgb": emission.rgb.map(number),
            "log2": emission.log2.map(number),
            "sizeFactor": number(emission.size_factor),
            "method": emission.method,
        }),
        Err(error) => json!({"error": error.to_string()}),
    }
}

/// The light API schemas' attributes valid on the prim, with `Get(Default)` values, and
/// the paths each of its collections includes (`ComputeIncludedPaths`, sorted).
fn light_record(stage: &Stage, collections: &CollectionFacts, id: usize) -> Json {
    let prim = &stage.prims[id];
    let registry = SchemaRegistry::get();
    let definition = registry.definition(prim.schema_type, &prim.api_schemas);
    let mut attributes = Map::new();
    for api in ["LightAPI", "ShapingAPI", "ShadowAPI"] {
        let Some(api_definition) = registry.schema_definition(api) else {
            continue;
        };
        // GetSchemaAttributeNames: the API's own attributes, not its built-ins' (nor its
        // overrides of theirs, such as LightAPI's collection:lightLink:includeRoot).
        let builtins = registry
            .schema(api)
            .map(|info| info.builtin_api_schemas().to_vec())
            .unwrap_or_default();
        let builtin_definition = registry.definition("", &builtins);
        for def in api_definition.properties() {
            if def.kind() != SchemaPropertyKind::Attribute
                || def.schema() != api
                || builtin_definition.property(def.name()).is_some()
            {
                continue;
            }
            let name = def.name();
            let authored = stage.property(prim, name);
            let defined = definition.property(name);
            if authored.is_none() && defined.is_none() {
                continue;
            }
            let value = match authored.as_ref().and_then(|p| stage.default_value(prim, p)) {
                Some(resolved) => {
                    let layer = prim.opinions[resolved.opinion].layer;
                    resolved
                        .value
                        .as_ref()
                        .map_or(Json::Null, |v| value_json(stage, Some(layer), v))
                }
                None => defined
                    .and_then(|d| d.fallback())
                    .map_or(Json::Null, |v| value_json(stage, None, v)),
            };
            attributes.insert(name.to_string(), value);
        }
    }
    let members: Map<String, Json> = collections
        .collection_names(id)
        .map(|name| {
            let paths = collections.included_paths(id, name);
            (name.to_owned(), json!(paths))
        })
        .collect();
    json!({
        "path": prim.path.to_string(),
        "typeName": prim.type_name,
        "attributes": attributes,
        "collections": members,
        "emission": emission_record(stage, id),
        "worldTransform": stage.world_transform(id).map(|m| {
            crate::facts::xform::gf_rows(&m)
                .iter()
                .flatten()
                .copied()
                .map(number)
                .collect::<Vec<_>>()
        }),
    })
}

/// The prim index graph luxlint builds for each of `prims` on the stage rooted at
/// `path`, one node per line in the format of `tools/prim_index_dump.py` (usd-core's
/// graph), so that the two diff per prim: a debugging aid for the composer.
pub fn prim_index_graphs(path: &Path, prims: &[String]) -> Result<String, String> {
    use crate::compose::{ArcKind, Indexer, PrimIndex};
    fn node_lines(
        indexer: &Indexer,
        index: &PrimIndex,
        scene_dir: &Path,
        n: usize,
        depth: usize,
        out: &mut String,
    ) {
        let node = &index.nodes[n];
        let arc = match node.arc {
            ArcKind::Root => "root",
            ArcKind::Inherit => "inherit",
            ArcKind::Variant => "variant",
            ArcKind::Reference => "reference",
            ArcKind::Payload => "payload",
            ArcKind::Specialize => "specialize",
        };
        let layer = &indexer.layers.get(indexer.stacks[node.stack].root).path;
        let layer = layer.strip_prefix(scene_dir).unwrap_or(layer);
        let flags = [
            (node.inert || node.culled, " inert"),
            (node.culled, " culled"),
            (node.due_to_ancestor, " ancestor"),
            (node.has_specs, " specs"),
        ];
        out.push_str(&format!(
            "{}{arc} {} {} ns={} sib={} r={}{}\n",
            "  ".repeat(depth),
            layer.display(),
            node.path,
            node.namespace_depth,
            node.sibling_num,
            node.restricted_depth,
            flags
                .iter()
                .filter(|(on, _)| *on)
                .map(|(_, f)| *f)
                .collect::<String>()
        ));
        for &c in &node.children {
            node_lines(indexer, index, scene_dir, c, depth + 1, out);
        }
    }
    let mut layers = LayerSet::default();
    let root = layers.load_closure(path).map_err(|e| e.to_string())?;
    let scene_dir = std::fs::canonicalize(path)
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_default();
    let mut indexer = Indexer::new(&layers, root);
    let mut out = String::new();
    for prim in prims {
        let mut index = indexer.pseudo_root_index();
        let names = crate::compose::path::elements(prim);
        for depth in 1..=names.len() {
            let prefix = crate::compose::path::join(&names[..depth]);
            index = indexer.compute_prim_index(&prefix, &index);
        }
        out.push_str(&format!("# {prim}\n"));
        node_lines(&indexer, &index, &scene_dir, 0, 0, &mut out);
    }
    Ok(out)
}
