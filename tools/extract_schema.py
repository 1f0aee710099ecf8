#!/usr/bin/env python3
"""Writes rules/schema/registry.json from usd-core's schema registry.

usd-core is only the source of the data: luxlint embeds the JSON and never
runs Python. The output is deterministic (sorted keys, stable list order), so
re-running this against the same usd-core gives the same bytes; the Rust test
`tests/schema_registry.rs` checks that.

Layout (see src/schema/mod.rs for the reader):
  usd_version   "0.26.11"
  schemas       schema name -> kind, family, version, plugin, tf_type, bases,
                api_schemas (the prim definition's applied list), properties
                (property name -> spec key), apply metadata
  specs         spec key ("LightAPI.inputs:color", the schema property spec a
                prim definition maps a name to) -> kind, type, variability,
                fallback, allowed_tokens

Only facts are copied: no documentation strings.

Usage: extract_schema.py [OUTPUT]   (default: rules/schema/registry.json)
"""

import json
import math
import os
import sys

from pxr import Plug, Sdf, Tf, Usd

FORMAT_VERSION = 1

KIND_NAMES = {
    Usd.SchemaKind.AbstractBase: "abstract_base",
    Usd.SchemaKind.AbstractTyped: "abstract_typed",
    Usd.SchemaKind.ConcreteTyped: "concrete_typed",
    Usd.SchemaKind.NonAppliedAPI: "non_applied_api",
    Usd.SchemaKind.SingleApplyAPI: "single_apply_api",
    Usd.SchemaKind.MultipleApplyAPI: "multiple_apply_api",
}

# Scalar Sdf value types by how their fallback is encoded.
REAL_TYPES = {"half", "float", "double", "timecode"}
INT_TYPES = {"int", "int64", "uchar", "uint", "uint64"}
TEXT_TYPES = {"string", "token"}


def encode_real(value):
    """A float as the shortest string that parses back to the same double.

    Strings, not JSON numbers: JSON has no inf/nan, and this keeps parsing
    exact on the Rust side (str::parse::<f64> is correctly rounded).
    """
    value = float(value)
    if math.isnan(value):
        return "nan"
    return repr(value)


def encode_scalar(base_type, value):
    """Encodes one element of an Sdf value of type `base_type` (no `[]`)."""
    if base_type == "bool":
        return bool(value)
    if base_type in INT_TYPES:
        return int(value)
    if base_type in REAL_TYPES:
        return encode_real(value)
    if base_type in TEXT_TYPES:
        return str(value)
    if base_type == "asset":
        return value.authoredPath
    if base_type == "pathExpression":
        return value.GetText()
    if base_type.startswith("quat"):
        return [encode_real(value.GetReal())] + [
            encode_real(c) for c in value.GetImaginary()
        ]
    if base_type.startswith("matrix") or base_type == "frame4d":
        size = int(base_type[-2]) if base_type != "frame4d" else 4
        return [encode_real(value[row][col]) for row in range(size) for col in range(size)]
    if base_type[-1].isdigit() or base_type[-2].isdigit():
        # Vectors and their roles (color3f, point3h, texCoord2d, int3 ...).
        if base_type.startswith("int"):
            return [int(c) for c in value]
        return [encode_real(c) for c in value]
    raise ValueError(f"no fallback encoding for Sdf type '{base_type}'")


def encode_fallback(type_name, value):
    """Encodes a fallback guided by its Sdf type name; None stays None."""
    if value is None:
        return None
    if type_name.endswith("[]"):
        base_type = type_name[:-2]
        return [encode_scalar(base_type, element) for element in value]
    return encode_scalar(type_name, value)


def variability_name(variability):
    return "uniform" if variability == Sdf.VariabilityUniform else "varying"


def spec_record(prim_def, name):
    """The facts of one property as the prim definition answers them."""
    if "hidden" in prim_def.ListPropertyMetadataFields(name):
        # Composition fills `hidden` in from weaker schemas; the Rust side
        # does not model it because no schema used it when this was written.
        raise ValueError(f"property '{name}' sets 'hidden': teach the registry about it")
    spec_type = prim_def.GetSpecType(name)
    variability = variability_name(prim_def.GetPropertyMetadata(name, "variability"))
    if spec_type == Sdf.SpecTypeRelationship:
        return {"kind": "relationship", "variability": variability}
    if spec_type != Sdf.SpecTypeAttribute:
        raise ValueError(f"property '{name}' is neither attribute nor relationship")
    type_name = str(prim_def.GetPropertyMetadata(name, "typeName"))
    record = {"kind": "attribute", "type": type_name, "variability": variability}
    fallback = encode_fallback(type_name, prim_def.GetAttributeFallbackValue(name))
    if fallback is not None:
        record["fallback"] = fallback
    allowed = prim_def.GetPropertyMetadata(name, "allowedTokens")
    if allowed:
        record["allowed_tokens"] = [str(token) for token in allowed]
    return record


def spec_key(prim_def, name):
    """`Schema.propertyName` of the spec this definition maps `name` to."""
    path = prim_def.GetSchemaPropertySpec(name).path
    return f"{path.GetPrimPath().name}.{path.name}"


