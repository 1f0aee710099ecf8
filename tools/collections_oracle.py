#!/usr/bin/env python3
"""usd-core answers for luxlint's collection membership tests and benchmark.

Subcommands:
  files FILE...   One JSON line per layer: whether usd-core opens it as a stage
                  and, for every light (LightAPI applied) and every light filter
                  (a LightFilter), the sorted paths
                  Usd.CollectionAPI.ComputeIncludedPaths returns for each of its
                  collections (default prim predicate).
  stress          Write --count random stages (seeded by --seed) into --dir,
                  each with random hierarchies, lights, filters and collections
                  (includes, excludes, includeRoot, expansion rules, modes,
                  membership expressions with references and weaker opinions,
                  included collections), and print the same JSON line for each.
  bench           Time ComputeIncludedPaths for an expression collection on
                  the benchmark hierarchy and print JSON with the seconds.
"""

import argparse
import json
import os
import random
import re
import sys
import time

from pxr import Sdf, Tf, Usd, UsdLux

# usd-core 26.11 crashes (SIGSEGV) evaluating a predicate-only element that is
# followed by `/name` or `.name` in the same segment (tools/path_expression_oracle.py).
CRASHES_USD_CORE = re.compile(r"(?:^|[/\s(~+&-])\{[^{}]*\}(?:/(?!/)|\.)")


def collections_record(prim, stage):
    out = {}
    for collection in Usd.CollectionAPI.GetAllCollections(prim):
        query = collection.ComputeMembershipQuery()
        paths = Usd.CollectionAPI.ComputeIncludedPaths(query, stage)
        out[collection.GetName()] = sorted(str(path) for path in paths)
    return out


def stage_record(path):
    try:
        stage = Usd.Stage.Open(path)
    except Tf.ErrorException as error:
        return {"opens": False, "error": str(error).strip().splitlines()[-1]}
    if stage is None:
        return {"opens": False, "error": "Usd.Stage.Open returned None"}
    lights, filters = [], []
    predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
    for prim in Usd.PrimRange.Stage(stage, predicate):
        record = {"path": str(prim.GetPath()), "collections": None}
        if prim.HasAPI(UsdLux.LightAPI):
            record["collections"] = collections_record(prim, stage)
            lights.append(record)
        if prim.IsA(UsdLux.LightFilter):
            filters.append({"path": record["path"], "collections": collections_record(prim, stage)})
    return {"opens": True, "lights": lights, "lightFilters": filters}


def cmd_files(args):
    for path in args.files:
        record = {"file": path}
        record.update(stage_record(path))
        print(json.dumps(record), flush=True)


# ---------------------------------------------------------------- stress

NAMES = ["World", "Geo", "Key", "Fill", "Mesh1", "Mesh2", "Rig", "a", "b", "Props"]
TYPES = ["", "", "Xform", "Scope", "Mesh", "Sphere", "SphereLight", "RectLight", "LightFilter"]
KINDS = [None, None, None, "component", "group", "assembly", "model"]
ATTRS = ["size", "inputs:intensity", "primvars:displayColor"]
COLLECTION_NAMES = ["lightLink", "shadowLink", "filterLink", "extra", "other"]
RULES = [None, None, "expandPrims", "expandPrimsAndProperties", "explicitOnly", "bogus"]
MODES = [None, None, None, "automatic", "relationship", "expression", "bogus"]
PATTERNS = ["/World//", "//Mesh*", "//{isa:Mesh}", "/World/*", "//Key", "..//", "./", "//{kind:component}",
            "/World//{defined}", "//*.size", "//{hasAPI:LightAPI}", "//", "/Geo/a", "~/World//", "//[K-R]*",
            "/World/Rig//*.inputs:*", "//{model}", "//{not abstract}//", "Geo//", "../World/*"]


def gen_expression(rng, names):
    parts = [rng.choice(PATTERNS) for _ in range(rng.randint(1, 3))]
    if rng.random() < 0.3:
        parts.append("%:" + rng.choice(names))
    if rng.random() < 0.15:
        parts.append("%/World:" + rng.choice(names))
    if rng.random() < 0.15:
        parts.append("%_")
    text = parts[0]
    for part in parts[1:]:
        text += rng.choice([" ", " + ", " - ", " & "]) + part
    return text


def build_hierarchy(rng, layer, paths):
    def add(parent, depth):
        for _ in range(rng.randint(1, 3) if depth < 3 else 0):
            path = parent.AppendChild(rng.choice(NAMES))
            if layer.GetPrimAtPath(path):
                continue
            spec = Sdf.CreatePrimInLayer(layer, path)
            roll = rng.random()
            spec.specifier = (Sdf.SpecifierClass if roll < 0.05 else
                              Sdf.SpecifierOver if roll < 0.12 else Sdf.SpecifierDef)
            type_name = rng.choice(TYPES)
            if type_name:
                spec.typeName = type_name
            kind = rng.choice(KINDS)
            if kind:
                spec.SetInfo("kind", kind)
            if rng.random() < 0.06:
                spec.active = False
            for attr in ATTRS:
                if rng.random() < 0.25:
                    Sdf.AttributeSpec(spec, attr, Sdf.ValueTypeNames.Float)
            paths.append(path)
            add(path, depth + 1)
    Sdf.CreatePrimInLayer(layer, "/World").specifier = Sdf.SpecifierDef
    paths.append(Sdf.Path("/World"))
    add(Sdf.Path("/World"), 1)
    add(Sdf.Path.absoluteRootPath, 1)


