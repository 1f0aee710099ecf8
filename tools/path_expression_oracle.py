#!/usr/bin/env python3
"""usd-core answers for luxlint's path expression tests and benchmark.

Subcommands (all deterministic for a given --seed):
  parse  Print one JSON line per generated expression: whether usd-core
         parses it, its GetText(), or the error's 1-based character column
         and message.
  match  Print one JSON line per random stage: its prims in traversal order
         with the facts the predicate library reads, and per expression the
         paths Usd.CollectionAPI.ComputeIncludedPaths includes and what
         IsPathIncluded says for sample paths.
  bench  Time ComputeIncludedPaths on the benchmark hierarchy and print
         JSON with the seconds per run.
"""

import argparse
import json
import random
import re
import sys
import time

from pxr import Kind, Sdf, Tf, Usd

# ---------------------------------------------------------------- parse

NAMES = ["a", "b", "World", "Key", "Fill", "Mesh1", "_x", "x9", "inputs:intensity", "color"]
GLOBS = ["*", "?", "a*", "*Light", "K?y", "[a-m]*", "[!K]*", "[--a]", "*e*", "[z-a]", "[!]"]
FUNCS = ["isa", "kind", "hasAPI", "abstract", "defined", "model", "group", "specifier", "variant", "foo"]
VALUES = ["Mesh", "1", "-2", "1.5", "1e5", "1.", "1e", "-inf", "inf", "true", "false", "\"q s\"", "'it''s'",
          "\"a\\\"b\"", "\"\\z\"", "x/y", "", "99999999999999999999", "\"é\"", "-", "a\\nb", "\"tab\tx\""]
BROKEN = "()[]{}%~+&-/.:,=\"' \t\n_*?!"


def gen_pred(rng, depth=0):
    roll = rng.random()
    if depth < 2 and roll < 0.25:
        op = rng.choice([" and ", " or ", " ", "  "])
        return gen_pred(rng, depth + 1) + op + gen_pred(rng, depth + 1)
    if depth < 2 and roll < 0.35:
        return rng.choice(["not ", "not not ", "not("]) + gen_pred(rng, depth + 1) + (")" if rng.random() < 0.3 else "")
    if depth < 2 and roll < 0.42:
        return "(" + gen_pred(rng, depth + 1) + ")"
    name = rng.choice(FUNCS)
    form = rng.random()
    if form < 0.3:
        return name
    if form < 0.65:
        return name + ":" + ",".join(rng.choice(VALUES) for _ in range(rng.randint(1, 3)))
    args = []
    for _ in range(rng.randint(0, 3)):
        if rng.random() < 0.4:
            args.append(rng.choice(["strict", "instanceName", "v", "true"]) + rng.choice(["=", " = ", "="]) + rng.choice(VALUES))
        else:
            args.append(rng.choice(VALUES))
    return name + rng.choice(["(", " ("]) + rng.choice([",", ", ", " ,"]).join(args) + ")"


def gen_element(rng, prop=False):
    roll = rng.random()
    text = rng.choice(NAMES if roll < 0.5 else GLOBS)
    if not prop:
        text = text.replace(":", "")
    if rng.random() < 0.25:
        return text + "{" + gen_pred(rng) + "}"
    if rng.random() < 0.05:
        return "{" + gen_pred(rng) + "}"
    return text


def gen_pattern(rng):
    roll = rng.random()
    if roll < 0.1:
        return rng.choice(["//", "/", ".", "..", ".//", "..//", "../..", "%_", "%/a:b", "%:b", "%../a:x"])
    start = rng.choice(["/", "/", "//", "", "../", "./", ".//"])
    parts = [gen_element(rng) for _ in range(rng.randint(1, 3))]
    text = start + parts[0]
    for part in parts[1:]:
        text += rng.choice(["/", "/", "//"]) + part
    tail = rng.random()
    if tail < 0.2:
        text += "." + gen_element(rng, prop=True)
    elif tail < 0.3:
        text += "//"
    return text


def gen_expr(rng, depth=0):
    roll = rng.random()
    if depth < 3 and roll < 0.35:
        op = rng.choice([" + ", " & ", " - ", " ", "+", "-", "&", "\t"])
        return gen_expr(rng, depth + 1) + op + gen_expr(rng, depth + 1)
    if depth < 3 and roll < 0.45:
        return rng.choice(["~", "~ "]) + gen_expr(rng, depth + 1)
    if depth < 3 and roll < 0.55:
        return "(" + rng.choice(["", " "]) + gen_expr(rng, depth + 1) + rng.choice(["", " "]) + ")"
    return gen_pattern(rng)


