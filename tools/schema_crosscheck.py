#!/usr/bin/env python3
"""Prints what usd-core says about many (prim type, apiSchemas) combinations.

tests/schema_registry.rs runs this and compares every fact with luxlint's
SchemaRegistry. Each combination becomes a prim on one in-memory stage, so the
answers come from the stage (UsdPrim, UsdAttribute), not from the registry
calls tools/extract_schema.py uses.

Output JSON:
  cases       [{"type", "api_schemas", "applied", "is_a": [bases],
                "can_apply": [entries of CAN_APPLY UsdPrim.CanApplyAPI accepts],
                "properties": {name: index into facts}}]
  facts       [property facts, same encoding as registry.json specs plus
               "schema"]
  tf_is_a     [[schema, base], ...] for every pair where Tf IsA holds
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from extract_schema import encode_fallback, variability_name  # noqa: E402
from pxr import Plug, Sdf, Tf, Usd  # noqa: E402

LIGHT_FAMILIES = {"usdLux", "usdGeom", "usdVol", "usdShade"}

# Type names that are not concrete schemas, or not schema names at all.
EDGE_TYPES = [
    "",
    "Bogus",
    "xform",
    "UsdGeomXform",
    "Typed",
    "SchemaBase",
    "Boundable",
    "BoundableLightBase",
    "NonboundableLightBase",
    "LightAPI",
    "CollectionAPI",
    "Scope",
    "RenderSettings",
    "RenderPass",
    "GenerativeProcedural",
    "SkelRoot",
]

API_LISTS = [
    [],
    ["ShadowAPI"],
    ["ShadowAPI", "ShapingAPI"],
    ["ShapingAPI", "LightAPI", "ShadowAPI"],
    ["LightAPI"],
    ["MeshLightAPI"],
    ["VolumeLightAPI"],
    ["MeshLightAPI", "VolumeLightAPI"],
    ["VolumeLightAPI", "MeshLightAPI", "LightAPI"],
    ["ShadowAPI", "ShadowAPI"],
    ["CollectionAPI"],
    ["CollectionAPI:"],
    ["CollectionAPI:lightLink"],
    ["CollectionAPI:shadowLink", "CollectionAPI:lightLink", "ShadowAPI"],
    ["CollectionAPI:foo", "CollectionAPI:foo:bar", "CollectionAPI:foo"],
    ["CollectionAPI:includes", "CollectionAPI:__INSTANCE_NAME__"],
    ["ShadowAPI:foo", "ShapingAPI"],
    ["Bogus", "ShadowAPI", "shadowapi", "UsdLuxShadowAPI"],
    ["ClipsAPI", "ModelAPI", "PrimvarsAPI", "Xform", "Typed", "APISchemaBase"],
    ["VisibilityAPI"],
    ["MaterialBindingAPI", "GeomModelAPI", "MotionAPI"],
    ["LightListAPI", "ListAPI"],
    ["NodeDefAPI", "ConnectableAPI"],
    ["ParticleFieldKernelGaussianSurfletAPI", "HydraGenerativeProceduralAPI"],
    ["CoordSysAPI:world", "ColorSpaceAPI", "ColorSpaceDefinitionAPI:lin"],
    ["BackPlateAPI:plate", "AccessibilityAPI:default", "SemanticsLabelsAPI:tags"],
    ["PhysicsRigidBodyAPI", "PhysicsDriveAPI:angular", "PhysicsLimitAPI:rotX"],
    ["SkelBindingAPI", "RiMaterialAPI", "StatementsAPI"],
]

# Entries UsdPrim.CanApplyAPI is asked about for every case.
CAN_APPLY = [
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
]

# Bases UsdPrim.IsA is asked about for every case.
IS_A_BASES = [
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
]


def schema_types():
    schema_base = Tf.Type.FindByName("UsdSchemaBase")
    return [schema_base] + list(schema_base.GetAllDerivedTypes())


def light_family_concrete_types(registry):
    names = []
    for tf_type in schema_types():
        info = registry.FindSchemaInfo(tf_type)
        plugin = Plug.Registry().GetPluginForType(tf_type)
        if (
            info is not None
            and info.kind == Usd.SchemaKind.ConcreteTyped
            and plugin is not None
            and plugin.name in LIGHT_FAMILIES
        ):
            names.append(str(info.identifier))
    return sorted(names)


def can_apply(prim, entry):
    """UsdPrim.CanApplyAPI for an apiSchemas entry; coding errors count as no."""
    schema, _, instance = entry.partition(":")
    try:
        if instance:
            result = prim.CanApplyAPI(schema, instance)
        else:
            result = prim.CanApplyAPI(schema)
    except Tf.ErrorException:
        return False
    return bool(result[0] if isinstance(result, tuple) else result)


def attribute_facts(prim, prim_def, name):
    """Facts of one property, read through the stage's UsdAttribute."""
    spec_path = prim_def.GetSchemaPropertySpec(name).path
    schema = spec_path.GetPrimPath().name
    attribute = prim.GetAttribute(name)
    if attribute:
        type_name = str(attribute.GetTypeName())
        facts = {
            "kind": "attribute",
            "type": type_name,
            "variability": variability_name(attribute.GetVariability()),
            "schema": schema,
        }
        fallback = encode_fallback(type_name, attribute.Get())
        if fallback is not None:
            facts["fallback"] = fallback
        allowed = attribute.GetMetadata("allowedTokens")
        if allowed:
            facts["allowed_tokens"] = [str(token) for token in allowed]
        return facts
    relationship = prim.GetRelationship(name)
    if not relationship:
        raise ValueError(f"{prim.GetPath()} has no property '{name}'")
    variability = prim_def.GetPropertyMetadata(name, "variability")
    return {
        "kind": "relationship",
        "variability": variability_name(variability),
        "schema": schema,
    }


