//! The schema registry against usd-core (when it is installed) and against
//! the UsdLux facts a lighting TD relies on (always).

#[path = "support/cross_check.rs"]
mod cross_check;
use luxlint::schema::{PropertyKind, SchemaKind, SchemaRegistry, Variability};
use luxlint::value::{Precision, Value};
use serde_json::Value as Json;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn run_tool(script: &str, args: &[&str]) -> Vec<u8> {
    let output = Command::new("python3")
        .arg(repo_root().join("tools").join(script))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("running {script}: {e}"));
    assert!(
        output.status.success(),
        "{script} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output.stdout
}

#[test]
fn committed_registry_matches_a_fresh_extraction() {
    if let Some(reason) = cross_check::usd_core_missing() {
        cross_check::skip("committed_registry_matches_a_fresh_extraction", &reason);
        return;
    }
    let fresh: PathBuf = std::env::temp_dir().join(format!(
        "luxlint-registry-{}-{:?}.json",
        std::process::id(),
        std::thread::current().id()
    ));
    let fresh_arg = fresh.to_string_lossy().into_owned();
    run_tool("extract_schema.py", &[&fresh_arg]);
    let fresh_text = std::fs::read_to_string(&fresh).expect("extractor wrote its output");
    let _ = std::fs::remove_file(&fresh);
    let committed = std::fs::read_to_string(repo_root().join("rules/schema/registry.json"))
        .expect("rules/schema/registry.json is committed");
    if fresh_text != committed {
        let first_difference = fresh_text
            .lines()
            .zip(committed.lines())
            .position(|(a, b)| a != b)
            .map_or("in length".to_owned(), |line| {
                format!("at line {}", line + 1)
            });
        panic!(
            "rules/schema/registry.json is stale (differs {first_difference}); \
             rerun python3 tools/extract_schema.py"
        );
    }
}

/// Decodes a cross-check fact's fallback with the registry's own loader, by
/// wrapping it in a one-schema, one-spec registry document.
fn decode_fallback(type_name: &str, fallback: &Json) -> Result<Value, String> {
    let document = serde_json::json!({
        "format": 1, "usd_version": "x",
        "schemas": {"X": {"kind": "concrete_typed", "family": "X", "version": 0,
                          "tf_type": "X", "bases": [], "api_schemas": [],
                          "properties": {"x": "X.x"}}},
        "specs": {"X.x": {"kind": "attribute", "type": type_name,
                          "variability": "varying", "fallback": fallback}},
    });
    let registry = SchemaRegistry::from_json(&document.to_string()).map_err(|e| e.to_string())?;
    registry
        .schema_definition("X")
        .and_then(|d| d.property("x").and_then(|p| p.fallback().cloned()))
        .ok_or_else(|| "no fallback".to_owned())
}