def mutate(rng, text):
    chars = list(text)
    for _ in range(rng.randint(1, 2)):
        pos = rng.randint(0, len(chars))
        action = rng.random()
        if action < 0.4 and chars:
            del chars[min(pos, len(chars) - 1)]
        elif action < 0.8:
            chars.insert(pos, rng.choice(BROKEN))
        elif chars:
            chars[min(pos, len(chars) - 1)] = rng.choice(BROKEN)
    return "".join(chars)


EDGE_CASES = [
    "", " ", "  ", "\t", "//", "/", "/a//b", "..", "../..", "../", "%_", "%", "%_x", "{isa:Mesh}", "{}",
    "(/a", "/a)", "((/a)", "/a{", "/a{isa:Mesh", "/a[b", "/a[]", "{isa(}", "{isa(Mesh,}", "{isa:}",
    "{kind(component, strict=true)}", "{hasAPI(CollectionAPI, instanceName=lightLink)}",
    "{hasAPI:CollectionAPI:lightLink}", "/a - ~/b", "~/a - /b", "/a - /b - /c", "/a & /b + /c",
    "/a + /b & /c", "~~/a", "~(~/a)", "//.color", "//*.color", "/a.inputs:*", "/a.", ".a", ".inputs:x",
    "/a\n/b", "/a\r\n/b", "/a\r/b", "/a//.x", "/a/../b", "{not}", "{a and}", "{not not x}",
    "{f(k=1, 2)}", "{f(a=1,b)}", "{isa:1.5e}", "{isa:1.}", "{f:\"é\"} x(", "é", "/é", "{f:\"\\u0041\"}",
]


def probe(text):
    """(ok, canonical, column, message) from usd-core for one text."""
    try:
        return True, Sdf.PathExpression(text).GetText(), None, None
    except Tf.ErrorException as error:
        try:
            commentary = " ".join(e.commentary for e in error.args)
        except UnicodeDecodeError:
            # The message quotes the byte at the error, which may split a
            # UTF-8 sequence; re-parse with same-length ASCII stand-ins.
            ascii_text = "".join(c if ord(c) < 128 else "\x7f" * len(c.encode()) for c in text)
            return probe_error_only(text, ascii_text)
        return (False, None) + locate(text, commentary)


def probe_error_only(text, ascii_text):
    try:
        Sdf.PathExpression(ascii_text)
    except Tf.ErrorException as error:
        commentary = " ".join(e.commentary for e in error.args)
        return (False, None) + locate(text, commentary)
    return False, None, None, None


def locate(text, commentary):
    match = re.search(r"at character (\d+)(?: \(.*?\))?: (.*?)\s*$", commentary, re.S)
    if not match:
        return None, commentary
    byte_column = int(match.group(1))
    prefix = text.encode()[: byte_column - 1].decode("utf-8", errors="ignore")
    return len(prefix) + 1, match.group(2)


def cmd_parse(args):
    rng = random.Random(args.seed)
    texts = list(EDGE_CASES)
    while len(texts) < args.count:
        text = gen_expr(rng)
        texts.append(mutate(rng, text) if rng.random() < 0.4 else text)
    for text in texts:
        ok, canonical, column, message = probe(text)
        print(json.dumps({"text": text, "ok": ok, "canonical": canonical, "column": column, "message": message}))


# ---------------------------------------------------------------- match

PRIM_NAMES = ["World", "Lights", "Key", "Fill", "Rim", "Geo", "Mesh1", "Mesh2", "Rig", "LightRig", "a", "b"]
PRIM_TYPES = ["", "", "Xform", "Scope", "Mesh", "Sphere", "Cube", "SphereLight", "RectLight", "DistantLight",
              "DiskLight", "DomeLight"]
KINDS = [None, None, None, "component", "group", "assembly", "subcomponent", "model"]
APIS = ["CollectionAPI:lightLink", "CollectionAPI:shadowLink", "ShadowAPI", "ShapingAPI", "LightAPI",
        "MeshLightAPI", "LightListAPI"]
TYPE_QUERIES = ["Mesh", "Gprim", "Boundable", "Xformable", "Imageable", "Typed", "SphereLight", "RectLight",
                "BoundableLightBase", "NonboundableLightBase", "DistantLight", "Xform", "Scope", "Sphere",
                "Bogus", "UsdGeomMesh"]
