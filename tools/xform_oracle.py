#!/usr/bin/env python3
"""usd-core's world transforms for seeded random xform stacks (oracle for tests/xform.rs).

Builds an in-memory stage of nested prims with random xformOp stacks (every op kind and
precision, suffixes, !invert!, !resetXformStack!, pivots, cancelling pairs, missing or
blocked values, large angles, shears, a few inf/nan values), plus root prims whose stack
holds one value usd-core rejects. Prints one JSON document on stdout:

    {"usd_version": [0, 26, 11], "prims": [
        {"path": "/R0/C1", "parent": 0, "xformable": true,
         "op_order": ["xformOp:translate", ...],
         "values": {"xformOp:translate": {"type": "vector", "precision": "float",
                                          "value": ["1.5", "2.0", "-3.25"]}, ...},
         "local": [16 strings, Gf row-major], "resets": false,
         "world": [16 strings], "usd_core_error": null}, ...]}

Floats are written as Python repr strings ("1.5", "inf", "nan") so that they survive
JSON exactly. `values` holds what the attribute reads back as (already rounded to half
or float), keyed by attribute name; an attribute without a value is absent.

usd-core raises Tf.ErrorException when it posts a coding error, losing the matrix. For
those prims `usd_core_error` holds the message, and `local` / `world` come from a twin
prim where the rejected entry is replaced by what usd-core's message says it uses
instead: identity (an absent op in the same slot), or for an exactly singular inverted
matrix Gf's fallback, a diagonal of FLT_MAX.

Usage: xform_oracle.py [--seed N] [--count N] [--errors N]
Exit status 3 if usd-core is not importable.
"""

import argparse
import json
import math
import random
import sys

try:
    from pxr import Gf, Sdf, Tf, Usd, UsdGeom
except ImportError as error:
    print(f"usd-core (pxr) is not importable: {error}", file=sys.stderr)
    sys.exit(3)

VECTOR_KINDS = ["translate", "scale", "rotateXYZ", "rotateXZY", "rotateYXZ",
                "rotateYZX", "rotateZXY", "rotateZYX"]
SCALAR_KINDS = ["translateX", "translateY", "translateZ", "scaleX", "scaleY", "scaleZ",
                "rotateX", "rotateY", "rotateZ"]
ALL_KINDS = VECTOR_KINDS + SCALAR_KINDS + ["orient", "transform"]
PRECISIONS = ["double", "float", "half"]
SUFFIXES = ["", "", "", "pivot", "a", "b", "offset", "rotatePivot", "x:y"]
HALF_MAX = 65504.0
FLT_MAX = 3.4028234663852886e38

TYPE_NAMES = {
    ("scalar", "double"): Sdf.ValueTypeNames.Double,
    ("scalar", "float"): Sdf.ValueTypeNames.Float,
    ("scalar", "half"): Sdf.ValueTypeNames.Half,
    ("vector", "double"): Sdf.ValueTypeNames.Double3,
    ("vector", "float"): Sdf.ValueTypeNames.Float3,
    ("vector", "half"): Sdf.ValueTypeNames.Half3,
    ("quat", "double"): Sdf.ValueTypeNames.Quatd,
    ("quat", "float"): Sdf.ValueTypeNames.Quatf,
    ("quat", "half"): Sdf.ValueTypeNames.Quath,
}


def text(number):
    return repr(float(number))


def matrix_strings(matrix):
    return [text(matrix[row][col]) for row in range(4) for col in range(4)]


def encode(attr, blocked):
    """The attribute's value the way luxlint's Value holds it, or None."""
    if attr.GetName() in blocked:
        return {"type": "blocked"}
    value = attr.Get()
    if value is None:
        return None
    type_name = str(attr.GetTypeName())
    precision = {"d": "double", "f": "float", "h": "half"}
    if type_name in ("double", "float", "half"):
        return {"type": "real", "precision": type_name, "value": text(value)}
    if type_name[:-1] in ("double", "float", "half") and type_name[-1] in "34":
        return {"type": "vector", "precision": type_name[:-1],
                "value": [text(x) for x in value]}
    if type_name.startswith("quat"):
        parts = [value.GetReal(), *value.GetImaginary()]
        return {"type": "vector", "precision": precision[type_name[-1]],
                "value": [text(x) for x in parts]}
    if type_name in ("matrix4d", "matrix3d"):
        size = 4 if type_name == "matrix4d" else 3
        return {"type": "matrix",
                "value": [text(value[r][c]) for r in range(size) for c in range(size)]}
    if type_name in ("int", "bool", "string", "token"):
        return {"type": type_name, "value": value}
    raise ValueError(f"no encoding for {type_name}")