/// Equality that treats NaN as equal to NaN (fallbacks may be NaN).
fn same_value(a: &Value, b: &Value) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn strings(json: &Json) -> Vec<String> {
    json.as_array()
        .map(|items| {
            items
                .iter()
                .filter_map(|item| item.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default()
}

/// The entries tools/schema_crosscheck.py asks `UsdPrim.CanApplyAPI` about.
const CAN_APPLY: [&str; 25] = [
    "ShadowAPI",
    "VisibilityAPI",
    "ParticleFieldKernelGaussianSurfletAPI",
    "HydraGenerativeProceduralAPI",
    "HydraRenderPassAPI",
    "CollectionAPI:x",
    "CollectionAPI:includes",
    "CollectionAPI:a:includes",
    "CollectionAPI:includes:a",
    "CollectionAPI:expansionRule",
    "CollectionAPI:collection",
    "CollectionAPI:__INSTANCE_NAME__",
    "CollectionAPI:a::b",
    "CollectionAPI:1a",
    "CollectionAPI:a-b",
    "CollectionAPI:lumière",
    "CollectionAPI:",
    "CollectionAPI",
    "ShadowAPI:foo",
    "BackPlateAPI:plate",
    "CoordSysAPI:binding",
    "SemanticsLabelsAPI:labels",
    "Bogus",
    "ClipsAPI",
    "Xform",
];

fn compare_case(
    registry: &SchemaRegistry,
    case: &Json,
    facts: &[Json],
    problems: &mut Vec<String>,
) {
    let type_name = case["type"].as_str().unwrap_or_default();
    let authored = strings(&case["api_schemas"]);
    let label = format!("{type_name:?} + {authored:?}");
    let definition = registry.prim_definition(type_name, &authored);

    let expected_applied = strings(&case["applied"]);
    if definition.applied_schemas() != expected_applied.as_slice() {
        problems.push(format!(
            "{label}: applied {:?}, usd-core {expected_applied:?}",
            definition.applied_schemas()
        ));
    }
    if registry.applied_schemas(type_name, &authored) != expected_applied {
        problems.push(format!(
            "{label}: applied_schemas() disagrees with prim_definition()"
        ));
    }

    let expected_is_a = strings(&case["is_a"]);
    for base in [
        "SchemaBase",
        "Typed",
        "Imageable",
        "Xformable",
        "Boundable",
        "Gprim",
        "BoundableLightBase",
        "NonboundableLightBase",
        "LightFilter",
        "LightAPI",
        "DomeLight",
    ] {
        let ours = registry.prim_is_a(type_name, base);
        if ours != expected_is_a.iter().any(|b| b == base) {
            problems.push(format!(
                "{type_name:?}: prim_is_a({base}) = {ours}, usd-core disagrees"
            ));
        }
    }

    let expected_can_apply = strings(&case["can_apply"]);
    for entry in CAN_APPLY {
        let ours = registry.can_apply(type_name, &authored, entry);
        if ours.is_ok() != expected_can_apply.iter().any(|e| e == entry) {
            problems.push(format!(
                "{label}: can_apply({entry}) = {ours:?}, usd-core disagrees"
            ));
        }
    }

    let Some(expected_properties) = case["properties"].as_object() else {
        problems.push(format!("{label}: no properties object"));
        return;
    };
    let ours: Vec<&str> = definition.property_names().collect();
    let theirs: Vec<&str> = expected_properties.keys().map(String::as_str).collect();
    if ours != theirs {
        problems.push(format!(
            "{label}: property names {ours:?}, usd-core {theirs:?}"
        ));
    }
    for (name, fact_index) in expected_properties {
        let Some(fact) = fact_index.as_u64().and_then(|i| facts.get(i as usize)) else {
            problems.push(format!("{label}.{name}: bad fact index"));
            continue;
        };
        let Some(def) = definition.property(name) else {
            continue; // already reported as a name mismatch
        };
        let where_ = format!("{label}.{name}");
        let kind = match def.kind() {
            PropertyKind::Attribute => "attribute",
            PropertyKind::Relationship => "relationship",
        };
        let variability = match def.variability() {
            Variability::Varying => "varying",
            Variability::Uniform => "uniform",
        };
        let checks = [
            ("kind", Some(kind), fact["kind"].as_str()),
            ("type", def.type_name(), fact["type"].as_str()),
            (
                "variability",
                Some(variability),
                fact["variability"].as_str(),
            ),
        ];
        for (field, ours, theirs) in checks {
            if ours != theirs {
                problems.push(format!("{where_}: {field} {ours:?}, usd-core {theirs:?}"));
            }
        }
        // usd-core answers a composed property from /ComposedProperties.
        let theirs_composed = fact["schema"].as_str() == Some("ComposedProperties");
        if def.is_composed() != theirs_composed
            || (!theirs_composed && Some(def.schema()) != fact["schema"].as_str())
        {
            problems.push(format!(
                "{where_}: schema {:?} (composed: {}), usd-core {:?}",
                def.schema(),
                def.is_composed(),
                fact["schema"]
            ));
        }
        if def.allowed_tokens() != strings(&fact["allowed_tokens"]).as_slice() {
            problems.push(format!(
                "{where_}: allowedTokens {:?}, usd-core {:?}",
                def.allowed_tokens(),
                fact["allowed_tokens"]
            ));
        }
        let expected_fallback = match (fact.get("fallback"), def.type_name()) {
            (None, _) => None,
            (Some(json), Some(type_name)) => match decode_fallback(type_name, json) {
                Ok(value) => Some(value),
                Err(error) => {
                    problems.push(format!("{where_}: usd-core fallback undecodable: {error}"));
                    continue;
                }
            },
            (Some(_), None) => {
                problems.push(format!(
                    "{where_}: usd-core has a fallback on a relationship"
                ));
                continue;
            }
        };
        let same = match (def.fallback(), &expected_fallback) {
            (None, None) => true,
            (Some(a), Some(b)) => same_value(a, b),
            _ => false,
        };
        if !same {
            problems.push(format!(
                "{where_}: fallback {:?}, usd-core {expected_fallback:?}",
                def.fallback()
            ));
        }
    }
}

#[test]
fn prim_definitions_match_usd_core_for_generated_combinations() {
    if let Some(reason) = cross_check::usd_core_missing() {
        cross_check::skip(
            "prim_definitions_match_usd_core_for_generated_combinations",
            &reason,
        );
        return;
    }
    let output = run_tool("schema_crosscheck.py", &[]);
    let report: Json = serde_json::from_slice(&output).expect("schema_crosscheck.py prints JSON");
    let registry = SchemaRegistry::get();
    let facts = report["facts"].as_array().cloned().unwrap_or_default();
    let cases = report["cases"].as_array().cloned().unwrap_or_default();
    assert!(
        cases.len() > 1000,
        "expected a broad set of cases, got {}",
        cases.len()
    );

    let mut problems = Vec::new();
    for case in &cases {
        compare_case(registry, case, &facts, &mut problems);
    }

    // Tf IsA over every pair of schemas.
    let expected_pairs: std::collections::BTreeSet<(String, String)> = report["tf_is_a"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|pair| Some((pair[0].as_str()?.to_owned(), pair[1].as_str()?.to_owned())))
        .collect();
    let names: Vec<&str> = registry.schemas().map(|info| info.name.as_str()).collect();
    for &schema in &names {
        for &base in &names {
            let ours = registry.is_a(schema, base);
            if ours != expected_pairs.contains(&(schema.to_owned(), base.to_owned())) {
                problems.push(format!(
                    "is_a({schema}, {base}) = {ours}, usd-core disagrees"
                ));
            }
        }
    }

    let shown: Vec<&String> = problems.iter().take(30).collect();
    assert!(
        problems.is_empty(),
        "{} disagreements with usd-core over {} cases, first ones:\n{shown:#?}",
        problems.len(),
        cases.len()
    );
}

fn float(value: f64) -> Value {
    Value::Real(value, Precision::Float)
}

#[test]
fn distant_light_intensity_fallback_is_the_overridden_50000() {
    let registry = SchemaRegistry::get();
    let definition = registry.prim_definition::<&str>("DistantLight", &[]);
    let intensity = definition
        .property("inputs:intensity")
        .expect("DistantLight has intensity");
    assert_eq!(intensity.fallback(), Some(&float(50000.0)));
    assert_eq!(intensity.type_name(), Some("float"));
    assert_eq!(intensity.schema(), "DistantLight");
    // The LightAPI default it overrides is 1.
    let sphere = registry.prim_definition::<&str>("SphereLight", &[]);
    let sphere_intensity = sphere
        .property("inputs:intensity")
        .expect("SphereLight has intensity");
    assert_eq!(sphere_intensity.fallback(), Some(&float(1.0)));
    assert_eq!(sphere_intensity.schema(), "LightAPI");
}

#[test]
fn mesh_and_volume_light_api_sync_material_glow_by_default() {
    let registry = SchemaRegistry::get();
    for (api, shader_id) in [
        ("MeshLightAPI", "MeshLight"),
        ("VolumeLightAPI", "VolumeLight"),
    ] {
        let definition = registry.prim_definition("Mesh", &[api]);
        let sync = definition
            .property("light:materialSyncMode")
            .expect("the light API brings materialSyncMode");
        assert_eq!(
            sync.fallback(),
            Some(&Value::Token("materialGlowTintsLight".into())),
            "{api}"
        );
        assert_eq!(sync.variability(), Variability::Uniform);
        assert_eq!(
            sync.allowed_tokens(),
            [
                "materialGlowTintsLight",
                "independent",
                "noMaterialResponse"
            ]
        );
        let shader = definition.property("light:shaderId").expect("shaderId");
        assert_eq!(
            shader.fallback(),
            Some(&Value::Token(shader_id.into())),
            "{api}"
        );
        assert!(
            definition.has_applied("LightAPI"),
            "{api} builds in LightAPI"
        );
    }
    // Plain LightAPI does not sync: its fallback is noMaterialResponse.
    let light = registry.prim_definition("Mesh", &["LightAPI"]);
    assert_eq!(
        light
            .property("light:materialSyncMode")
            .and_then(|p| p.fallback()),
        Some(&Value::Token("noMaterialResponse".into()))
    );
}

#[test]
fn rect_light_builds_in_light_api_and_both_link_collections() {
    let registry = SchemaRegistry::get();
    let rect = registry.schema("RectLight").expect("RectLight is known");
    assert_eq!(rect.kind, SchemaKind::ConcreteTyped);
    assert_eq!(rect.plugin.as_deref(), Some("usdLux"));
    assert_eq!(
        rect.builtin_api_schemas(),
        [
            "LightAPI",
            "CollectionAPI:lightLink",
            "CollectionAPI:shadowLink"
        ]
    );
    let definition = registry.prim_definition::<&str>("RectLight", &[]);
    let include_root = definition
        .property("collection:lightLink:includeRoot")
        .expect("lightLink collection is built in");
    // CollectionAPI itself has no includeRoot fallback; LightAPI sets it to 1.
    assert_eq!(include_root.fallback(), Some(&Value::Bool(true)));
    assert_eq!(include_root.schema(), "LightAPI");
    let template = registry
        .schema_definition("CollectionAPI")
        .expect("CollectionAPI definition");
    let template_root = template
        .property("collection:__INSTANCE_NAME__:includeRoot")
        .expect("template property");
    assert_eq!(template_root.fallback(), None);
    assert_eq!(
        definition.property("light:filters").map(|p| p.kind()),
        Some(PropertyKind::Relationship)
    );
    assert_eq!(
        definition
            .property("inputs:color")
            .and_then(|p| p.fallback()),
        Value::vector(vec![1.0, 1.0, 1.0], Precision::Float).as_ref()
    );
}

#[test]
fn sphere_light_inheritance_is_tf_style() {
    let registry = SchemaRegistry::get();
    assert!(registry.is_a("SphereLight", "BoundableLightBase"));
    assert!(registry.is_a("SphereLight", "Xformable"));
    assert!(registry.is_a("SphereLight", "SchemaBase"));
    assert!(registry.is_a("SphereLight", "SphereLight"));
    assert!(!registry.is_a("SphereLight", "NonboundableLightBase"));
    assert!(
        !registry.is_a("SphereLight", "LightAPI"),
        "built-ins are not bases"
    );
    assert!(!registry.is_a("Xformable", "SphereLight"));
    assert!(!registry.is_a("SphereLight", "Bogus"));
    assert!(!registry.is_a("Bogus", "Typed"));
    assert_eq!(
        registry.schema("SphereLight").map(|s| s.bases.clone()),
        Some(
            [
                "BoundableLightBase",
                "Boundable",
                "Xformable",
                "Imageable",
                "Typed",
                "SchemaBase"
            ]
            .map(String::from)
            .to_vec()
        )
    );
    // A prim typed with an abstract schema has no schema type at all.
    assert!(registry.is_a("Boundable", "Xformable"));
    assert!(!registry.prim_is_a("Boundable", "Xformable"));
    assert!(registry.prim_is_a("SphereLight", "Boundable"));
}

#[test]
fn names_for_suggestions_separate_types_from_api_schemas() {
    let registry = SchemaRegistry::get();
    let types: Vec<&str> = registry.type_names().collect();
    let apis: Vec<&str> = registry.api_schema_names().collect();
    assert!(types.contains(&"SphereLight") && types.contains(&"DomeLight_1"));
    assert!(
        !types.contains(&"BoundableLightBase"),
        "abstract types are not prim types"
    );
    assert!(apis.contains(&"ShadowAPI") && apis.contains(&"CollectionAPI"));
    assert!(
        !apis.contains(&"ClipsAPI"),
        "non-applied API schemas cannot be applied"
    );
    assert!(types.windows(2).all(|w| w[0] < w[1]), "sorted");
    assert!(apis.windows(2).all(|w| w[0] < w[1]), "sorted");
}

#[test]
fn authored_api_schemas_compose_weaker_than_the_type() {
    let registry = SchemaRegistry::get();
    // RectLight's own shaderId wins over MeshLightAPI's override.
    let definition = registry.prim_definition("RectLight", &["MeshLightAPI", "ShadowAPI"]);
    assert_eq!(
        definition.applied_schemas(),
        [
            "LightAPI",
            "CollectionAPI:lightLink",
            "CollectionAPI:shadowLink",
            "MeshLightAPI",
            "ShadowAPI"
        ]
    );
    assert_eq!(
        definition
            .property("light:shaderId")
            .and_then(|p| p.fallback()),
        Some(&Value::Token("RectLight".into()))
    );
    let multi = registry.prim_definition("Xform", &["CollectionAPI:a:b", "CollectionAPI"]);
    assert_eq!(multi.applied_schemas(), ["CollectionAPI:a:b"]);
    assert!(multi.property("collection:a:b:includeRoot").is_some());
    assert!(
        multi
            .property("collection:a:b:includeRoot")
            .and_then(|p| p.fallback())
            .is_none()
    );
    let empty = registry.prim_definition("Bogus", &["Bogus"]);
    assert!(empty.is_empty() && empty.applied_schemas().is_empty());
}

#[test]
fn a_weaker_api_schema_fills_in_a_missing_fallback() {
    let registry = SchemaRegistry::get();
    // GenerativeProcedural declares proceduralSystem without a fallback;
    // HydraGenerativeProceduralAPI gives it one.
    let plain = registry.prim_definition::<&str>("GenerativeProcedural", &[]);
    assert_eq!(
        plain
            .property("proceduralSystem")
            .and_then(|p| p.fallback()),
        None
    );
    let definition =
        registry.prim_definition("GenerativeProcedural", &["HydraGenerativeProceduralAPI"]);
    let system = definition
        .property("proceduralSystem")
        .expect("declared by the type");
    assert!(system.is_composed());
    assert_eq!(system.schema(), "GenerativeProcedural");
    assert_eq!(system.fallback_schema(), "HydraGenerativeProceduralAPI");
    assert_eq!(
        system.fallback(),
        Some(&Value::Token("hydraGenerativeProcedural".into()))
    );
    // A stronger fallback is never replaced.
    let rect = registry.prim_definition("RectLight", &["MeshLightAPI"]);
    let sync = rect
        .property("light:materialSyncMode")
        .expect("from LightAPI");
    assert!(!sync.is_composed());
    assert_eq!(
        sync.fallback(),
        Some(&Value::Token("noMaterialResponse".into()))
    );
}

#[test]
fn can_apply_follows_can_only_apply_to_and_instance_name_rules() {
    use luxlint::schema::CannotApply;
    let registry = SchemaRegistry::get();
    let none: [&str; 0] = [];
    assert_eq!(
        registry.can_apply("SphereLight", &none, "ShadowAPI"),
        Ok(())
    );
    assert_eq!(
        registry.can_apply("SphereLight", &none, "VisibilityAPI"),
        Ok(())
    );
    assert_eq!(
        registry.can_apply("Material", &none, "VisibilityAPI"),
        Err(CannotApply::WrongPrimType {
            allowed: vec!["Imageable".into()]
        })
    );
    // An abstract type name gives the prim no type, so nothing derives.
    assert!(
        registry
            .can_apply("Boundable", &none, "VisibilityAPI")
            .is_err()
    );
    assert_eq!(
        registry.can_apply("Xform", &none, "CollectionAPI:lightLink"),
        Ok(())
    );
    assert_eq!(
        registry.can_apply("Xform", &none, "CollectionAPI:includes"),
        Err(CannotApply::DisallowedInstanceName)
    );
    assert_eq!(
        registry.can_apply("Xform", &none, "CollectionAPI:a::b"),
        Err(CannotApply::DisallowedInstanceName)
    );
    assert_eq!(
        registry.can_apply("Xform", &none, "CollectionAPI"),
        Err(CannotApply::MissingInstanceName)
    );
    assert_eq!(
        registry.can_apply("Xform", &none, "ShadowAPI:x"),
        Err(CannotApply::UnexpectedInstanceName)
    );
    assert_eq!(
        registry.can_apply("Xform", &none, "shadowAPI"),
        Err(CannotApply::UnknownSchema)
    );
    assert_eq!(
        registry.can_apply("Xform", &none, "ClipsAPI"),
        Err(CannotApply::NotAnAppliedApiSchema(
            SchemaKind::NonAppliedApi
        ))
    );
}
