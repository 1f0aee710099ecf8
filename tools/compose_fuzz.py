#!/usr/bin/env python3
"""Seeded random multi-layer USD scenes, with usd-core's composed stage for each.

Oracle for tests/compose_fuzz.rs. Every seed gives one scene directory under --out:

    root.usda            the stage's root layer (sublayers, prims, arcs)
    sub*.usda            sublayers (some with sublayers and offsets of their own)
    assets/*.usda        referenced / payload assets (defaultPrim or not, own sublayers)
    light.ies            a file for shaping:ies:file to resolve to

Scenes use a small shared namespace (World, Set, _cls, A, B, L, ...) so that opinions
from sublayers, references, payloads, inherits, specializes and variants land on the
same prims. They exercise list-op forms (explicit/prepend/append/add/delete/reorder)
across layers, layer offsets, local and global classes (also inside referenced assets,
and classes that inherit classes), variant sets (selections in stronger layers, across
references, nested, variants adding arcs and selections), instanceable prims with local
overrides, inactive, over-only and class prims, apiSchemas list ops, light attributes at
several strengths (value blocks, time samples, inf/nan/huge/tiny values) and xformOps.

Arcs only reach prims of a higher rank (see ROOT_RANKS) and classes reach no asset, so
the scenes stay acyclic and their prim indexes small; usd-core still runs in a forked
child with a memory and time limit, and a scene it cannot answer is reported with
"stage": null. --no-specializes leaves specializes arcs out (same scenes otherwise).
A scene that trips a known usd-core bug (USD_CORE_BUG) is drawn again from the same
seed into `s<seed>.<n>`, so each seed still compares something.

Every fourth scene (seed % 4 == 3) is also broken on purpose: a missing asset or
sublayer, a missing target prim, an asset without defaultPrim, a reference, inherit or
sublayer cycle, an unreadable asset, an invalid variant selection. usd-core opens those
too; the stage is compared all the same.

Prints one JSON object per scene on stdout:

    {"seed": 7, "root": "/abs/dir/s7/root.usda", "broken": false,
     "stage": {"opens": true, "error": null, "prims": [...], "lights": [...]},
     "compositionErrors": ["ArcCycle /World/A", ...]}

`stage` is the record ../shared/conformance/README.md defines, made by that folder's
oracle.py (imported from its path, not copied). Resolved asset paths are relative to
the scene directory.

--every-layer adds "layers": a record of the same shape (without "layers") for each
other layer of the scene (sublayers, assets, their sublayers) opened as a stage's root
layer, in path order. A layer that trips USD_CORE_BUG gets
"stage": null there (no redraw: the redraw is for the root).

Usage: compose_fuzz.py --out DIR [--first N] [--count N] [--oracle PATH] [--no-specializes]
                       [--every-layer]
Exit status 3 if usd-core or the oracle cannot be imported.
"""

import argparse
import importlib.util
import json
import os
import random
import resource
import signal
import sys

# usd-core composes a shared instance prototype from the first instance registered, and
# with several threads that order is a race (a scene's proxies then differ from run to
# run); one thread registers in a fixed order, which src/compose models. Set before
# pxr is first imported, which is when libWork reads it.
os.environ.setdefault("PXR_WORK_THREAD_LIMIT", "1")

# ../shared beside the checkout, as the tests find it.
DEFAULT_ORACLE = os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "conformance", "oracle.py"
)
# usd-core 26.11 fails this verification and opens no stage for some scenes (seen:
# a payload to a prim that inherits a child of a prim whose referenced asset selects a
# variant that references a missing prim). That is a usd-core bug, not a behaviour to
# emulate, so such a seed is drawn again ("redraw" in its record) to measure something.
USD_CORE_BUG = "arcNum < srcInfo.size()"
MAX_REDRAWS = 3
MEMORY_LIMIT = 2 << 30
TIME_LIMIT_SECONDS = 4

LIGHT_TYPES = ["SphereLight", "RectLight", "DiskLight", "DistantLight", "CylinderLight",
               "DomeLight"]