API_QUERIES = ["CollectionAPI", "ShadowAPI", "ShapingAPI", "LightAPI", "MeshLightAPI", "LightListAPI", "Bogus"]
INSTANCES = ["lightLink", "shadowLink", "other"]
VARIANT_SETS = ["shadingVariant", "modelingVariant"]
VARIANTS = ["red", "green", "blue"]
PROP_NAMES = ["inputs:intensity", "inputs:color", "size", "primvars:displayColor", "collection:lightLink:includes"]


def build_stage(rng):
    layer = Sdf.Layer.CreateAnonymous(".usda")
    paths = []

    def add(parent, depth):
        for _ in range(rng.randint(1, 3) if depth < 3 else 0):
            name = rng.choice(PRIM_NAMES)
            path = parent.AppendChild(name)
            if layer.GetPrimAtPath(path):
                continue
            spec = Sdf.CreatePrimInLayer(layer, path)
            roll = rng.random()
            spec.specifier = Sdf.SpecifierClass if roll < 0.08 else Sdf.SpecifierOver if roll < 0.18 else Sdf.SpecifierDef
            type_name = rng.choice(PRIM_TYPES)
            if type_name:
                spec.typeName = type_name
            kind = rng.choice(KINDS)
            if kind is not None:
                spec.SetInfo("kind", kind)
            apis = [api for api in APIS if rng.random() < 0.15]
            if apis:
                spec.SetInfo("apiSchemas", Sdf.TokenListOp.CreateExplicit(apis))
            for prop in PROP_NAMES:
                if rng.random() < 0.2:
                    Sdf.AttributeSpec(spec, prop, Sdf.ValueTypeNames.Float)
            if rng.random() < 0.2:
                vset = rng.choice(VARIANT_SETS)
                vs_spec = Sdf.VariantSetSpec(spec, vset)
                for variant in VARIANTS:
                    Sdf.VariantSpec(vs_spec, variant)
                if rng.random() < 0.8:
                    spec.variantSelections[vset] = rng.choice(VARIANTS)
            paths.append(path)
            add(path, depth + 1)

    add(Sdf.Path.absoluteRootPath, 0)
    Sdf.CreatePrimInLayer(layer, "/C").specifier = Sdf.SpecifierDef
    stage = Usd.Stage.Open(layer)
    return layer, stage


def prim_facts(prim):
    schema_type = prim.GetPrimTypeInfo().GetSchemaType()
    isa = []
    for name in TYPE_QUERIES:
        query = Usd.SchemaRegistry.GetTypeFromSchemaTypeName(name)
        if query and not query.isUnknown and not schema_type.isUnknown:
            if schema_type.IsA(query):
                isa.append(name)
                if schema_type == query:
                    isa.append(name + "!")
    apis = []
    for name in API_QUERIES:
        query = Usd.SchemaRegistry.GetTypeFromSchemaTypeName(name)
        if not query or query.isUnknown:
            continue
        if prim.HasAPI(query):
            apis.append(name)
        if Usd.SchemaRegistry.IsMultipleApplyAPISchema(query):
            for instance in INSTANCES:
                if prim.HasAPI(query, instance):
                    apis.append(name + ":" + instance)
    variants = {}
    for vset in VARIANT_SETS:
        selection = prim.GetVariantSets().GetVariantSelection(vset)
        if selection:
            variants[vset] = selection
    specifier = {Sdf.SpecifierDef: "def", Sdf.SpecifierOver: "over", Sdf.SpecifierClass: "class"}[prim.GetSpecifier()]
    return {
        "path": str(prim.GetPath()),
        "properties": [str(name) for name in prim.GetPropertyNames()],
        "abstract": prim.IsAbstract(),
        "defined": prim.IsDefined(),
        "model": prim.IsModel(),
        "group": prim.IsGroup(),
        "kind": prim.GetMetadata("kind") if prim.HasAuthoredMetadata("kind") else None,
        "specifier": specifier,
        "isa": isa,
        "apis": apis,
        "variants": variants,
    }


