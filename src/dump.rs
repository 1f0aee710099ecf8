//! `luxlint dump`: what the reader (and, later, the composer) makes of one layer, as JSON
//! whose fields mean what `shared/conformance/README.md` defines, so it can be compared
//! with usd-core's answers field by field.

use std::path::Path;

use serde_json::{Map, Value as Json, json};

use crate::usda::model::{Fields, Layer, ListOp, ListOpKind, PrimSpec, PropertyKind, PropertySpec};
use crate::usda::{HeaderMode, read_layer_bytes};

/// How a layer file is read, from its extension: `.sdf` text is imported like
/// `Sdf.Layer.ImportFromString` does, everything else opened like `FindOrOpen`.
pub fn header_mode(path: &Path) -> HeaderMode {
    match path.extension().and_then(|e| e.to_str()) {
        Some("sdf") => HeaderMode::Import,
        _ => HeaderMode::Usda,
    }
}

/// The layer record for one file.
pub fn layer_record(path: &Path) -> Json {
    let mut record = Map::new();
    let result = std::fs::read(path)
        .map_err(|e| format!("cannot read the file: {e}"))
        .and_then(|bytes| {
            read_layer_bytes(&bytes, header_mode(path)).map_err(|e| {
                let text = String::from_utf8_lossy(&bytes);
                let index = crate::source::LineIndex::new(&text);
                let at = index.line_col(&text, e.offset as u32);
                format!("{}:{}: {}", at.line, at.column, e.message)
            })
        });
    match result {
        Ok(layer) => {
            record.insert("parses".into(), json!(true));
            record.insert("error".into(), Json::Null);
            add_layer_facts(&mut record, &layer);
        }
        Err(message) => {
            record.insert("parses".into(), json!(false));
            record.insert("error".into(), json!(message));
            for key in [
                "layerMetadata",
                "defaultPrim",
                "subLayers",
                "rootPrimNames",
                "prims",
                "properties",
            ] {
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

fn add_layer_facts(record: &mut Map<String, Json>, layer: &Layer) {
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
            &mut prims,
            &mut properties,
        );
    }
    record.insert("prims".into(), Json::Array(prims));
    record.insert("properties".into(), Json::Array(properties));
}

/// Depth-first pre-order: the prim, its properties, its children, then its variants.
fn walk(prim: &PrimSpec, path: &str, prims: &mut Vec<Json>, properties: &mut Vec<Json>) {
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
    properties.extend(prim.properties.iter().map(|p| property_record(p, path)));
    for child in &prim.children {
        let child_path = if path.ends_with('}') {
            format!("{path}{}", child.name)
        } else {
            format!("{path}/{}", child.name)
        };
        walk(child, &child_path, prims, properties);
    }
    for set in &prim.variant_sets {
        for variant in &set.variants {
            let variant_path = format!("{path}{{{}={}}}", set.name, variant.name);
            walk(&variant.prim, &variant_path, prims, properties);
        }
    }
}

fn list_op_record(op: &ListOp<String>) -> Json {
    let items = |kind| -> Vec<&str> {
        op.items(kind)
            .map(|e| e.items.iter().map(|i| i.value.as_str()).collect())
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

fn property_record(property: &PropertySpec, prim_path: &str) -> Json {
    let (kind, type_name, has_default, samples, connections, targets) = match &property.kind {
        PropertyKind::Attribute {
            type_name,
            default,
            time_samples,
            connections,
        } => (
            "attribute",
            json!(type_name.value),
            default.is_some(),
            time_samples.as_ref().map_or(0, |s| s.value.len()),
            connections.as_ref().map_or(Json::Null, list_op_record),
            Json::Null,
        ),
        PropertyKind::Relationship { targets } => (
            "relationship",
            Json::Null,
            false,
            0,
            Json::Null,
            targets.as_ref().map_or(Json::Null, list_op_record),
        ),
    };
    json!({
        "path": format!("{prim_path}.{}", property.name),
        "kind": kind,
        "typeName": type_name,
        "variability": property.variability.as_str(),
        "custom": property.custom,
        "hasDefault": has_default,
        "timeSamples": samples,
        "connections": connections,
        "targets": targets,
        "metadata": metadata_keys(&property.fields),
    })
}
