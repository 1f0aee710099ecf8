//! attribute-type-mismatch: an attribute spec whose type differs from the attribute's
//! resolved type, as usd-core's `usdValidation:AttributeTypeMismatch` finds it. The
//! resolved type is the prim definition's when a schema defines the attribute (usd-core
//! then ignores every authored type), else the strongest spec's; every spec of another
//! type is reported, role included (`float3` is not `color3f`), aliases not (`Vec3f` is
//! `float3`).

use std::collections::HashMap;

use serde_json::{Value, json};

use crate::compose::LayerId;
use crate::lint::{
    AuthoredPrim, Category, Context, Data, Diagnostic, FixAvailability, Needs, Rule, RuleMeta,
    Severity,
};
use crate::schema::PropertyKind as SchemaPropertyKind;
use crate::source::Span;
use crate::usda::names::same_short_text;

pub const META: &RuleMeta = &RuleMeta {
    id: "attribute-type-mismatch",
    category: Category::Schema,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: Some("usdValidation:AttributeTypeMismatch"),
    summary: "an attribute is authored with a type other than its schema's",
    needs: Needs::EachPrim,
    options: &[],
    doc: include_str!("../../rules/attribute-type-mismatch.md"),
};

pub struct AttributeTypeMismatch;

/// The old spellings Sdf still reads and what they are (`Sdf.ValueTypeNames.Find(alias)`
/// in usd-core 26.11): the same value type name, so no mismatch. Role names are separate
/// types (`float3`, `color3f`, `point3f`), as are `PointIndex` and `Transform`.
const ALIASES: &[(&str, &str)] = &[
    ("Vec2i", "int2"),
    ("Vec3i", "int3"),
    ("Vec4i", "int4"),
    ("Vec2h", "half2"),
    ("Vec2f", "float2"),
    ("Vec2d", "double2"),
    ("Vec3h", "half3"),
    ("Vec3f", "float3"),
    ("Vec3d", "double3"),
    ("Vec4h", "half4"),
    ("Vec4f", "float4"),
    ("Vec4d", "double4"),
    ("PointFloat", "point3f"),
    ("NormalFloat", "normal3f"),
    ("VectorFloat", "vector3f"),
    ("ColorFloat", "color3f"),
    ("Point", "point3d"),
    ("Normal", "normal3d"),
    ("Vector", "vector3d"),
    ("Color", "color3d"),
    ("Quath", "quath"),
    ("Quatf", "quatf"),
    ("Quatd", "quatd"),
    ("Matrix2d", "matrix2d"),
    ("Matrix3d", "matrix3d"),
    ("Matrix4d", "matrix4d"),
    ("Frame", "frame4d"),
];

/// The value type name an authored type spells, as (scalar name, is array).
fn canonical(type_name: &str) -> (&str, bool) {
    let (scalar, is_array) = match type_name.strip_suffix("[]") {
        Some(scalar) => (scalar.trim_end(), true),
        None => (type_name, false),
    };
    let scalar = ALIASES
        .iter()
        .find(|(alias, _)| *alias == scalar)
        .map_or(scalar, |(_, name)| name);
    (scalar, is_array)
}

/// The same value type name (what Sdf's `SdfValueTypeName ==` compares).
fn same_type(a: &str, b: &str) -> bool {
    same_short_text(a.as_bytes(), b.as_bytes()) || canonical(a) == canonical(b)
}

/// One reported spec and every traversed prim whose attribute it belongs to.
struct Finding {
    diagnostic: Diagnostic,
    expected: String,
    authored: String,
    prims: Vec<String>,
}