def gen_match_pred(rng, depth=0):
    roll = rng.random()
    if depth < 2 and roll < 0.2:
        return gen_match_pred(rng, depth + 1) + rng.choice([" and ", " or ", " "]) + gen_match_pred(rng, depth + 1)
    if depth < 2 and roll < 0.3:
        return "not " + gen_match_pred(rng, depth + 1)
    choice = rng.randint(0, 13)
    if choice == 0:
        return "isa:" + ",".join(rng.sample(TYPE_QUERIES, rng.randint(1, 2)))
    if choice == 1:
        return "isa(%s, strict=%s)" % (rng.choice(TYPE_QUERIES), rng.choice(["true", "false", "1", "'yes'"]))
    if choice == 2:
        return "kind:" + ",".join(rng.sample(["model", "component", "group", "assembly", "subcomponent", "bogus"], rng.randint(1, 2)))
    if choice == 3:
        return "kind(%s, strict=%s)" % (rng.choice(["model", "group", "component"]), rng.choice(["true", "false", "1", "'Y'"]))
    if choice == 4:
        return "hasAPI:" + rng.choice(API_QUERIES)
    if choice == 5:
        return "hasAPI(CollectionAPI, instanceName=%s)" % rng.choice(INSTANCES)
    if choice == 6:
        return rng.choice(["abstract", "defined", "model", "group"]) + rng.choice(["", ":false", ":0", "(true)", "(0.5)"])
    if choice == 7:
        return "specifier:" + ",".join(rng.sample(["def", "over", "class"], rng.randint(1, 2)))
    if choice == 8:
        return "variant(%s=%s)" % (rng.choice(VARIANT_SETS), rng.choice(VARIANTS + ["\"r*\"", "\"*e*\"", "\"g?een\"", "\"[rb]*\"", "\"*\""]))
    if choice == 9:
        return rng.choice(["foo", "kind:bogus", "specifier:bad", "variant:x", "abstract(\"x\")"])
    return rng.choice(["abstract", "defined", "model", "group"])


def gen_match_element(rng):
    roll = rng.random()
    text = rng.choice(PRIM_NAMES) if roll < 0.5 else rng.choice(["*", "*Light", "Mesh?", "[K-R]*", "[!a-z]*", "*i*", "?"])
    if rng.random() < 0.3:
        return text + "{" + gen_match_pred(rng) + "}"
    if rng.random() < 0.1:
        return "{" + gen_match_pred(rng) + "}"
    return text


def gen_match_pattern(rng):
    roll = rng.random()
    if roll < 0.08:
        return rng.choice(["//", "/World//", "%_", "%:other", "%/C:other", "%/Nope:x", "/World", ".//", "../World//"])
    text = rng.choice(["/", "//", "//", "/World/", "/World//", "", "../"])
    parts = [gen_match_element(rng) for _ in range(rng.randint(1, 3))]
    text += parts[0]
    for part in parts[1:]:
        text += rng.choice(["/", "//"]) + part
    tail = rng.random()
    if tail < 0.25:
        text += "." + rng.choice(PROP_NAMES + ["*", "inputs:*", "{defined}", "*{abstract(false)}", "size"])
    elif tail < 0.45:
        text += "//"
    return text


def gen_match_expr(rng, depth=0):
    roll = rng.random()
    if depth < 2 and roll < 0.35:
        return gen_match_expr(rng, depth + 1) + rng.choice([" + ", " & ", " - ", " "]) + gen_match_expr(rng, depth + 1)
    if depth < 2 and roll < 0.45:
        return "~" + gen_match_expr(rng, depth + 1)
    if depth < 2 and roll < 0.5:
        return "(" + gen_match_expr(rng, depth + 1) + ")"
    return gen_match_pattern(rng)


# usd-core 26.11 crashes (SIGSEGV) in ComputeIncludedPaths when a
# predicate-only element such as `{defined}` is followed by `/name` in the
# same segment, e.g. `/World/{defined}/Mesh1` or `/A/{model}.size`; such expressions are skipped.
CRASHES_USD_CORE = re.compile(r"(?:^|[/\s(~+&-])\{[^{}]*\}(?:/(?!/)|\.)")


def compute(stage, collection, expression, rule, predicate):
    collection.GetMembershipExpressionAttr().Set(Sdf.PathExpression(expression))
    collection.GetExpansionRuleAttr().Set(rule)
    try:
        query = collection.ComputeMembershipQuery()
    except Tf.ErrorException:
        return None, None
    try:
        included = Usd.CollectionAPI.ComputeIncludedPaths(query, stage, predicate)
    except Tf.ErrorException:
        return "error", None
    return sorted(str(path) for path in included), query