GEOMETRY_TYPES = ["Mesh", "Sphere", "Cube"]
GROUP_TYPES = ["Xform", "Scope", ""]

FLOAT_ATTRIBUTES = ["inputs:intensity", "inputs:exposure", "inputs:diffuse",
                    "inputs:specular", "inputs:colorTemperature", "shaping:cone:angle",
                    "shaping:cone:softness", "shaping:focus", "shaping:ies:angleScale",
                    "inputs:shadow:distance", "inputs:shadow:falloff",
                    "inputs:shadow:falloffGamma"]
COLOR_ATTRIBUTES = ["inputs:color", "shaping:focusTint", "inputs:shadow:color"]
BOOL_ATTRIBUTES = ["inputs:normalize", "inputs:enableColorTemperature",
                   "shaping:ies:normalize", "inputs:shadow:enable"]
FLOATS = ["0", "1", "2.5", "0.1", "-3", "1e30", "1e-30", "1e-45", "3.4e38", "inf", "-inf",
          "nan", "100", "0.5"]
API_SCHEMAS = ["LightAPI", "ShapingAPI", "ShadowAPI", "CollectionAPI:x", "CollectionAPI:y"]
VARIANT_SETS = {"shade": ["red", "blue", "green"], "lod": ["hi", "lo"]}
CHILD_NAMES = ["A", "B", "L", "M"]
XFORM_OPS = ["xformOp:translate", "xformOp:rotateXYZ", "xformOp:scale",
             "xformOp:translate:pivot", "xformOp:rotateZ"]


def fmt_offset(rng):
    """An optional layer offset suffix for a sublayer or reference item."""
    choice = rng.random()
    if choice < 0.6:
        return ""
    if choice < 0.8:
        return " (offset = %s)" % rng.choice(["5", "-2.5", "100"])
    return " (offset = %s; scale = %s)" % (rng.choice(["0", "10"]), rng.choice(["2", "0.5"]))


# Arcs only go from a prim to targets of a higher rank (except on purpose in broken
# scenes): a local class `/R/_lcls` ranks just above its root prim `R`.
ROOT_RANKS = {"Ghost": -1, "World": 0, "Set": 1, "Asset": 2, "Rig": 3, "_acls": 5,
              "_cls": 6, "_cls2": 7}


def rank(path):
    names = path.strip("/").split("/")
    return ROOT_RANKS[names[0]] + (0.5 if len(names) > 1 and names[1] == "_lcls" else 0)


def related(a, b):
    """True when one path is the other or its ancestor."""
    return a == b or a.startswith(b + "/") or b.startswith(a + "/")


class Spec:
    """A prim spec (or a variant's body) to write as usda text."""

    def __init__(self, specifier, type_name, name):
        self.specifier = specifier
        self.type_name = type_name
        self.name = name
        self.meta = []
        self.props = []
        self.children = []
        self.variant_sets = []  # (set name, [(variant name, Spec)])

    def child(self, name):
        for c in self.children:
            if c.name == name:
                return c
        return None

    def write(self, out, indent, header=None):
        pad = "    " * indent
        if header is None:
            type_part = (" " + self.type_name) if self.type_name else ""
            header = '%s%s "%s"' % (self.specifier, type_part, self.name)
        out.append(pad + header + self.write_meta(pad))
        out.append(pad + "{")
        for prop in self.props:
            out.append(pad + "    " + prop)
        for child in self.children:
            out.append("")
            child.write(out, indent + 1)
        for set_name, variants in self.variant_sets:
            out.append(pad + '    variantSet "%s" = {' % set_name)
            for variant_name, body in variants:
                body.write(out, indent + 2, header='"%s"' % variant_name)
            out.append(pad + "    }")
        out.append(pad + "}")

    def write_meta(self, pad):
        if not self.meta:
            return ""
        lines = [" ("] + [pad + "    " + m for m in self.meta] + [pad + ")"]
        return "\n".join(lines)