impl Rule for AttributeTypeMismatch {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_prims(&self, _ctx: &Context, prims: &[AuthoredPrim], out: &mut Vec<Diagnostic>) {
        let mut findings: Vec<Finding> = Vec::new();
        let mut by_site: HashMap<(LayerId, Span), usize> = HashMap::new();
        for authored in prims {
            let prim = authored.prim;
            for (name, specs, defined) in authored.properties() {
                // usd-core's `GetAttributes()`: a schema relationship is never an attribute,
                // and an undefined property is whatever its strongest spec is.
                let (expected, schema) = match defined {
                    Some(def) if def.kind() == SchemaPropertyKind::Relationship => continue,
                    Some(def) => (def.type_name().unwrap_or_default(), Some(def.schema())),
                    None => match specs.first().and_then(|(_, spec)| spec.type_name()) {
                        Some(type_name) => (type_name, None),
                        None => continue,
                    },
                };
                for &(opinion, spec) in specs.iter() {
                    let authored = spec.type_name().unwrap_or_default();
                    if same_type(authored, expected) {
                        continue;
                    }
                    // Where it is declared: the type, or the name of a relationship.
                    let span = spec.type_span().unwrap_or_else(|| spec.name_span());
                    let layer = prim.opinions[opinion].layer;
                    if let Some(&index) = by_site.get(&(layer, span)) {
                        findings[index].prims.push(prim.path.to_string());
                        continue;
                    }
                    let declared = if authored.is_empty() {
                        "a relationship".to_string()
                    } else {
                        format!("`{authored}`")
                    };
                    let (message, help) = match schema {
                        Some(schema) => (
                            format!(
                                "`{name}` is declared {declared}, but {schema} defines it as `{expected}`"
                            ),
                            format!(
                                "declare it `{expected}`: usd-core reads it as `{expected}` and drops values of another type"
                            ),
                        ),
                        None => (
                            format!(
                                "`{name}` is declared {declared} here, but `{expected}` by a stronger opinion"
                            ),
                            format!("declare it `{expected}` in every layer"),
                        ),
                    };
                    let diagnostic = Diagnostic::new(META, message, layer, span)
                        .prim(&prim.path)
                        .property(name)
                        .help(help);
                    by_site.insert((layer, span), findings.len());
                    findings.push(Finding {
                        diagnostic,
                        expected: expected.to_string(),
                        authored: authored.to_string(),
                        prims: vec![prim.path.to_string()],
                    });
                }
            }
        }
        out.extend(findings.into_iter().map(|finding| {
            finding.diagnostic.data(json!({
                "expected": finding.expected,
                "authored": finding.authored,
                "prims": finding.prims,
            }))
        }));
    }

    /// A spec found in an earlier chunk is reported there, with the later chunks' prims
    /// added to its `prims`.
    fn merge_chunks(&self, chunks: &mut [Vec<Diagnostic>]) {
        let mut first: HashMap<(Option<LayerId>, Span), (usize, usize)> = HashMap::new();
        for chunk in 0..chunks.len() {
            let mut kept = Vec::with_capacity(chunks[chunk].len());
            for diagnostic in std::mem::take(&mut chunks[chunk]) {
                let site = (diagnostic.layer, diagnostic.span);
                let Some(&(earlier_chunk, index)) = first.get(&site) else {
                    first.insert(site, (chunk, kept.len()));
                    kept.push(diagnostic);
                    continue;
                };
                // Within a chunk a site is reported once, so the earlier is in a chunk done.
                let earlier = &mut chunks[earlier_chunk][index];
                let mut data = earlier.data.as_ref().map_or(Value::Null, Data::value);
                let later = diagnostic.data.as_ref().map_or(Value::Null, Data::value);
                if let (Some(prims), Some(more)) =
                    (data["prims"].as_array_mut(), later["prims"].as_array())
                {
                    prims.extend(more.iter().cloned());
                }
                earlier.data = Some(Data::new(&data));
            }
            chunks[chunk] = kept;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aliases_are_the_same_type_and_roles_are_not() {
        assert!(same_type("Vec3f", "float3"));
        assert!(same_type("ColorFloat[]", "color3f[]"));
        assert!(same_type("Point", "point3d"));
        assert!(!same_type("float3", "color3f"));
        assert!(!same_type("float", "double"));
        assert!(!same_type("float", "float[]"));
        assert!(!same_type("PointIndex", "int"));
        assert!(!same_type("Transform", "frame4d"));
        assert!(!same_type("", "float"));
    }
}