class Generator:
    def __init__(self, seed):
        self.rng = random.Random(seed)

    def magnitude(self, precision, low, high):
        """A value in [low, high], kept finite for half unless we want overflow."""
        value = self.rng.uniform(low, high)
        if precision == "half" and abs(value) > HALF_MAX and self.rng.random() > 0.02:
            value = math.copysign(self.rng.uniform(0, HALF_MAX), value)
        return value

    def angle(self, precision):
        roll = self.rng.random()
        if roll < 0.65:
            return self.rng.uniform(-360, 360)
        if roll < 0.75:
            return 90.0 * self.rng.randint(-8, 8)
        if roll < 0.95:
            return self.magnitude(precision, -1e6, 1e6)
        if precision == "half":
            return self.rng.uniform(-HALF_MAX, HALF_MAX)
        return self.rng.uniform(-1e12, 1e12)

    def scale_factor(self, precision):
        roll = self.rng.random()
        if roll < 0.02:
            return 0.0
        if roll < 0.06:
            return self.rng.choice([1e-6, -1e-6, 1e5])
        if roll < 0.25:
            return self.rng.choice([1.0, -1.0, 2.0, 0.5])
        return self.rng.choice([1, -1]) * self.rng.uniform(0.1, 10.0)

    def offset(self, precision):
        roll = self.rng.random()
        if roll < 0.05:
            return 0.0
        if roll < 0.2:
            return self.magnitude(precision, -1e7, 1e7)
        return self.rng.uniform(-1000, 1000)

    def quaternion(self):
        parts = [self.rng.gauss(0, 1) for _ in range(4)]
        length = math.sqrt(sum(x * x for x in parts)) or 1.0
        parts = [x / length for x in parts]
        roll = self.rng.random()
        if roll < 0.25:
            factor = self.rng.uniform(0.3, 1.7)
            parts = [x * factor for x in parts]
        elif roll < 0.28:
            parts = [parts[0], 0.0, 0.0, 0.0]
        return parts

    def affine(self, invertible):
        """A random affine matrix with rotation, scale, shear and translation."""
        q = self.quaternion()
        rotation = Gf.Matrix4d(1).SetRotate(Gf.Rotation(Gf.Quatd(q[0], q[1], q[2], q[3])))
        low = 0.2 if invertible else 0.0
        scale = Gf.Matrix4d(1).SetScale(Gf.Vec3d(*[self.rng.choice([1, -1]) * self.rng.uniform(low, 5)
                                                  for _ in range(3)]))
        shear = Gf.Matrix4d(1)
        shear[0][1] = self.rng.uniform(-1, 1)
        shear[0][2] = self.rng.uniform(-1, 1)
        shear[1][2] = self.rng.uniform(-1, 1)
        matrix = shear * scale * rotation
        matrix.SetTranslateOnly(Gf.Vec3d(*[self.rng.uniform(-100, 100) for _ in range(3)]))
        return matrix

    def projective(self):
        return Gf.Matrix4d(*[self.rng.uniform(-2, 2) for _ in range(16)])

    def value_for(self, kind, precision):
        if kind == "orient":
            parts = self.quaternion()
            quat = {"double": Gf.Quatd, "float": Gf.Quatf, "half": Gf.Quath}[precision]
            return quat(parts[0], parts[1], parts[2], parts[3])
        if kind.startswith("rotate") and kind in SCALAR_KINDS:
            return self.angle(precision)
        if kind.startswith("rotate"):
            vec = {"double": Gf.Vec3d, "float": Gf.Vec3f, "half": Gf.Vec3h}[precision]
            return vec(*[self.angle(precision) for _ in range(3)])
        if kind in ("translateX", "translateY", "translateZ"):
            return self.offset(precision)
        if kind in ("scaleX", "scaleY", "scaleZ"):
            return self.scale_factor(precision)
        vec = {"double": Gf.Vec3d, "float": Gf.Vec3f, "half": Gf.Vec3h}[precision]
        if kind == "translate":
            return vec(*[self.offset(precision) for _ in range(3)])
        return vec(*[self.scale_factor(precision) for _ in range(3)])

    def stack(self, prim, blocked):
        """Authors a random op stack on prim and returns its xformOpOrder."""
        entries = []
        used = set()
        for _ in range(self.rng.randint(0, 6)):
            kind = self.rng.choice(ALL_KINDS)
            suffix = self.rng.choice(SUFFIXES)
            name = f"xformOp:{kind}" + (f":{suffix}" if suffix else "")
            if name in used:
                continue
            used.add(name)
            precision = "double" if kind == "transform" else self.rng.choice(PRECISIONS)
            inverse = self.rng.random() < 0.15
            roll = self.rng.random()
            if kind == "transform":
                attr = prim.CreateAttribute(name, Sdf.ValueTypeNames.Matrix4d)
                if not inverse and self.rng.random() < 0.2:
                    attr.Set(self.projective())
                else:
                    attr.Set(self.affine(invertible=inverse or self.rng.random() < 0.8))
            else:
                shape = ("scalar" if kind in SCALAR_KINDS
                         else "quat" if kind == "orient" else "vector")
                attr = prim.CreateAttribute(name, TYPE_NAMES[(shape, precision)])
                if roll < 0.02:
                    pass  # declared without a value
                elif roll < 0.04:
                    attr.Set(Sdf.ValueBlock())
                    blocked.add(name)
                else:
                    attr.Set(self.value_for(kind, precision))
            entries.append(("!invert!" if inverse else "") + name)
        roll = self.rng.random()
        if roll < 0.1 and entries:
            # Maya's pivot pattern: the same attribute on both sides of the stack.
            name = "xformOp:translate:pivotPair"
            prim.CreateAttribute(name, Sdf.ValueTypeNames.Float3).Set(
                Gf.Vec3f(*[self.rng.uniform(-50, 50) for _ in range(3)]))
            entries = [name] + entries + ["!invert!" + name]
        elif roll < 0.16 and entries:
            # A cancelling neighbour pair, sometimes a triple.
            at = self.rng.randrange(len(entries))
            name = entries[at].removeprefix("!invert!")
            twins = [name, "!invert!" + name]
            if self.rng.random() < 0.3:
                twins.append(name)
            entries[at:at + 1] = twins
        elif roll < 0.19:
            entries.insert(self.rng.randint(0, len(entries)), "xformOp:translate:missing")
        elif roll < 0.21 and entries:
            entries.append(self.rng.choice(entries))
        roll = self.rng.random()
        if roll < 0.1:
            entries.insert(0, "!resetXformStack!")
        elif roll < 0.13:
            entries.insert(self.rng.randint(0, len(entries)), "!resetXformStack!")
        return entries