def author_collection(rng, spec, name, paths, collection_targets, weak_spec):
    prefix = "collection:%s:" % name

    def attr(base, type_name, value):
        attribute = Sdf.AttributeSpec(spec, prefix + base, type_name, Sdf.VariabilityUniform)
        attribute.default = value

    def rel(base, targets):
        relationship = Sdf.RelationshipSpec(spec, prefix + base, custom=False)
        for target in targets:
            relationship.targetPathList.explicitItems.append(target)

    def some_targets(count):
        pool = [str(p) for p in paths] + ["/Nope", "/World/Nope"]
        out = []
        for _ in range(count):
            roll = rng.random()
            if roll < 0.12 and collection_targets:
                out.append(rng.choice(collection_targets))
            elif roll < 0.2:
                out.append(rng.choice(pool) + "." + rng.choice(ATTRS))
            else:
                out.append(rng.choice(pool))
        return list(dict.fromkeys(out))

    if rng.random() < 0.45:
        rel("includes", some_targets(rng.randint(0, 3)))
    if rng.random() < 0.3:
        rel("excludes", some_targets(rng.randint(1, 2)))
    if rng.random() < 0.35:
        attr("includeRoot", Sdf.ValueTypeNames.Bool, rng.random() < 0.4)
    rule = rng.choice(RULES)
    if rule:
        attr("expansionRule", Sdf.ValueTypeNames.Token, rule)
    mode = rng.choice(MODES)
    if mode:
        attr("mode", Sdf.ValueTypeNames.Token, mode)
    if rng.random() < 0.55:
        expression = None
        while expression is None:
            text = gen_expression(rng, COLLECTION_NAMES)
            if CRASHES_USD_CORE.search(text):
                continue
            try:
                expression = Sdf.PathExpression(text)
            except Tf.ErrorException:
                continue
        attr("membershipExpression", Sdf.ValueTypeNames.PathExpression, expression)
        if "%_" in text and weak_spec is not None:
            weak = "/World//" if rng.random() < 0.5 else "//Key"
            attribute = Sdf.AttributeSpec(weak_spec, prefix + "membershipExpression",
                                          Sdf.ValueTypeNames.PathExpression, Sdf.VariabilityUniform)
            attribute.default = Sdf.PathExpression(weak)


def build_stress_stage(rng, directory, index):
    root_path = os.path.join(directory, "stress_%04d.usda" % index)
    weak_path = os.path.join(directory, "stress_%04d_weak.usda" % index)
    weak = Sdf.Layer.CreateNew(weak_path)
    layer = Sdf.Layer.CreateNew(root_path)
    layer.subLayerPaths.append(os.path.basename(weak_path))
    paths = []
    build_hierarchy(rng, layer, paths)
    holders = []
    for light in range(rng.randint(1, 3)):
        parent = rng.choice(paths + [Sdf.Path.absoluteRootPath])
        path = parent.AppendChild("L%d" % light)
        spec = Sdf.CreatePrimInLayer(layer, path)
        spec.specifier = Sdf.SpecifierDef
        spec.typeName = rng.choice(["SphereLight", "RectLight", "DistantLight", "LightFilter"])
        holders.append(spec)
    extra_holder = Sdf.CreatePrimInLayer(layer, "/World")
    holders.append(extra_holder)
    targets = []
    plans = []
    for spec in holders:
        names = []
        if spec.typeName in ("SphereLight", "RectLight", "DistantLight"):
            names += ["lightLink", "shadowLink"]
        if spec.typeName == "LightFilter":
            names += ["filterLink"]
        extra = [n for n in ["extra", "other"] if rng.random() < 0.4]
        if extra:
            spec.SetInfo("apiSchemas", Sdf.TokenListOp.CreateExplicit(["CollectionAPI:" + n for n in extra]))
        names += extra
        targets += [str(spec.path) + ".collection:" + n for n in names]
        plans.append((spec, names))
    for spec, names in plans:
        weak_spec = Sdf.CreatePrimInLayer(weak, spec.path)
        weak_spec.specifier = Sdf.SpecifierOver
        for name in names:
            author_collection(rng, spec, name, paths, targets, weak_spec)
    weak.Save()
    layer.Save()
    return root_path


def cmd_stress(args):
    rng = random.Random(args.seed)
    os.makedirs(args.dir, exist_ok=True)
    for index in range(args.count):
        path = build_stress_stage(rng, args.dir, index)
        record = {"file": path}
        record.update(stage_record(path))
        print(json.dumps(record), flush=True)


# ---------------------------------------------------------------- bench

def cmd_bench(args):
    from path_expression_oracle import bench_layer

    layer = bench_layer(args.prims)
    stage = Usd.Stage.Open(layer)
    holder = stage.DefinePrim("/C")
    collection = Usd.CollectionAPI.Apply(holder, "x")
    collection.CreateMembershipExpressionAttr(Sdf.PathExpression(args.expr))
    times = []
    included = 0
    for _ in range(args.runs):
        start = time.perf_counter()
        query = collection.ComputeMembershipQuery()
        included = len(Usd.CollectionAPI.ComputeIncludedPaths(query, stage))
        times.append(time.perf_counter() - start)
    print(json.dumps({"prims": sum(1 for _ in stage.Traverse()), "included": included,
                      "best_seconds": min(times), "expr": args.expr}))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    files = sub.add_parser("files")
    files.add_argument("files", nargs="*")
    stress = sub.add_parser("stress")
    stress.add_argument("--seed", type=int, default=1)
    stress.add_argument("--count", type=int, default=300)
    stress.add_argument("--dir", required=True)
    bench = sub.add_parser("bench")
    bench.add_argument("--prims", type=int, default=100_000)
    bench.add_argument("--runs", type=int, default=3)
    bench.add_argument("--expr", default="/World//{isa:SphereLight} - /World/G3//")
    args = parser.parse_args()
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    {"files": cmd_files, "stress": cmd_stress, "bench": cmd_bench}[args.command](args)


if __name__ == "__main__":
    main()