def prim_definition_for(registry, info):
    if info.kind == Usd.SchemaKind.ConcreteTyped:
        return registry.FindConcretePrimDefinition(info.identifier)
    if info.kind == Usd.SchemaKind.AbstractTyped:
        return registry.FindAbstractPrimDefinition(info.identifier)
    if info.kind in (Usd.SchemaKind.SingleApplyAPI, Usd.SchemaKind.MultipleApplyAPI):
        return registry.FindAppliedAPIPrimDefinition(info.identifier)
    return None


def schema_name_of_type(registry, tf_type):
    name = registry.GetSchemaTypeName(tf_type)
    return str(name) if name else tf_type.typeName


def base_chain(registry, tf_type):
    """Schema names of the Tf base types, nearest first, up to SchemaBase."""
    chain = []
    current = tf_type
    while True:
        bases = [b for b in current.baseTypes if b.IsA(Usd.SchemaBase)]
        if not bases:
            return chain
        current = bases[0]
        chain.append(schema_name_of_type(registry, current))


def plugin_type_metadata(tf_type):
    plugin = Plug.Registry().GetPluginForType(tf_type)
    if plugin is None:
        return None, {}
    return plugin.name, plugin.metadata.get("Types", {}).get(tf_type.typeName, {})


def apply_metadata(registry, info, type_metadata, auto_apply):
    """canOnlyApplyTo, allowed instance names, per-instance canOnlyApplyTo, autoApplyTo."""
    record = {}
    can_only = [str(t) for t in registry.GetAPISchemaCanOnlyApplyToTypeNames(info.identifier)]
    if can_only:
        record["can_only_apply_to"] = can_only
    allowed = [str(n) for n in type_metadata.get("apiSchemaAllowedInstanceNames", [])]
    if allowed:
        record["allowed_instance_names"] = allowed
    per_instance = {}
    for instance in sorted(type_metadata.get("apiSchemaInstances", {})):
        types = registry.GetAPISchemaCanOnlyApplyToTypeNames(info.identifier, instance)
        if types:
            per_instance[instance] = [str(t) for t in types]
    if per_instance:
        record["instance_can_only_apply_to"] = per_instance
    if info.identifier in auto_apply:
        record["auto_apply_to"] = [str(t) for t in auto_apply[info.identifier]]
    return record


def build_registry():
    registry = Usd.SchemaRegistry()
    auto_apply = {str(k): v for k, v in registry.GetAutoApplyAPISchemas().items()}
    schema_base = Tf.Type.FindByName("UsdSchemaBase")
    schemas = {}
    specs = {}
    for tf_type in [schema_base] + list(schema_base.GetAllDerivedTypes()):
        info = registry.FindSchemaInfo(tf_type)
        if info is None:
            continue
        plugin, type_metadata = plugin_type_metadata(tf_type)
        name = str(info.identifier)
        record = {
            "kind": KIND_NAMES[info.kind],
            "family": str(info.family),
            "version": int(info.version),
            "tf_type": tf_type.typeName,
            "bases": base_chain(registry, tf_type),
        }
        if plugin is not None:
            record["plugin"] = plugin
        if info.kind in (Usd.SchemaKind.SingleApplyAPI, Usd.SchemaKind.MultipleApplyAPI):
            record.update(apply_metadata(registry, info, type_metadata, auto_apply))
        prim_def = prim_definition_for(registry, info)
        if prim_def is not None:
            record["api_schemas"] = [str(s) for s in prim_def.GetAppliedAPISchemas()]
            properties = {}
            for prop_name in prim_def.GetPropertyNames():
                key = spec_key(prim_def, prop_name)
                facts = spec_record(prim_def, prop_name)
                if specs.setdefault(key, facts) != facts:
                    raise ValueError(f"spec '{key}' answers differently in '{name}'")
                properties[str(prop_name)] = key
            record["properties"] = properties
        schemas[name] = record
    version = ".".join(str(part) for part in Usd.GetVersion())
    return {
        "format": FORMAT_VERSION,
        "usd_version": version,
        "schemas": schemas,
        "specs": specs,
    }


def dumps(data):
    """Sorted JSON with one schema or spec per line: compact and diffable."""

    def compact(value):
        return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False)

    lines = ["{"]
    lines.append(f'"format":{compact(data["format"])},')
    lines.append(f'"usd_version":{compact(data["usd_version"])},')
    for section in ("schemas", "specs"):
        entries = sorted(data[section].items())
        lines.append(f'"{section}":{{')
        for index, (key, value) in enumerate(entries):
            comma = "," if index + 1 < len(entries) else ""
            lines.append(f"{compact(key)}:{compact(value)}{comma}")
        lines.append("}," if section == "schemas" else "}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def main(argv):
    repo_root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    default = os.path.join(repo_root, "rules", "schema", "registry.json")
    output = argv[1] if len(argv) > 1 else default
    text = dumps(build_registry())
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    with open(output, "w", encoding="utf-8", newline="\n") as handle:
        handle.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