EXTREMES = [
    # (op name, type, value, inverse)
    ("xformOp:translate", Sdf.ValueTypeNames.Double3, Gf.Vec3d(math.inf, 0, 0), False),
    ("xformOp:translate", Sdf.ValueTypeNames.Double3, Gf.Vec3d(0, math.nan, 0), False),
    ("xformOp:translateY", Sdf.ValueTypeNames.Double, -math.inf, False),
    ("xformOp:rotateX", Sdf.ValueTypeNames.Double, math.inf, False),
    ("xformOp:rotateY", Sdf.ValueTypeNames.Double, math.nan, False),
    ("xformOp:rotateZ", Sdf.ValueTypeNames.Double, 1e300, False),
    ("xformOp:rotateZ", Sdf.ValueTypeNames.Double, 1e6, True),
    ("xformOp:rotateXYZ", Sdf.ValueTypeNames.Double3, Gf.Vec3d(1e-300, 5e-324, -1e-310), False),
    ("xformOp:rotateZYX", Sdf.ValueTypeNames.Float3, Gf.Vec3f(3.4e38, 0, 0), False),
    ("xformOp:scale", Sdf.ValueTypeNames.Double3, Gf.Vec3d(0, 1, 1), True),
    ("xformOp:scale", Sdf.ValueTypeNames.Double3, Gf.Vec3d(0, 0, 0), False),
    ("xformOp:scale", Sdf.ValueTypeNames.Half3, Gf.Vec3h(1e5, 1, 1), False),
    ("xformOp:scale", Sdf.ValueTypeNames.Double3, Gf.Vec3d(1e-320, 1, 1), True),
    ("xformOp:scaleZ", Sdf.ValueTypeNames.Float, 0.0, True),
    ("xformOp:scaleX", Sdf.ValueTypeNames.Double, math.inf, False),
    ("xformOp:orient", Sdf.ValueTypeNames.Quatd, Gf.Quatd(math.nan, 1, 0, 0), False),
    ("xformOp:orient", Sdf.ValueTypeNames.Quatd, Gf.Quatd(1, math.nan, 0, 0), False),
    ("xformOp:orient", Sdf.ValueTypeNames.Quatd, Gf.Quatd(1, math.inf, 0, 0), False),
    ("xformOp:orient", Sdf.ValueTypeNames.Quatd, Gf.Quatd(0, 0, 0, 0), False),
    ("xformOp:orient", Sdf.ValueTypeNames.Quatd, Gf.Quatd(5, 1e-11, 0, 0), False),
    ("xformOp:orient", Sdf.ValueTypeNames.Quatf, Gf.Quatf(-3, 0, 2, 0), True),
    ("xformOp:transform", Sdf.ValueTypeNames.Matrix4d, Gf.Matrix4d(math.nan), True),
    ("xformOp:transform", Sdf.ValueTypeNames.Matrix4d, Gf.Matrix4d(1e300), False),
    ("xformOp:transform", Sdf.ValueTypeNames.Matrix4d, Gf.Matrix4d(1e-2), True),
]