class Scene:
    """One random scene: the files it writes and the arc targets it can use."""

    def __init__(self, seed, directory, specializes=True, redraw=0):
        # A redraw is another scene for the same seed (see USD_CORE_BUG).
        self.rng = random.Random(seed if redraw == 0 else "%d/%d" % (seed, redraw))
        self.specializes = specializes
        self.seed = seed
        self.dir = directory
        self.broken = seed % 4 == 3
        # Arc density: prim indexes grow with the product of fan-outs down namespace.
        self.density = self.rng.choice([0.3, 0.6, 1.0])
        self.assets = ["assets/a%d.usda" % i for i in range(self.rng.randint(1, 3))]
        self.files = {}

    # ------------------------------------------------------------ targets --
    def asset_ref(self, from_asset):
        """An external reference item, as authored from a layer at `from_asset`."""
        rng = self.rng
        if from_asset:
            # Assets may only reach later assets (no cycles) unless the scene is broken.
            later = [a for a in self.assets if a > from_asset]
            pool = self.assets if self.broken else later
            if not pool:
                return None
            target = rng.choice(pool)
            path = "./" + os.path.basename(target) if rng.random() < 0.5 else \
                os.path.basename(target)
        else:
            target = rng.choice(self.assets)
            path = target if rng.random() < 0.7 else "./" + target
        prim = rng.choice(["", "", "</Asset>", "</Asset>", "</Rig>", "</Asset/A>", "</_acls>"])
        if self.broken and rng.random() < 0.15:
            prim = rng.choice(["</Nope>", "</Asset/Nope>"])
        if self.broken and rng.random() < 0.08:
            path = rng.choice(["missing.usda", "./assets/missing.usda", "bad.usda"])
            if path == "bad.usda":
                path = "../bad.usda" if from_asset else "bad.usda"
        return "@%s@%s%s" % (path, prim, fmt_offset(rng))

    def internal_target(self, pool, owner_path):
        """A target from `pool` that ranks above the owner (so arcs form no cycle and
        prim indexes stay small), or in a broken scene now and then any site, even the
        owner's ancestors."""
        rng = self.rng
        if self.broken and rng.random() < 0.1:
            ancestors = ["/".join(owner_path.split("/")[:i])
                         for i in range(2, owner_path.count("/") + 1)]
            return rng.choice(pool + ancestors)
        allowed = [t for t in pool if rank(t) > rank(owner_path)
                   and not related(t, owner_path)]
        return rng.choice(allowed) if allowed else None

    def internal_ref(self, in_asset, owner_path):
        pool = ["/Asset", "/Rig", "/Asset/A", "/_acls", "/Asset/B", "/Rig/L"] if in_asset \
            else ["/Set", "/World/A", "/_cls", "/Set/L", "/World/B", "/_acls"]
        target = self.internal_target(pool, owner_path)
        return target and "<%s>%s" % (target, fmt_offset(self.rng))

    def class_target(self, in_asset, owner_path):
        if in_asset:
            pool = ["/_acls", "/_cls", "/Asset/_lcls", "/Rig/_lcls", "/_cls2"]
        else:
            pool = ["/_cls", "/_cls2", "/World/_lcls", "/Set/_lcls", "/_acls"]
        target = self.internal_target(pool, owner_path)
        return target and "<%s>" % target

    # ----------------------------------------------------------- metadata --
    def list_op(self, field, items, tokens=False):
        """One or two list-op statements over `items` for a list field; token lists
        (apiSchemas, variantSets) always need brackets and cannot be None."""
        rng = self.rng
        items = sorted(set(items), key=items.index)
        statements = []
        forms = ["prepend", "append", "", "delete", "add", "reorder", "prepend", "prepend"]
        for _ in range(1 if rng.random() < 0.8 else 2):
            form = rng.choice(forms)
            chosen = rng.sample(items, k=min(len(items), rng.randint(1, 2)))
            if form == "" and not tokens and rng.random() < 0.1:
                statements.append("%s = None" % field)
                continue
            if len(chosen) == 1 and not tokens and rng.random() < 0.5:
                body = chosen[0]
            else:
                body = "[" + ", ".join(chosen) + "]"
            statements.append(("%s %s = %s" % (form, field, body)).strip())
        return statements

    def add_arcs(self, spec, in_asset, path, asset_name, depth):
        rng = self.rng
        density = self.density / depth
        # Classes reach no other asset: an implied class arc maps a global class back
        # into the referencing layer stack, so an asset arc from inside a class could
        # close a loop through namespace (exponential, or endless, prim indexes).
        external = not any(n.startswith("_") for n in path.split("/")) or \
            (self.broken and rng.random() < 0.1)
        if rng.random() < 0.4 * density:
            items = [x for x in (self.asset_ref(asset_name) for _ in range(2)) if x and external]
            if rng.random() < 0.4:
                items.append(self.internal_ref(in_asset, path))
            items = [x for x in items if x]
            if items:
                spec.meta += self.list_op("references", items)
        if rng.random() < 0.2 * density:
            items = [x for x in (self.asset_ref(asset_name),) if x and external]
            if rng.random() < 0.3:
                items.append(self.internal_ref(in_asset, path))
            items = [x for x in items if x]
            if items:
                spec.meta += self.list_op("payload", items)
        if rng.random() < 0.4 * density:
            items = [x for x in {self.class_target(in_asset, path) for _ in range(2)} if x]
            if items:
                spec.meta += self.list_op("inherits", sorted(items))
        if rng.random() < 0.2 * density:
            items = [x for x in {self.class_target(in_asset, path) for _ in range(2)} if x]
            if items and self.specializes:
                spec.meta += self.list_op("specializes", sorted(items))

    def add_prim_meta(self, spec, in_asset, path, asset_name, depth, is_variant=False):
        rng = self.rng
        self.add_arcs(spec, in_asset, path, asset_name, depth)
        if rng.random() < 0.25:
            spec.meta += self.list_op("apiSchemas", ['"%s"' % a for a in API_SCHEMAS],
                                      tokens=True)
        if rng.random() < 0.07:
            spec.meta.append("active = %s" % rng.choice(["false", "false", "true"]))
        if rng.random() < 0.12:
            spec.meta.append("instanceable = %s" % rng.choice(["true", "true", "false"]))
        if rng.random() < 0.25:
            chosen = rng.sample(sorted(VARIANT_SETS), k=rng.randint(1, 2))
            spec.meta += self.list_op("variantSets", ['"%s"' % s for s in chosen],
                                      tokens=True)
        if rng.random() < 0.3:
            selections = []
            for set_name in rng.sample(sorted(VARIANT_SETS), k=rng.randint(1, 2)):
                choices = VARIANT_SETS[set_name] + (["purple", ""] if self.broken else [])
                selections.append('string %s = "%s"' % (set_name, rng.choice(choices)))
            spec.meta.append("variants = {\n%s\n}" % "\n".join(selections))
        if depth < 3 and not is_variant and rng.random() < 0.3:
            for set_name in rng.sample(sorted(VARIANT_SETS), k=rng.randint(1, 2)):
                variants = []
                for variant_name in rng.sample(VARIANT_SETS[set_name],
                                               k=rng.randint(1, len(VARIANT_SETS[set_name]))):
                    body = Spec("over", "", variant_name)
                    self.fill(body, in_asset, path, asset_name, depth + 1, is_variant=True)
                    variants.append((variant_name, body))
                spec.variant_sets.append((set_name, variants))
                if not any(("variantSets" in m and set_name in m) for m in spec.meta) and \
                        rng.random() < 0.8:
                    spec.meta.append('prepend variantSets = ["%s"]' % set_name)

    # --------------------------------------------------------- properties --
    def float_value(self):
        return self.rng.choice(FLOATS)

    def add_props(self, spec, name):
        rng = self.rng
        lightish = name.startswith("L") or rng.random() < 0.2
        if lightish and rng.random() < 0.7:
            for attr in rng.sample(FLOAT_ATTRIBUTES, k=rng.randint(1, 3)):
                spec.props.append(self.attribute("float", attr, self.float_value()))
            if rng.random() < 0.4:
                attr = rng.choice(COLOR_ATTRIBUTES)
                value = "(%s, %s, %s)" % tuple(rng.choice(FLOATS[:6]) for _ in range(3))
                spec.props.append(self.attribute("color3f", attr, value))
            if rng.random() < 0.3:
                attr = rng.choice(BOOL_ATTRIBUTES)
                spec.props.append(self.attribute("bool", attr, rng.choice(["true", "false"])))
            if rng.random() < 0.15:
                ies = rng.choice(["@light.ies@", "@./light.ies@", "@../light.ies@",
                                  "@nope.ies@"])
                spec.props.append(self.attribute("asset", "shaping:ies:file", ies))
        if rng.random() < 0.35:
            ops = rng.sample(XFORM_OPS, k=rng.randint(1, 3))
            for op in ops:
                spec.props.append(self.xform_op(op))
            if rng.random() < 0.8:
                order = list(ops)
                if "xformOp:translate:pivot" in order and rng.random() < 0.5:
                    order.append("!invert!xformOp:translate:pivot")
                if rng.random() < 0.1:
                    order.insert(0, "!resetXformStack!")
                spec.props.append("uniform token[] xformOpOrder = [%s]" %
                                  ", ".join('"%s"' % o for o in order))
        elif rng.random() < 0.1:
            spec.props.append("uniform token[] xformOpOrder = None")

    def attribute(self, type_name, name, value):
        rng = self.rng
        roll = rng.random()
        if roll < 0.1:
            return "%s %s = None" % (type_name, name)
        if roll < 0.17 and type_name == "float":
            return "%s %s.timeSamples = { 0: %s, 10: %s }" % (
                type_name, name, value, self.float_value())
        if roll < 0.2:
            return "custom %s %s = %s" % (type_name, name, value)
        return "%s %s = %s" % (type_name, name, value)

    def xform_op(self, op):
        rng = self.rng
        if rng.random() < 0.07:
            return "double3 %s = None" % op if op != "xformOp:rotateZ" else "float %s = None" % op
        if op == "xformOp:rotateZ":
            return "float %s = %s" % (op, rng.choice(["90", "45", "-30", "1e30"]))
        numbers = ["1", "2", "-3", "0.5", "10", "0"]
        value = "(%s, %s, %s)" % tuple(rng.choice(numbers) for _ in range(3))
        if op == "xformOp:translate" or op == "xformOp:translate:pivot":
            return "double3 %s = %s" % (op, value)
        return "float3 %s = %s" % (op, value)

    # -------------------------------------------------------------- prims --
    def type_for(self, name, specifier):
        rng = self.rng
        if specifier == "over" and rng.random() < 0.8:
            return ""
        if name.startswith("L"):
            return rng.choice(LIGHT_TYPES + ["", "Xform"])
        if name.startswith("M"):
            return rng.choice(GEOMETRY_TYPES + [""])
        return rng.choice(GROUP_TYPES + LIGHT_TYPES[:1])

    def fill(self, spec, in_asset, path, asset_name, depth, is_variant=False):
        rng = self.rng
        self.add_prim_meta(spec, in_asset, path, asset_name, depth, is_variant)
        self.add_props(spec, spec.name if not is_variant else path.rsplit("/", 1)[-1])
        if depth >= 3:
            return
        for name in rng.sample(CHILD_NAMES, k=rng.randint(0, 3 if depth < 2 else 1)):
            specifier = rng.choice(["def", "def", "over", "def"])
            child = Spec(specifier, self.type_for(name, specifier), name)
            self.fill(child, in_asset, path + "/" + name, asset_name, depth + 1)
            spec.children.append(child)
        if rng.random() < 0.15:
            local_class = Spec("class", rng.choice(["", "SphereLight", "Xform"]), "_lcls")
            self.fill(local_class, in_asset, path + "/_lcls", asset_name, depth + 1)
            spec.children.append(local_class)

    def root_prim(self, name, specifier, in_asset, asset_name):
        spec = Spec(specifier, self.type_for(name, specifier), name)
        self.fill(spec, in_asset, "/" + name, asset_name, 1)
        return spec

    def layer_text(self, root_prims, sublayers=(), default_prim=None, reorder=None):
        header = ["#usda 1.0", "("]
        if default_prim:
            header.append('    defaultPrim = "%s"' % default_prim)
        if sublayers:
            header.append("    subLayers = [")
            header.append(",\n".join("        @%s@%s" % (s, fmt_offset(self.rng))
                                     for s in sublayers))
            header.append("    ]")
        header.append(")")
        out = header
        if reorder:
            out.append("reorder rootPrims = [%s]" % ", ".join('"%s"' % r for r in reorder))
        for prim in root_prims:
            out.append("")
            prim.write(out, 0)
        return "\n".join(out) + "\n"

    def stack_prims(self, in_asset, asset_name, strongest):
        """Root prims for one layer of a stack: defs in the root, mostly overs elsewhere."""
        rng = self.rng
        if in_asset:
            pool = [("Asset", "def"), ("Rig", "def"), ("_acls", "class"), ("_cls", "class"),
                    ("_cls2", "class")]
        else:
            pool = [("World", "def"), ("Set", "def"), ("_cls", "class"), ("_cls2", "class"),
                    ("_acls", "class"), ("Ghost", "over")]
        prims = []
        for name, specifier in pool:
            if rng.random() < (0.75 if strongest else 0.45):
                if not strongest and rng.random() < 0.7:
                    specifier = "over"
                prims.append(self.root_prim(name, specifier, in_asset, asset_name))
        return prims

    # ------------------------------------------------------------- layers --
    def build(self):
        rng = self.rng
        files = self.files
        sublayers = ["sub%d.usda" % i for i in range(rng.randint(0, 2))]
        root_subs = list(sublayers)
        if self.broken and rng.random() < 0.3:
            root_subs.append(rng.choice(["missing_sub.usda", "sub0.usda", "root.usda"]))
        reorder = ["Set", "World"] if rng.random() < 0.1 else None
        files["root.usda"] = self.layer_text(self.stack_prims(False, None, True), root_subs,
                                             reorder=reorder)
        for i, name in enumerate(sublayers):
            subs = []
            if i == 0 and rng.random() < 0.3:
                subs.append("sub_deep.usda")
                files["sub_deep.usda"] = self.layer_text(self.stack_prims(False, None, False))
            if self.broken and rng.random() < 0.3:
                subs.append(rng.choice(["root.usda", name]))
            files[name] = self.layer_text(self.stack_prims(False, None, False), subs)
        for asset in self.assets:
            default = rng.choice(["Asset", "Asset", "Rig", None if self.broken else "Asset",
                                  "Missing" if self.broken else "Asset"])
            subs = []
            if rng.random() < 0.25:
                sub = asset.replace(".usda", "_sub.usda")
                subs.append(os.path.basename(sub))
                files[sub] = self.layer_text(self.stack_prims(True, asset, False))
            files[asset] = self.layer_text(self.stack_prims(True, asset, True), subs, default)
        files["bad.usda"] = "#usda 1.0\ndef Xform \"Asset\" {\n    float x = \n"
        files["light.ies"] = "IESNA:LM-63-2002\n"

    def write(self):
        for rel, text in self.files.items():
            path = os.path.join(self.dir, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w") as f:
                f.write(text)


def load_oracle(path):
    spec = importlib.util.spec_from_file_location("conformance_oracle", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def composition_errors(stage):
    out = []
    for error in stage.GetCompositionErrors():
        out.append("%s %s" % (str(error.errorType).rsplit(".", 1)[-1],
                              error.rootSite.path if hasattr(error, "rootSite") else ""))
    return sorted(out)


def scene_record(oracle_module, scene, root):
    from pxr import Sdf, Tf, Usd
    oracle = oracle_module.Oracle(scene.dir)
    record = {"opens": False, "error": None, "prims": None, "lights": None}
    errors = []
    try:
        layer = Sdf.Layer.FindOrOpen(root)
        # One composed stage serves both the record and the error list.
        with Usd.StageCacheContext(Usd.StageCache()):
            record.update(oracle.stage_facts(layer))
            record["opens"] = True
            errors = composition_errors(Usd.Stage.Open(layer))
    except Tf.ErrorException as error:
        record["error"] = oracle.error_lines(error)[0]
    return {"seed": scene.seed, "root": root, "broken": scene.broken, "stage": record,
            "compositionErrors": errors}


def guarded(compute):
    """Runs `compute` in a forked child with a memory and time limit (some random scenes
    make usd-core's prim indexes grow exponentially); None if the child fails."""
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read_end)
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        signal.alarm(TIME_LIMIT_SECONDS)
        status = 1
        try:
            data = json.dumps(compute(), sort_keys=True, allow_nan=False).encode()
            with os.fdopen(write_end, "wb") as pipe:
                pipe.write(data)
            status = 0
        finally:
            os._exit(status)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as pipe:
        data = pipe.read()
    _, status = os.waitpid(pid, 0)
    if status != 0 or not data:
        return None
    return json.loads(data)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--oracle", default=DEFAULT_ORACLE)
    parser.add_argument("--no-specializes", action="store_true",
                        help="author no specializes arcs (the same scenes otherwise)")
    parser.add_argument("--every-layer", action="store_true",
                        help="also record each other layer opened as the root (\"layers\")")
    args = parser.parse_args(argv)
    try:
        from pxr import Sdf, Tf
        oracle_module = load_oracle(args.oracle)
    except (ImportError, OSError) as error:
        print("usd-core or the conformance oracle cannot be imported: %s" % error,
              file=sys.stderr)
        return 3
    out_dir = os.path.realpath(args.out)
    for seed in range(args.first, args.first + args.count):
        for redraw in range(MAX_REDRAWS + 1):
            line = seed_record(oracle_module, out_dir, seed, redraw, not args.no_specializes,
                               args.every_layer)
            if line is None:
                return 1
            if not hits_usd_core_bug(line):
                break
        sys.stdout.write(json.dumps(line, sort_keys=True) + "\n")
        sys.stdout.flush()
    return 0


def hits_usd_core_bug(line):
    stage = line["stage"]
    return stage is not None and USD_CORE_BUG in (stage.get("error") or "")


def seed_record(oracle_module, out_dir, seed, redraw, specializes, every_layer):
    """Writes one scene and returns its record, or None if a generated layer does not
    parse (a generator bug)."""
    from pxr import Sdf, Tf
    name = "s%d" % seed if redraw == 0 else "s%d.%d" % (seed, redraw)
    directory = os.path.join(out_dir, name)
    scene = Scene(seed, directory, specializes=specializes, redraw=redraw)
    scene.build()
    scene.write()
    # Layers stay open (and parsed once) until the scene is composed.
    opened = []
    for rel in scene.files:
        if rel.endswith(".usda") and rel != "bad.usda":
            try:
                opened.append(Sdf.Layer.FindOrOpen(os.path.join(directory, rel)))
            except Tf.ErrorException as error:
                print("seed %d: generated %s does not parse: %s" % (seed, rel, error),
                      file=sys.stderr)
                return None
    root = os.path.join(directory, "root.usda")
    line = layer_record(oracle_module, scene, root)
    if every_layer:
        # Each other layer opened as a stage's root layer: an asset composes on its own
        # (its cycles, its classes) as it does when a user opens it.
        line["layers"] = [layer_record(oracle_module, scene, os.path.join(directory, rel),
                                       redraws=False)
                          for rel in sorted(scene.files)
                          if rel.endswith(".usda") and rel not in ("root.usda", "bad.usda")]
    if redraw:
        line["redraw"] = redraw
    del opened
    return line


def layer_record(oracle_module, scene, layer, redraws=True):
    line = guarded(lambda: scene_record(oracle_module, scene, layer))
    if line is None or (not redraws and hits_usd_core_bug(line)):
        # usd-core ran out of memory or time (an exponential prim index), or (for a layer
        # that is not the scene's root, which no redraw is for) failed its own check:
        # no answer.
        line = {"seed": scene.seed, "root": layer, "broken": scene.broken, "stage": None,
                "compositionErrors": []}
    return line

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