def cmd_match(args):
    rng = random.Random(args.seed)
    for _ in range(args.stages):
        layer, stage = build_stage(rng)
        holder = stage.GetPrimAtPath("/C")
        other = Usd.CollectionAPI.Apply(holder, "other")
        other_text = "%_"
        while "%" in other_text or CRASHES_USD_CORE.search(other_text):
            other_text = gen_match_pattern(rng)
        other.CreateMembershipExpressionAttr(Sdf.PathExpression(other_text))
        collection = Usd.CollectionAPI.Apply(holder, "x")
        collection.CreateMembershipExpressionAttr()
        collection.CreateExpansionRuleAttr()
        all_prims = [prim_facts(prim) for prim in stage.Traverse(Usd.PrimAllPrimsPredicate)]
        default_paths = [str(prim.GetPath()) for prim in stage.Traverse()]
        samples = [fact["path"] for fact in all_prims]
        samples += [fact["path"] + "." + name for fact in all_prims for name in fact["properties"][:3]]
        cases = []
        for _ in range(args.exprs):
            text = gen_match_expr(rng)
            if CRASHES_USD_CORE.search(text):
                continue
            try:
                Sdf.PathExpression(text)
            except Tf.ErrorException:
                continue
            rule = rng.choice(["expandPrims", "expandPrimsAndProperties"])
            use_all = rng.random() < 0.5
            predicate = Usd.PrimAllPrimsPredicate if use_all else Usd.PrimDefaultPredicate
            included, query = compute(stage, collection, text, rule, predicate)
            case = {"expr": text, "rule": rule, "all_prims": use_all}
            if included is None:
                case["link_error"] = True
            elif included == "error":
                case["eval_error"] = True
            else:
                case["link_error"] = False
                case["included"] = included
                case["direct"] = [path for path in samples if query.IsPathIncluded(Sdf.Path(path))]
            cases.append(case)
        print(json.dumps({
            "prims": all_prims,
            "pseudo_root": prim_facts(stage.GetPseudoRoot()),
            "default_traversal": default_paths,
            "other": other_text,
            "cases": cases,
        }))


# ---------------------------------------------------------------- bench

def bench_layer(count):
    """The benchmark hierarchy (benches/path_expression.rs builds the same):
    /World/G{g}/S{s}/L{l}, 10 groups x 10 subgroups x leaves; leaf types
    cycle SphereLight, Mesh, Xform; groups have kind=group."""
    layer = Sdf.Layer.CreateAnonymous(".usda")
    leaves = max(1, (count - 111) // 100)
    with Sdf.ChangeBlock():
        Sdf.CreatePrimInLayer(layer, "/World").specifier = Sdf.SpecifierDef
        for g in range(10):
            group = Sdf.CreatePrimInLayer(layer, "/World/G%d" % g)
            group.specifier = Sdf.SpecifierDef
            group.SetInfo("kind", "group")
            for s in range(10):
                sub = Sdf.CreatePrimInLayer(layer, "/World/G%d/S%d" % (g, s))
                sub.specifier = Sdf.SpecifierDef
                for leaf in range(leaves):
                    spec = Sdf.CreatePrimInLayer(layer, "/World/G%d/S%d/L%d" % (g, s, leaf))
                    spec.specifier = Sdf.SpecifierDef
                    spec.typeName = ("SphereLight", "Mesh", "Xform")[leaf % 3]
    return layer


def cmd_bench(args):
    layer = bench_layer(args.prims)
    stage = Usd.Stage.Open(layer)
    holder = stage.DefinePrim("/C")
    collection = Usd.CollectionAPI.Apply(holder, "x")
    collection.CreateMembershipExpressionAttr(Sdf.PathExpression(args.expr))
    query = collection.ComputeMembershipQuery()
    prim_count = sum(1 for _ in stage.Traverse())
    times = []
    included = 0
    for _ in range(args.runs):
        start = time.perf_counter()
        included = len(Usd.CollectionAPI.ComputeIncludedPaths(query, stage))
        times.append(time.perf_counter() - start)
    print(json.dumps({"prims": prim_count, "included": included, "best_seconds": min(times), "expr": args.expr}))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    parse = sub.add_parser("parse")
    parse.add_argument("--seed", type=int, default=1)
    parse.add_argument("--count", type=int, default=3000)
    match = sub.add_parser("match")
    match.add_argument("--seed", type=int, default=1)
    match.add_argument("--stages", type=int, default=60)
    match.add_argument("--exprs", type=int, default=50)
    bench = sub.add_parser("bench")
    bench.add_argument("--prims", type=int, default=100_000)
    bench.add_argument("--runs", type=int, default=3)
    bench.add_argument("--expr", default="/World//{isa:SphereLight} - /World/G3//")
    args = parser.parse_args()
    {"parse": cmd_parse, "match": cmd_match, "bench": cmd_bench}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