def bad_stack(gen, index, prim, twin, blocked):
    """Authors valid ops around one rejected entry on prim; twin gets the replacement."""
    rng = gen.rng
    choice = rng.randrange(17)
    name = f"xformOp:translate:bad{index}"
    replacement = None  # entry that usd-core effectively applies instead
    if choice == 0:
        kind = rng.choice(VECTOR_KINDS)
        name = f"xformOp:{kind}:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Float).Set(2.5)
    elif choice == 1:
        kind = rng.choice(SCALAR_KINDS)
        name = f"xformOp:{kind}:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Double3).Set(Gf.Vec3d(1, 2, 3))
    elif choice == 2:
        name = "xformOp:orient:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Float3).Set(Gf.Vec3f(1, 2, 3))
    elif choice == 3:
        name = "xformOp:orient:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Double).Set(0.5)
    elif choice == 4:
        name = "xformOp:orient:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.String).Set("q")
    elif choice == 5:
        name = "xformOp:orient:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Matrix4d).Set(Gf.Matrix4d(2))
    elif choice == 6:
        name = "xformOp:orient:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Int).Set(4)
    elif choice == 7:
        name = "xformOp:transform:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.String).Set("m")
    elif choice == 8:
        name = "xformOp:transform:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Double3).Set(Gf.Vec3d(1, 2, 3))
    elif choice == 9:
        name = "xformOp:transform:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Matrix3d).Set(Gf.Matrix3d(2))
    elif choice == 10:
        name = "xformOp:translate:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Quatd).Set(Gf.Quatd(1, 0, 0, 0))
    elif choice == 11:
        name = f"xformOp:{rng.choice(['rotateX', 'translateZ'])}:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Int).Set(30)
    elif choice == 12:
        name = "xformOp:scale:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Token).Set("big")
    elif choice == 13:
        name = f"xformOp:{rng.choice(['foo', 'translatex', 'Scale', 'rotate'])}:bad"
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Double3).Set(Gf.Vec3d(1, 2, 3))
    elif choice == 14:
        name = rng.choice(["plain", "xformOp:bogus"])
        if name == "plain":
            prim.CreateAttribute(name, Sdf.ValueTypeNames.Double3).Set(Gf.Vec3d(1, 2, 3))
    elif choice == 15:
        # An exactly singular matrix: Gf's inverse falls back to a FLT_MAX diagonal.
        name = "!invert!xformOp:transform:bad"
        matrix = gen.affine(invertible=True)
        for row in range(4):
            matrix[row][1] = 0.0
        prim.CreateAttribute(name.removeprefix("!invert!"), Sdf.ValueTypeNames.Matrix4d).Set(matrix)
        replacement = ("xformOp:transform:fallback", Gf.Matrix4d(1).SetScale(FLT_MAX))
    else:
        # Nearly singular: usd-core complains but still uses the true inverse.
        name = "!invert!xformOp:transform:bad"
        matrix = Gf.Matrix4d(1).SetScale(Gf.Vec3d(1e-4, 1e-4, 1e-3))
        matrix.SetTranslateOnly(Gf.Vec3d(1, 2, 3))
        prim.CreateAttribute(name.removeprefix("!invert!"), Sdf.ValueTypeNames.Matrix4d).Set(matrix)
        replacement = ("xformOp:transform:fallback", matrix.GetInverse())
    around = []
    for _ in range(rng.randint(0, 3)):
        kind = rng.choice(VECTOR_KINDS)
        op_name = f"xformOp:{kind}:ok{len(around)}"
        value = gen.value_for(kind, "double")
        for target in (prim, twin):
            target.CreateAttribute(op_name, Sdf.ValueTypeNames.Double3).Set(value)
        around.append(op_name)
    at = rng.randint(0, len(around))
    order = around[:at] + [name] + around[at:]
    if replacement is None:
        twin_entry = "xformOp:translate:absentReplacement"
    else:
        twin_entry, value = replacement
        twin.CreateAttribute(twin_entry, Sdf.ValueTypeNames.Matrix4d).Set(value)
    twin_order = around[:at] + [twin_entry] + around[at:]
    return order, twin_order