def all_pairs(registry):
    """Every concrete type (all plugins) with every applied API schema alone
    (multiple-apply ones as instance `x`): where same-named properties of a
    type and an API schema compose."""
    concrete = []
    applied = []
    for tf_type in schema_types():
        info = registry.FindSchemaInfo(tf_type)
        if info is None:
            continue
        if info.kind == Usd.SchemaKind.ConcreteTyped:
            concrete.append(str(info.identifier))
        elif info.kind == Usd.SchemaKind.SingleApplyAPI:
            applied.append(str(info.identifier))
        elif info.kind == Usd.SchemaKind.MultipleApplyAPI:
            applied.append(f"{info.identifier}:x")
    return [(t, [a]) for t in sorted(concrete) for a in sorted(applied)]


def main():
    registry = Usd.SchemaRegistry()
    types = light_family_concrete_types(registry) + EDGE_TYPES
    combinations = [(t, apis) for t in types for apis in API_LISTS] + all_pairs(registry)
    stage = Usd.Stage.CreateInMemory()
    facts = []
    fact_index = {}
    cases = []
    base_types = {name: registry.GetTypeFromSchemaTypeName(name) for name in IS_A_BASES}
    for case_index, (type_name, api_schemas) in enumerate(combinations):
        prim = stage.DefinePrim(f"/C{case_index}", type_name)
        if api_schemas:
            prim.SetMetadata("apiSchemas", Sdf.TokenListOp.CreateExplicit(api_schemas))
        prim_def = prim.GetPrimDefinition()
        properties = {}
        for name in prim.GetPropertyNames():
            record = attribute_facts(prim, prim_def, name)
            key = json.dumps(record, sort_keys=True)
            if key not in fact_index:
                fact_index[key] = len(facts)
                facts.append(record)
            properties[str(name)] = fact_index[key]
        cases.append(
            {
                "type": type_name,
                "api_schemas": api_schemas,
                "applied": [str(s) for s in prim.GetAppliedSchemas()],
                "is_a": [b for b, t in base_types.items() if prim.IsA(t)],
                "can_apply": [e for e in CAN_APPLY if can_apply(prim, e)],
                "properties": properties,
            }
        )
    tf_is_a = []
    all_types = schema_types()
    for tf_type in all_types:
        for base in all_types:
            if tf_type.IsA(base):
                tf_is_a.append(
                    [str(registry.GetSchemaTypeName(tf_type)), str(registry.GetSchemaTypeName(base))]
                )
    json.dump({"cases": cases, "facts": facts, "tf_is_a": tf_is_a}, sys.stdout, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