def evaluate(prim):
    """(local, resets, world, error message) from usd-core; matrices None on error."""
    try:
        cache = UsdGeom.XformCache(Usd.TimeCode.Default())
        local, resets = cache.GetLocalTransformation(prim)
        world = cache.GetLocalToWorldTransform(prim)
        xformable = UsdGeom.Xformable(prim)
        if xformable:
            direct = xformable.ComputeLocalToWorldTransform(Usd.TimeCode.Default())
            if matrix_strings(direct) != matrix_strings(world):
                raise AssertionError(f"{prim.GetPath()}: XformCache and Xformable disagree")
        return local, resets, world, None
    except Tf.ErrorException as error:
        return None, None, None, str(error).strip()


def record(prim, parent, order, blocked):
    values = {}
    referenced = {entry.removeprefix("!invert!") for entry in order}
    for attr in prim.GetAttributes():
        if attr.GetName() not in referenced:
            continue
        encoded = encode(attr, blocked)
        if encoded is not None:
            values[attr.GetName()] = encoded
    return {"path": str(prim.GetPath()), "parent": parent,
            "xformable": bool(UsdGeom.Xformable(prim)), "op_order": order,
            "values": values}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--count", type=int, default=3000)
    parser.add_argument("--errors", type=int, default=300)
    args = parser.parse_args()

    gen = Generator(args.seed)
    stage = Usd.Stage.CreateInMemory()
    prims = []  # (prim, parent index, order, blocked names)
    depth = []
    parents = []  # prims shallow enough to take children

    def define(path, xformable_roll):
        if xformable_roll < 0.08:
            return UsdGeom.Scope.Define(stage, path).GetPrim()
        if xformable_roll < 0.12:
            return stage.DefinePrim(path)
        return UsdGeom.Xform.Define(stage, path).GetPrim()

    for index in range(args.count):
        if parents and gen.rng.random() < 0.75:
            parent = gen.rng.choice(parents)
            path = f"{prims[parent][0].GetPath()}/C{index}"
            level = depth[parent] + 1
        else:
            parent, path, level = None, f"/R{index}", 0
        prim = define(path, gen.rng.random())
        blocked = set()
        order = gen.stack(prim, blocked)
        prim.CreateAttribute("xformOpOrder", Sdf.ValueTypeNames.TokenArray,
                             variability=Sdf.VariabilityUniform).Set(order)
        prims.append((prim, parent, order, blocked))
        depth.append(level)
        if level < 5:
            parents.append(index)

    output = []
    for prim, parent, order, blocked in prims:
        entry = record(prim, parent, order, blocked)
        local, resets, world, error = evaluate(prim)
        if error is not None:
            raise AssertionError(f"{prim.GetPath()}: unexpected usd-core error {error}")
        entry.update(local=matrix_strings(local), resets=resets,
                     world=matrix_strings(world), usd_core_error=None)
        output.append(entry)

    for index, (name, type_name, value, inverse) in enumerate(EXTREMES):
        prim = UsdGeom.Xform.Define(stage, f"/X{index}").GetPrim()
        prim.CreateAttribute(name, type_name).Set(value)
        order = [("!invert!" if inverse else "") + name]
        prim.CreateAttribute("xformOpOrder", Sdf.ValueTypeNames.TokenArray).Set(order)
        entry = record(prim, None, order, set())
        local, resets, world, error = evaluate(prim)
        if error is not None:
            raise AssertionError(f"extreme {name} = {value}: unexpected usd-core error {error}")
        entry.update(local=matrix_strings(local), resets=resets,
                     world=matrix_strings(world), usd_core_error=None)
        output.append(entry)

    for index in range(args.errors):
        prim = UsdGeom.Xform.Define(stage, f"/E{index}").GetPrim()
        twin = UsdGeom.Xform.Define(stage, f"/T{index}").GetPrim()
        order, twin_order = bad_stack(gen, index, prim, twin, set())
        for target, entries in ((prim, order), (twin, twin_order)):
            target.CreateAttribute("xformOpOrder", Sdf.ValueTypeNames.TokenArray).Set(entries)
        entry = record(prim, None, order, set())
        local, resets, world, error = evaluate(prim)
        if error is not None:
            local, resets, world, twin_error = evaluate(twin)
            if twin_error is not None:
                raise AssertionError(f"twin of {prim.GetPath()} fails too: {twin_error}")
        entry.update(local=matrix_strings(local), resets=resets,
                     world=matrix_strings(world), usd_core_error=error)
        output.append(entry)

    json.dump({"usd_version": list(Usd.GetVersion()), "seed": args.seed, "prims": output},
              sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
